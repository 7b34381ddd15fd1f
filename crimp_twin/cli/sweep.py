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

"""``sweep``: the paper's Table 2 design sweep, or any grid of parameters, in parallel."""

import csv
import json
import sys
import time

from .common import add_reading_argument, EXIT_FAIL, EXIT_OK, positive_int, run_main
from ..config import apply_overrides, clip, default_params_file, parse_override, read_yaml
from ..files import atomic_write, check_output
from ..model.crimp import BUDGET_ITEMS  # the budget: 'budget_' + item
from ..model.params import ToolParams
from ..plotting import plot_sweep
from ..sweep import grid, monotonic_decrease, run_sweep, table2

DESCRIPTION = ('Run the Table 2 design sweep (default) or a --grid of parameters on one '
               'connector, in parallel on dask; report energy, crimp time, mean torque and crimps '
               'per charge.')
CSV_FIELDS = ['name', 'gear_ratio', 'efficiency', 'piston_diameter_m', 'completed',
              'energy_j', 'crimp_time_s', 'mean_motor_torque_nm', 'crimps_per_charge',
              'ram_force_at_cutoff_n', 'piston_damping_loss_j', 'seal_friction_loss_j',
              'leakage_loss_j', 'gear_loss_j', 'lower_bound_j', 'application_work_j',
              'nonphysical', 'reading', 'model', 'fallback', 'error', 'wall_time_s']


def add_arguments(parser):
    parser.add_argument('--params', metavar='FILE',
                        help='tool parameter file (default: the packaged M18 file)')
    parser.add_argument('--set', action='append', metavar='KEY=VALUE', default=[],
                        help='override a parameter of every design, repeatable')
    parser.add_argument('--connector', default=None,
                        help='application load (default: the one of the sweep file)')
    parser.add_argument('--table', metavar='FILE', help='sweep file (default: Table 2)')
    add_reading_argument(parser, 'physical')
    parser.add_argument('--grid', action='append', metavar='KEY=V1,V2,...', default=[],
                        help='sweep these values instead of Table 2 (repeatable: cartesian)')
    parser.add_argument('--jobs', type=positive_int, default=None,
                        help='worker processes of the local dask cluster, bound to 127.0.0.1 '
                             '(default: the number of cores; 1: in this process)')
    parser.add_argument('--scheduler', metavar='ADDRESS', default=None,
                        help='run on an existing dask cluster, e.g. tcp://10.0.0.5:8786 '
                             '(docs/sweeps.md); --jobs is then ignored. The scheduler is '
                             'trusted with pickles: it can run code on this machine')
    parser.add_argument('--model', choices=('full', 'reduced'), default='full',
                        help='full model (Eq. 17) or the per-revolution reduced model '
                             '(default: %(default)s)')
    parser.add_argument('--json', metavar='PATH', help="write the rows as JSON ('-': stdout)")
    parser.add_argument('--csv', metavar='PATH', help='write the rows as CSV')
    parser.add_argument('--plot', metavar='PNG', help='energy and time against gear ratio')
    parser.add_argument('--quiet', action='store_true', help='no table on stdout')


NONPHYSICAL_NOTE = 'NON-PHYSICAL: electrical energy below its connector work'


def format_table(rows):
    out = ['%-16s %7s %5s %8s %9s %8s %9s %8s' % ('design', 'ratio', 'eta', 'd_pp mm',
                                                  'energy J', 'time s', 'torque Nm',
                                                  'crimps')]
    for r in rows:
        if r.get('error'):
            out.append('%-16s FAILED: %s' % (r['name'][:16], r['error']))
            continue
        mark = ' ' if r['completed'] else '>'
        notes = [] if r['completed'] else ['no cutoff: lower bounds']
        if r.get('nonphysical'):
            notes.append(NONPHYSICAL_NOTE + ' (%.1f J)' % r['application_work_j'])
        if r.get('fallback'):
            notes.append('full model: reduced model outside its validity')
        out.append('%-16s %7.3f %5.2f %8.3f %s%8.1f %s%7.3f %9.4f %8.1f%s' % (
            r['name'][:16], r['gear_ratio'], r['efficiency'], r['piston_diameter_m'] * 1e3,
            mark, r['energy_j'], mark, r['crimp_time_s'], r['mean_motor_torque_nm'],
            r['crimps_per_charge'], ''.join('  (%s)' % n for n in notes)))
    return '\n'.join(out)


def _body(args):
    doc = read_yaml(args.params or default_params_file())
    if args.set:
        doc = apply_overrides(doc, [parse_override(s) for s in args.set])
    ToolParams.from_mapping(doc)  # the base file must be valid before any worker starts
    connector, designs, points = table2(args.table, doc=doc, reading=args.reading)
    if args.grid:
        designs, points = grid(args.grid, args.reading), []
        # unknown paths are a usage error, not 20 failed designs; every design of a grid
        # has the same keys
        apply_overrides(doc, designs[0]['overrides'])
    connector = args.connector or connector
    ToolParams.from_mapping(doc).connector(connector)
    for option, path in (('--json', args.json), ('--csv', args.csv), ('--plot', args.plot)):
        check_output(path, option)
    start = time.perf_counter()
    execution = []
    rows = run_sweep(doc, connector, designs, jobs=args.jobs, scheduler=args.scheduler,
                     model=args.model, progress=sys.stderr if sys.stderr.isatty() else None,
                     note=execution.append)
    wall = time.perf_counter() - start
    if not args.quiet:
        for line in execution:
            print('sweep: ' + line, file=sys.stderr)
    result = {'connector': connector, 'model': args.model, 'reading': args.reading,
              'wall_time_s': wall, 'execution': ' '.join(execution),
              'designs': rows,
              'energy_decreasing': monotonic_decrease(rows, 'energy_j'),
              'time_decreasing': monotonic_decrease(rows, 'crimp_time_s'),
              'failed': sum(1 for r in rows if r.get('error')),
              'not_completed': sum(1 for r in rows if not r.get('error')
                                   and not r.get('completed')),
              'nonphysical': [r['name'] for r in rows if r.get('nonphysical')],
              'fallback_to_full': [r['name'] for r in rows if r.get('fallback')]}
    if args.json:
        with atomic_write(args.json) as fh:
            json.dump(result, fh, indent=2)
            fh.write('\n')
    if args.csv:
        with atomic_write(args.csv) as fh:
            budget = ['budget_' + k for k, _ in BUDGET_ITEMS] + [
                'budget_electrical_j', 'budget_closure_pct', 'budget_delivered_at_cylinder_j']
            w = csv.DictWriter(fh, fieldnames=CSV_FIELDS + budget, extrasaction='ignore')
            w.writeheader()
            for r in rows:
                w.writerow(dict(r, **{'budget_' + k: v for k, v in
                                      (r.get('energy_budget') or {}).items()
                                      if not isinstance(v, dict)}))
    if args.plot:
        with atomic_write(args.plot, 'wb') as fh:
            plot_sweep(rows, fh, points)
    if not args.quiet and args.json != '-':
        print(format_table(rows))
        print('%d designs in %.1f s; energy falls monotonically: %s; time falls '
              'monotonically: %s' % (len(rows), wall, result['energy_decreasing'],
                                     result['time_decreasing']))
        if result['nonphysical']:
            print('%d non-physical designs (electrical energy below the connector work): %s'
                  % (len(result['nonphysical']), ', '.join(result['nonphysical'])))
    if result['failed']:  # whatever --quiet says: an exit status of 1 is never silent
        first = next(r for r in rows if r.get('error'))
        print('sweep: %d of %d designs failed (first: %s: %s)'
              % (result['failed'], len(rows), first['name'], clip(first['error'], 300)),
              file=sys.stderr)
    return EXIT_FAIL if result['failed'] else EXIT_OK


def main(argv=None):
    return run_main('sweep', add_arguments, _body, sys.argv[1:] if argv is None else argv,
                    DESCRIPTION)
