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

"""``optimize``: Pareto front of energy against crimp time, screened reduced, confirmed full."""

import csv
import json
import os
import sys

from .common import (add_params_arguments, add_reading_argument, EXIT_FAIL, EXIT_OK,
                     positive_float, positive_int, run_main, UsageError)
from ..config import apply_overrides, default_params_file, parse_override, read_yaml
from ..files import atomic_write
from ..model.params import ToolParams
from ..optimize import optimize, parse_vary
from ..plotting import plot_front

DESCRIPTION = ('Optimise the design: screen a grid of --vary parameters with the reduced '
               'model, confirm the Pareto front of energy against crimp time with the full '
               'model, under the constraints crimp time <= as is, Eq. 22 motor torque <= as '
               'is, and a length and mass budget (docs/optimize.md).')
CSV_FIELDS = ['name', 'energy_j', 'crimp_time_s', 'reduced_energy_j', 'reduced_crimp_time_s',
              'motor_torque_nm', 'extra_length_mm', 'extra_mass_kg', 'mean_motor_torque_nm',
              'crimps_per_charge']


def add_arguments(parser):
    add_params_arguments(parser)
    parser.add_argument('--vary', action='append', metavar='KEY=LO:HI', default=[],
                        help='a parameter and its range, repeatable (default: gear.ratio='
                             '7.5:30 and pump.piston_diameter_m=0.0056:0.0113)')
    parser.add_argument('--points', type=positive_int, default=21,
                        help='grid points per varied parameter (default: %(default)s)')
    add_reading_argument(parser, 'physical')
    parser.add_argument('--max-extra-length-mm', type=float, default=10.0,
                        help='length budget against as is (default: %(default)s, the '
                             "paper's cost of its recommended design)")
    parser.add_argument('--max-extra-mass-kg', type=float, default=0.15,
                        help='mass budget against as is (default: %(default)s)')
    parser.add_argument('--margin', type=positive_float, default=0.01,
                        help='confirm designs within this fraction of the screened front too '
                             '(default: %(default)s)')
    parser.add_argument('--jobs', type=positive_int, default=None,
                        help='local dask workers for the full-model confirmations')
    parser.add_argument('--scheduler', metavar='ADDRESS', default=None,
                        help='confirm the front on an existing dask cluster, e.g. '
                             'tcp://127.0.0.1:8786 (docs/sweeps.md); --jobs is then ignored')
    parser.add_argument('--json', metavar='PATH', help="write the result as JSON ('-': stdout)")
    parser.add_argument('--csv', metavar='PATH', help='write the front as CSV')
    parser.add_argument('--plot', metavar='PNG', help='energy against crimp time, front marked')
    parser.add_argument('--quiet', action='store_true', help='no table on stdout')


def csv_row(r):
    red = r.get('reduced') or {}
    row = dict(r, reduced_energy_j=red.get('energy_j'),
               reduced_crimp_time_s=red.get('crimp_time_s'))
    row.update({'param:' + k: v for k, v in r['parameters'].items()})
    return row


def format_result(res):
    keys = [v['key'] for v in res['vary']]
    head = '%-28s %9s %8s %8s' % ('design', 'energy J', 'time s', 'T_m N m')
    head += ''.join(' %14s' % k.split('.')[-1][:14] for k in keys)
    out = [head]

    def line(label, r):
        text = '%-28s %9.1f %8.3f %8.4f' % (
            label[:28], r['energy_j'], r['crimp_time_s'], r['motor_torque_nm'])
        return text + ''.join(' %14.5g' % r['parameters'].get(k, float('nan')) for k in keys)

    out.append(line('tool as is', res['as_is']))
    paper = res['paper_design']
    out.append(line("paper's design%s" % (' (violates %s)' % ','.join(paper['violates'])
                                          if paper['violates'] else ''), paper))
    for i, r in enumerate(res['front']):
        out.append(line('front %d' % (i + 1), r))
    best = res['best_energy']
    out.append('best energy: %s' % ('none meets the constraints' if best is None else
                                    '%.1f J (%+.1f %% against as is), %.3f s'
                                    % (best['energy_j'], 100 * (best['energy_j']
                                                                / res['as_is']['energy_j'] - 1),
                                       best['crimp_time_s'])))
    out.append('%d designs screened (reduced model), %d feasible, %d confirmed with the full '
               'model, %d of them feasible' % (res['n_screened'], res['n_feasible'],
                                               res['n_confirmed'], res['n_confirmed_feasible']))
    if res.get('screened_full'):
        out.append("%d screened designs outside the reduced model's validity were screened "
                   'with the full model (first: %s: %s)' % (
                       len(res['screened_full']), res['screened_full'][0],
                       res['screened_full_reason']))
    return '\n'.join(out)


def _body(args):
    doc = read_yaml(args.params or default_params_file())
    if args.set:
        doc = apply_overrides(doc, [parse_override(s) for s in args.set])
    ToolParams.from_mapping(doc).connector(args.connector)
    vary = parse_vary(args.vary)
    for path in (args.json, args.csv, args.plot):
        if path and path != '-' and not os.path.isdir(os.path.dirname(os.path.abspath(path))):
            raise UsageError('%s: folder does not exist' % path)
    res = optimize(doc, args.connector, vary=vary, points=args.points, reading=args.reading,
                   jobs=args.jobs, max_extra_length_mm=args.max_extra_length_mm,
                   max_extra_mass_kg=args.max_extra_mass_kg, margin=args.margin,
                   progress=sys.stderr if sys.stderr.isatty() else None,
                   scheduler=args.scheduler)
    if args.json:
        with atomic_write(args.json) as fh:
            json.dump(res, fh, indent=2)
            fh.write('\n')
    if args.csv:
        keys = ['param:' + v['key'] for v in res['vary']]
        with atomic_write(args.csv) as fh:
            w = csv.DictWriter(fh, fieldnames=['name'] + keys + CSV_FIELDS[1:],
                               extrasaction='ignore')
            w.writeheader()
            for r in res['front']:
                w.writerow(csv_row(r))
    if args.plot:
        with atomic_write(args.plot, 'wb') as fh:
            plot_front(res, fh)
    if not args.quiet and args.json != '-':
        print(format_result(res))
    return EXIT_OK if res['best_energy'] is not None else EXIT_FAIL


def main(argv=None):
    return run_main('optimize', add_arguments, _body, sys.argv[1:] if argv is None else argv,
                    DESCRIPTION)
