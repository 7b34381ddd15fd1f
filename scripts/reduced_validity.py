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
Hold the reduced model's validity check against the full model on random designs.

Draws seeded designs inside the parameter bounds (crimp_twin.sweep.random_designs),
runs each with the reduced model (and its ``Validity``) and with the full model, and
writes docs/reduced_validity.json and its table in docs/reduced.md (the generated block
of scripts/make_docs.py).  Usage:
``python scripts/reduced_validity.py [--count N] [--seed S] [--jobs N] [--out JSON]``.
"""

import argparse
import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, 'scripts'))

from crimp_twin.config import apply_overrides, default_params_file, read_yaml  # noqa: E402
from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR  # noqa: E402
from crimp_twin.model import reduced  # noqa: E402
from crimp_twin.model.params import ToolParams  # noqa: E402
from crimp_twin.sweep import random_designs, run_sweep, STUDY_RANGES  # noqa: E402

JSON_PATH = os.path.join(ROOT, 'docs', 'reduced_validity.json')
COUNT = 120
SEED = 32
# A design on which the reduced model is off by more than this (energy or crimp time)
# against the full model must be outside its validity; the worst case inside it is
# what docs/reduced.md states.
WRONG_PCT = 3.0


def error_pct(red, full):
    """Return (energy, crimp time) of the reduced crimp against the full one [%]."""
    return (100.0 * (red['energy_j'] / full['energy_j'] - 1.0),
            100.0 * (red['crimp_time_s'] / full['crimp_time_s'] - 1.0))


def study_rows(doc, designs, *, jobs=1):
    """Run ``designs`` with both models; return one row per design."""
    full = run_sweep(doc, CONNECTOR, designs, jobs=jobs, model='full')
    rows = []
    for design, f in zip(designs, full):
        tool = ToolParams.from_mapping(apply_overrides(doc, design['overrides']))
        summary, check = reduced.reduced_crimp(tool, CONNECTOR)
        red = {'energy_j': summary.energy_j, 'crimp_time_s': summary.crimp_time_s,
               'completed': summary.completed}
        de, dt = error_pct(red, f)
        rows.append({'name': design['name'], 'overrides': dict(design['overrides']),
                     'full': {k: f[k] for k in ('energy_j', 'crimp_time_s', 'completed')},
                     'reduced': red, 'energy_error_pct': de, 'time_error_pct': dt,
                     'validity': check.as_dict()})
    return rows


def worst(rows):
    """Return (energy, time) of the largest error in ``rows``, signed, or (None, None)."""
    if not rows:
        return None, None
    return (max((r['energy_error_pct'] for r in rows), key=abs),
            max((r['time_error_pct'] for r in rows), key=abs))


def summarise(rows):
    """Return the figures of a study: counts, worst errors inside and outside validity."""
    inside = [r for r in rows if r['validity']['valid']]
    outside = [r for r in rows if not r['validity']['valid']]

    def wrong(r):
        return max(abs(r['energy_error_pct']), abs(r['time_error_pct'])) > WRONG_PCT
    causes = {}
    for r in outside:
        for reason in r['validity']['reasons']:
            key = reason.split(':')[0]
            causes[key] = causes.get(key, 0) + 1
    stall = [r['validity']['peak_torque_ratio'] for r in outside
             if any(x.startswith('near stall') for x in r['validity']['reasons'])]
    right = [r for r in rows if not wrong(r)]
    filling = [r['validity']['suction_ratio'] for r in right
               if r['validity']['speed_dip'] > reduced.MIN_SPEED_DIP]
    e_in, t_in = worst(inside)
    e_out, t_out = worst(outside)
    return {
        'designs': len(rows), 'valid': len(inside), 'outside': len(outside),
        'worst_valid_energy_pct': e_in, 'worst_valid_time_pct': t_in,
        'worst_outside_energy_pct': e_out, 'worst_outside_time_pct': t_out,
        'wrong_pct': WRONG_PCT,
        'valid_but_wrong': [r['name'] for r in inside if wrong(r)],
        'outside_and_wrong': sum(1 for r in outside if wrong(r)),
        'outside_but_right': [r['name'] for r in outside if not wrong(r)],
        'causes': causes,
        'stall_peak_torque_ratio': [min(stall), max(stall)] if stall else None,
        'eq22_ratio_right_max': max(r['validity']['eq22_torque_ratio'] for r in right),
        'eq22_ratio_wrong_min': min((r['validity']['eq22_torque_ratio'] for r in rows
                                     if wrong(r) and r['validity']['speed_dip']
                                     <= reduced.MIN_SPEED_DIP), default=None),
        'suction_ratio_right_max': max(filling) if filling else None,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--count', type=int, default=COUNT, help='random designs')
    ap.add_argument('--seed', type=int, default=SEED, help='seed of the draw')
    ap.add_argument('--jobs', type=int, default=2, help='local dask workers for the full runs')
    ap.add_argument('--out', default=JSON_PATH, help='JSON of the study (default: %(default)s)')
    ap.add_argument('--no-doc', action='store_true', help='do not rewrite docs/reduced.md')
    args = ap.parse_args(argv)
    doc = read_yaml(default_params_file())
    designs = random_designs(doc, args.count, args.seed)
    start = time.perf_counter()
    rows = study_rows(doc, designs, jobs=args.jobs)
    result = {
        'connector': CONNECTOR, 'seed': args.seed, 'count': args.count,
        'ranges': {'bounds of': os.path.basename(default_params_file()),
                   'study': [list(r) for r in STUDY_RANGES]},
        'limits': {'min_speed_dip': reduced.MIN_SPEED_DIP,
                   'max_suction_ratio': reduced.MAX_SUCTION_RATIO,
                   'max_cam_speed_rad_s': reduced.MAX_CAM_SPEED_RAD_S},
        'wall_time_s': time.perf_counter() - start,
        'summary': summarise(rows), 'rows': rows,
    }
    tmp = args.out + '.part'
    with open(tmp, 'w', encoding='utf-8') as fh:
        json.dump(result, fh, indent=1)
        fh.write('\n')
    os.replace(tmp, args.out)
    if not args.no_doc:
        import make_docs
        make_docs.reduced_validity_doc(result)
    s = result['summary']
    print('%d designs: %d valid, worst energy %+.2f %%, time %+.2f %%; %d outside (%d wrong '
          'by more than %g %%); valid but wrong: %d' % (
              s['designs'], s['valid'], s['worst_valid_energy_pct'], s['worst_valid_time_pct'],
              s['outside'], s['outside_and_wrong'], WRONG_PCT, len(s['valid_but_wrong'])))
    return 1 if s['valid_but_wrong'] else 0


if __name__ == '__main__':
    sys.exit(main())
