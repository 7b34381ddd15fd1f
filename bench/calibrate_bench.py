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
Benchmark of ``calibrate`` (``make bench``): recovery of known perturbations and fit time.

Records whole crimps with the reference recipe (scripts/make_reference_bag.py) from tools
with known perturbations (motor resistance +20 %, eccentric -5 %, seal pressure friction
+30 %, connector contact +1 mm), each alone and all four together, and fits each with
``calibrate`` on 2 worker processes: the perturbed parameter alone, and the default fit
set (4 parameters) on the bag with all four.  Prints the recovery table and the fit time
and writes bench/calibrate_results.json.

Usage: python bench/calibrate_bench.py [--jobs 2] [--only-joint]
"""

import argparse
import json
import os
import platform
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from crimp_twin.cli import calibrate  # noqa: E402, I100
from crimp_twin.config import bounded_parameters, default_params_file, read_yaml  # noqa: E402
from crimp_twin.config import DEFAULT_CONNECTOR as C  # noqa: E402
sys.path.insert(0, os.path.join(ROOT, 'scripts'))
import make_reference_bag as recipe  # noqa: E402, I100


def perturbations():
    base = {k: v[0] for k, v in bounded_parameters(read_yaml(default_params_file())).items()}
    return base, {
        'resistance +20 %': ('motor.resistance_ohm', base['motor.resistance_ohm'] * 1.2),
        'eccentric -5 %': ('pump.eccentric_m', base['pump.eccentric_m'] * 0.95),
        'seal pressure friction +30 %': (
            'pump.seal_pressure_friction_per_circumference_m',
            base['pump.seal_pressure_friction_per_circumference_m'] * 1.3),
        'connector contact +1 mm': ('connectors.%s.contact_position_m' % C,
                                    base['connectors.%s.contact_position_m' % C] + 1e-3),
    }


def fit(bag, out, keys, jobs):
    argv = [bag, '--out', out, '--jobs', str(jobs), '--quiet']
    for key in keys:
        argv += ['--fit', key]
    started = time.perf_counter()
    rc = calibrate.main(argv)
    wall = time.perf_counter() - started
    with open(os.path.join(out, 'calibration.json'), encoding='utf-8') as fh:
        doc = json.load(fh)
    return rc, wall, doc


def rows(doc, truths):
    out = []
    for key, p in doc['parameters'].items():
        truth = truths[key]
        out.append({'parameter': key, 'truth': truth, 'value': p['value'], 'ci95': p['ci95'],
                    'error_pct': 100.0 * (p['value'] / truth - 1.0),
                    'covered': p['ci95'][0] <= truth <= p['ci95'][1],
                    'pinned': p['pinned_by_data'], 'at_bound': p['at_bound']})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--only-joint', action='store_true', help='skip the single fits')
    args = ap.parse_args(argv)
    base, perts = perturbations()
    results = {'machine': '%s, %d cores' % (platform.machine(), os.cpu_count() or 1),
               'jobs': args.jobs, 'single': [], 'joint': None}
    with tempfile.TemporaryDirectory() as tmp:
        if not args.only_joint:
            for i, (name, (key, truth)) in enumerate(perts.items()):
                bag = recipe.record(os.path.join(tmp, 'b%d' % i), [(key, truth)])
                rc, wall, doc = fit(bag, os.path.join(tmp, 'o%d' % i), [key], args.jobs)
                results['single'].append({'perturbation': name, 'exit': rc, 'wall_s': wall,
                                          'evaluations': doc['evaluations'],
                                          'rows': rows(doc, {key: truth})})
        over = list(perts.values())
        bag = recipe.record(os.path.join(tmp, 'joint'), over)
        rc, wall, doc = fit(bag, os.path.join(tmp, 'oj'), [k for k, _ in over], args.jobs)
        truths = dict(base, **dict(over))
        results['joint'] = {'exit': rc, 'wall_s': wall, 'fit_wall_s': doc['fit_wall_time_s'],
                            'evaluations': doc['evaluations'], 'converged': doc['converged'],
                            'rows': rows(doc, truths)}
    head = ('bag', 'parameter', 'truth', 'fitted', 'error', 'interval covers')
    print('%-34s %-52s %11s %11s %8s %s' % head)
    for s in results['single']:
        for r in s['rows']:
            print('%-34s %-52s %11.5g %11.5g %+7.2f%% %s' % (
                s['perturbation'], r['parameter'], r['truth'], r['value'], r['error_pct'],
                r['covered']))
    for r in results['joint']['rows']:
        print('%-34s %-52s %11.5g %11.5g %+7.2f%% %s' % (
            'all four together', r['parameter'], r['truth'], r['value'], r['error_pct'],
            r['covered']))
    j = results['joint']
    print('joint fit of 4 parameters to one %s crimp bag: %.1f s (fit %.1f s, %d evaluations, '
          '%d jobs)' % ('12 s', j['wall_s'], j['fit_wall_s'], j['evaluations'], args.jobs))
    with open(os.path.join(ROOT, 'bench', 'calibrate_results.json'), 'w',
              encoding='utf-8') as fh:
        json.dump(results, fh, indent=1)
        fh.write('\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
