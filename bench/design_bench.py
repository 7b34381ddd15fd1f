# Copyright 2026 crimp_twin contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Design-exploration benchmarks (part of ``make bench``; also ``python bench/design_bench.py``).

* the reduced model's real-time factor on the as-is crimp (best of several, table
  building included, compilation excluded);
* a 1000-design grid (gear ratio x piston diameter x eccentric, 10 each) with the
  reduced model in one process, and with the full model on 2 local dask workers;
* dask's overhead per design: the same reduced grid on 2 local workers, its wall time
  beyond the computing time of the designs per worker, and the local cluster's start-up.
"""

import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR  # noqa: E402

GRID = ['gear.ratio=' + ','.join('%.4g' % (8.0 + 22.0 * i / 9) for i in range(10)),
        'pump.piston_diameter_m=' + ','.join('%.4g' % (5.6e-3 + 5.7e-3 * i / 9)
                                             for i in range(10)),
        'pump.eccentric_m=' + ','.join('%.4g' % (2.0e-3 + 1.0e-3 * i / 9) for i in range(10))]
TIME_LIMIT_S = 30.0


def reduced_real_time_factor(repeat=7):
    from crimp_twin.config import load_tool
    from crimp_twin.model.reduced import run_crimp_reduced
    tool = load_tool()
    runs = [run_crimp_reduced(tool, CONNECTOR) for _ in range(repeat + 1)][1:]
    best = min(runs, key=lambda s: s.wall_time_s)
    walls = sorted(s.wall_time_s for s in runs)
    return {'crimp_time_s': best.crimp_time_s, 'energy_j': best.energy_j,
            'steps': best.steps, 'wall_s_best': best.wall_time_s,
            'wall_s_median': walls[len(walls) // 2],
            'real_time_factor_best': best.crimp_time_s / best.wall_time_s,
            'real_time_factor_median': best.crimp_time_s / walls[len(walls) // 2]}


def _doc():
    from crimp_twin.config import default_params_file, read_yaml
    doc = read_yaml(default_params_file())
    doc['solver']['time_limit_s']['value'] = TIME_LIMIT_S
    return doc


def grid_run(model, jobs, path='dask'):
    from crimp_twin.sweep import grid, run_sweep
    doc, designs = _doc(), grid(GRID)
    notes = []
    start = time.perf_counter()
    rows = run_sweep(doc, CONNECTOR, designs, jobs=jobs, model=model, path=path,
                     note=notes.append)
    wall = time.perf_counter() - start
    compute = sum(r['wall_time_s'] for r in rows if r['wall_time_s'] == r['wall_time_s'])
    return {'model': model, 'jobs': jobs, 'path': path, 'execution': ' '.join(notes),
            'designs': len(rows), 'wall_s': wall,
            'designs_per_s': len(rows) / wall, 'compute_s': compute,
            'completed': sum(1 for r in rows if r.get('completed')),
            'failed': sum(1 for r in rows if r.get('error'))}, rows


def cluster_startup_s(jobs=2):
    from crimp_twin.sweep import local_cluster
    start = time.perf_counter()
    with local_cluster(jobs):
        up = time.perf_counter() - start
    return up, time.perf_counter() - start


def run_reduced():
    """Return the reduced-model figures: one design, the grid here, on dask and auto."""
    res = {'reduced_model': reduced_real_time_factor()}
    red, _ = grid_run('reduced', 1)
    red_dask, _ = grid_run('reduced', 2)
    # what `sweep --model reduced --jobs 2` does: it chooses the faster path itself
    res['grid_reduced_auto'], _ = grid_run('reduced', 2, path='auto')
    up, up_down = cluster_startup_s(2)
    overhead = (red_dask['wall_s'] - up_down) * 2 - red_dask['compute_s']
    res['grid_reduced'] = red
    res['grid_reduced_dask'] = red_dask
    res['dask'] = {'cluster_start_s': up, 'cluster_start_stop_s': up_down,
                   'overhead_per_design_ms': 1e3 * overhead / red_dask['designs'],
                   'basis': 'reduced 1000-design grid on 2 local workers: (wall - cluster '
                            'start/stop) x 2 workers - sum of the computing times of the designs, '
                            'per design'}
    return res


def run():
    res = run_reduced()
    full, _ = grid_run('full', 2)
    res['grid_full'] = full
    res['grid'] = GRID
    res['time_limit_s'] = TIME_LIMIT_S
    return res


def report(res):
    r = res['reduced_model']
    lines = [
        'reduced model, as-is crimp (%.2f s, %d steps): %.1f ms best, %.1f ms median; '
        'real-time factor %.0f best, %.0f median (target >= 1000)'
        % (r['crimp_time_s'], r['steps'], 1e3 * r['wall_s_best'], 1e3 * r['wall_s_median'],
           r['real_time_factor_best'], r['real_time_factor_median'])]
    for key, label in (('grid_reduced', 'reduced, 1 process'),
                       ('grid_reduced_dask', 'reduced, 2 dask workers'),
                       ('grid_reduced_auto', 'reduced, --jobs 2 (the sweep chooses)'),
                       ('grid_full', 'full, 2 dask workers')):
        if key not in res:
            continue
        g = res[key]
        lines.append('1000-design grid, %s: %.1f s wall (%.1f designs/s), %d completed, '
                     '%d failed' % (label, g['wall_s'], g['designs_per_s'], g['completed'],
                                    g['failed']))
    d = res['dask']
    lines.append('dask: local cluster start %.2f s (start+stop %.2f s); overhead %.2f ms per '
                 'design' % (d['cluster_start_s'], d['cluster_start_stop_s'],
                             d['overhead_per_design_ms']))
    return '\n'.join(lines)


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(description='design-exploration benchmark')
    ap.add_argument('--reduced-only', action='store_true',
                    help='only the reduced-model figures (skip the 1000-design full grid)')
    args = ap.parse_args(argv)
    res = run_reduced() if args.reduced_only else run()
    print(report(res))
    print(json.dumps(res, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
