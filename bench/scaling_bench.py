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
Cost against work (``make bench``): wall time against the amount of work of the verbs that scale.

* ``monitor``: the offline verb (``python -m crimp_twin monitor --out DIR BAG...``, a fresh
  process, so its start-up and baseline crimp count) over the first 1, 10, 30 and 100 crimps
  of an unchanged-tool fleet (scripts/make_reference_bag.py's write_fleet, kept in
  ``--cache``).  There is no ``charge`` verb yet.
* ``sweep``: ``crimp_twin.sweep.run_sweep`` (what ``sweep --grid`` runs) over 2, 10, 100
  and 1000 designs of bench/design_bench.py's grid, reduced model, in one process, on one
  dask worker (a local cluster started before the clock, its start timed apart) and on
  two (``path='dask'``: the local cluster's start inside the clock, as the verb pays it);
  the full model at 2, 10 and 100 designs only (1000 full crimps take about 5 to 10 min a
  configuration on this shared 2-core machine, beyond the bench's budget).
* the node's published rate: bench/node_bench.py's figures in bench/results.json
  (``node_tick.make_bench``), CPU per second of simulated time at 100 Hz and 1 kHz.

Each figure with the 1 min load average before it; per series the marginal cost between
neighbouring counts, the slope of the last two and the fixed cost at the smallest count.
Writes the key ``cost_against_work`` of bench/results.json; docs via bench/perf_doc.py.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, 'bench'))
sys.path.insert(0, os.path.join(ROOT, 'scripts'))

# the counts, and the smallest work a verb takes (one crimp; two designs, as one
# design never goes to dask): the fixed cost measured, not extrapolated
MONITOR_COUNTS = (1, 10, 30, 100)
SWEEP_COUNTS = (2, 10, 100, 1000)
FULL_SWEEP_COUNTS = (2, 10, 100)
FLEET_RTOL = 3e-3     # scripts/monitor_scenarios.py's fleets


def fit_line(xs, ys):
    """Least-squares (intercept, slope) of ys against xs."""
    n = len(xs)
    mx = sum(xs) / n
    my = sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else 0.0
    return my - slope * mx, slope


def _series(points, key='wall_s'):
    """
    Points with the marginal cost between neighbours, the fixed cost and the slope.

    The slope is that of the last two points (the most work); the fixed cost is the
    smallest point's time less that slope's share of it.  A series is linear where its
    marginal costs agree.
    """
    for p, q in zip(points, points[1:]):
        q['marginal_s'] = (q[key] - p[key]) / (q['n'] - p['n'])
    if len(points) < 2:
        return {'points': points, 'fixed_s': None, 'per_unit_s': None}
    slope = points[-1]['marginal_s']
    return {'points': points, 'per_unit_s': slope,
            'fixed_s': points[0][key] - slope * points[0]['n']}


def monitor_series(cache, counts=MONITOR_COUNTS):
    """Wall time of the offline monitor verb over the first n crimps of a fleet."""
    import make_reference_bag as fleet
    folder = os.path.join(cache, 'unchanged_%d' % max(counts))
    marker = os.path.join(folder, 'fleet.json')
    paths = None
    if os.path.isfile(marker):
        with open(marker) as fh:
            doc = json.load(fh)
        if doc.get('rtol') == FLEET_RTOL and len(doc['crimps']) == max(counts):
            paths = [os.path.join(folder, c['bag']) for c in doc['crimps']]
    if paths is None:
        paths = fleet.write_fleet(folder, max(counts), (), rtol=FLEET_RTOL, force=True)
    env = dict(os.environ, PYTHONPATH=ROOT)
    points = []
    for n in counts:
        with tempfile.TemporaryDirectory() as out:
            load = os.getloadavg()[0]
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, '-m', 'crimp_twin', 'monitor', '--out',
                                   out, '--quiet'] + paths[:n], env=env, cwd=ROOT,
                                  capture_output=True, text=True, timeout=3600)
            wall = time.perf_counter() - t0
        if proc.returncode not in (0, 1):      # 1: an alarm, still a complete run
            raise SystemExit('monitor failed:\n' + proc.stderr[-2000:])
        points.append({'n': n, 'wall_s': wall, 'load_average_1min': load})
        print('  monitor %4d crimps: %.2f s (load %.2f)' % (n, wall, load),
              file=sys.stderr, flush=True)
    return _series(points)


def _designs(n):
    """Return the first ``n`` designs of bench/design_bench.py's 1000-design grid."""
    from crimp_twin.sweep import grid
    import design_bench
    return grid(design_bench.GRID)[:n]


def _sweep_once(model, n, where, scheduler=None):
    from crimp_twin.sweep import run_sweep
    import design_bench
    doc, designs = design_bench._doc(), _designs(n)
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    if where == 'process':
        rows = run_sweep(doc, design_bench.CONNECTOR, designs, jobs=1, model=model)
    elif where == 'dask1':
        rows = run_sweep(doc, design_bench.CONNECTOR, designs, scheduler=scheduler,
                         model=model)
    else:
        rows = run_sweep(doc, design_bench.CONNECTOR, designs, jobs=2, model=model,
                         path='dask')
    wall = time.perf_counter() - t0
    failed = sum(1 for r in rows if r.get('error'))
    return {'n': n, 'wall_s': wall, 'load_average_1min': load, 'failed': failed}


def sweep_series(model, counts):
    """Wall time of run_sweep in one process, on one dask worker and on two."""
    from crimp_twin.sweep import local_cluster
    import design_bench
    from crimp_twin.sweep import run_sweep
    # load (or compile) the kernels of this model here before any clock
    run_sweep(design_bench._doc(), design_bench.CONNECTOR, _designs(10)[:1], jobs=1,
              model=model)
    out = {}
    out['process'] = _series([_sweep_once(model, n, 'process') for n in counts])
    t0 = time.perf_counter()
    with local_cluster(1) as cluster:
        start = time.perf_counter() - t0
        pts = [_sweep_once(model, n, 'dask1', cluster.scheduler_address) for n in counts]
    out['dask_1_worker'] = _series(pts)
    out['dask_1_worker']['cluster_start_s'] = start
    out['dask_2_workers'] = _series([_sweep_once(model, n, 'dask2') for n in counts])
    for key, s in out.items():
        print('  sweep %-7s %-14s %s' % (model, key, '  '.join(
            '%d: %.2f s' % (p['n'], p['wall_s']) for p in s['points'])),
            file=sys.stderr, flush=True)
    return out


def node_rates():
    """Return the node's CPU share at 100 Hz and 1 kHz from bench/results.json."""
    path = os.path.join(ROOT, 'bench', 'results.json')
    try:
        with open(path) as fh:
            tick = json.load(fh)['node_tick']['make_bench']
    except (OSError, ValueError, KeyError):
        return None
    points = []
    for hz in (100, 1000):
        case = tick.get('%d_hz_single_load0' % hz)
        if case:
            points.append({'n': hz, 'cpu_percent_of_a_core': case['cpu_percent_of_a_core'],
                           'cpu_per_tick_us': case['cpu_per_tick_us'],
                           'load_average_1min': case.get('load_average_before')})
    if len(points) == 2:
        # CPU seconds per simulated second = fixed + per_publish * rate
        xs = [p['n'] for p in points]
        ys = [p['cpu_percent_of_a_core'] / 100.0 for p in points]
        fixed, per = fit_line(xs, ys)
    else:
        fixed = per = None
    return {'points': points, 'fixed_cpu_s_per_s': fixed, 'per_publish_cpu_s': per,
            'basis': 'bench/results.json node_tick.make_bench (bench/node_bench.py --matrix),'
                     ' single-stream cases, not re-measured here'}


def run(cache, quick=False):
    res = {'date': time.strftime('%Y-%m-%d %H:%M:%S'), 'charge_verb': 'not present',
           'basis': 'bench/scaling_bench.py: wall s, 1 min load average before each point'}
    res['monitor'] = monitor_series(cache, (1, 10) if quick else MONITOR_COUNTS)
    res['sweep_reduced'] = sweep_series('reduced', (2, 10, 100) if quick else SWEEP_COUNTS)
    if not quick:
        res['sweep_full'] = sweep_series('full', FULL_SWEEP_COUNTS)
    res['node'] = node_rates()
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--cache', default=os.path.join(tempfile.gettempdir(),
                                                    'crimp_twin_scaling_bench'),
                    help='folder of the monitor fleet (kept and reused)')
    ap.add_argument('--quick', action='store_true',
                    help='fewer counts, no full-model sweep; writes nothing unless --out')
    ap.add_argument('--out', help='results file (default: bench/results.json, not with '
                    '--quick)')
    args = ap.parse_args(argv)
    res = run(args.cache, args.quick)
    out = args.out or (None if args.quick else os.path.join(ROOT, 'bench', 'results.json'))
    if out:
        from run import merge_into_file
        merge_into_file(out, {'cost_against_work': res})
        print('written %s' % out, file=sys.stderr)
    print(json.dumps(res, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
