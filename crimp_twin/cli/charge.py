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

"""``charge``: crimps per charge by simulated discharge, crimp after crimp, with heat."""

import argparse
import csv
import itertools
import json
import math
import sys

from .common import (add_params_arguments, EXIT_OK, load_tool_args, nonneg_float, positive_float,
                     positive_int, run_main, UsageError)
from ..charge import Cadence, Condition, plot_charge, ROW_FIELDS, run_charge, run_charges
from ..config import DEFAULT_PACK, load_pack, load_thermal, PACK_FILES
from ..files import atomic_write, check_output

DESCRIPTION = ('Simulate a whole charge offline: crimp after crimp (retract, rest with the '
               "tool's idle draw) from a pack state until the pack's cutoff stops the tool; "
               'per-crimp series and crimps per charge, with the heat of winding, oil and '
               'cells. Several packs or ambients run on dask like sweep.')
EXIT_INTERRUPTED = 130


def _floats(text):
    """``type=``: one number or a comma-separated list of numbers."""
    try:
        values = [float(v) for v in text.split(',')]
    except ValueError:
        raise argparse.ArgumentTypeError('expected a number or a list like -10,0,25, got %r'
                                         % text) from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError('expected finite numbers, got %r' % text)
    return values


def add_arguments(parser):
    add_params_arguments(parser)
    parser.add_argument('--pack', default=DEFAULT_PACK,
                        help='battery pack: %s or a pack file; a comma list runs '
                             'each (default: %%(default)s)' % ', '.join(PACK_FILES))
    parser.add_argument('--soc', type=float, default=1.0,
                        help='state of charge at the start, 0 to 1 (default: %(default)s)')
    parser.add_argument('--ambient', type=_floats, default=[25.0], metavar='DEGC[,DEGC...]',
                        help='air temperature; a comma list runs each (default: 25)')
    parser.add_argument('--cell-temperature', type=float, default=None, metavar='DEGC',
                        help="the cells' temperature at the start (default: the ambient)")
    parser.add_argument('--winding', type=float, default=None, metavar='DEGC',
                        help="the winding's and housing's start (default: the ambient)")
    parser.add_argument('--oil', type=float, default=None, metavar='DEGC',
                        help="the oil's start (default: the ambient)")
    parser.add_argument('--hold-temperatures', action='store_true',
                        help='hold winding and oil at the calibration temperatures')
    parser.add_argument('--thermal', metavar='FILE',
                        help='thermal parameter file (default: the packaged one)')
    parser.add_argument('--model', choices=('full', 'reduced'), default='full',
                        help='full model (the pack in the Rodas4 integration) or the reduced '
                             'one, docs/charge.md (default: %(default)s)')
    parser.add_argument('--rest', type=nonneg_float, default=30.0, metavar='S',
                        help='from a cutoff to the next trigger press, the retract included '
                             '(default: %(default)s)')
    parser.add_argument('--retract', type=nonneg_float, default=2.0, metavar='S',
                        help="the ram's return after a crimp (default: %(default)s)")
    parser.add_argument('--cadence', type=positive_float, default=None, metavar='S',
                        help='one trigger press every S seconds instead of --rest')
    parser.add_argument('--idle-draw', type=nonneg_float, default=0.02, metavar='A',
                        help="the tool's draw between crimps (default: %(default)s)")
    parser.add_argument('--max-crimps', type=positive_int, default=400,
                        help='end the charge after this many crimps (at most 1000; default: '
                             '%(default)s)')
    parser.add_argument('--max-hours', type=positive_float, default=12.0,
                        help='end the charge after this much tool time (at most 24; default: '
                             '%(default)s)')
    parser.add_argument('--jobs', type=positive_int, default=1,
                        help='worker processes of a local dask cluster for several charges, '
                             'bound to 127.0.0.1 (default: 1, in this process)')
    parser.add_argument('--scheduler', metavar='ADDRESS', default=None,
                        help='run the charges on an existing dask cluster (docs/sweeps.md); '
                             'the scheduler is trusted with pickles')
    parser.add_argument('--json', metavar='PATH', help="write the charges as JSON ('-': stdout)")
    parser.add_argument('--csv', metavar='PATH', help='write every crimp of every charge as CSV')
    parser.add_argument('--plot', metavar='PNG', help='series against crimp number')
    parser.add_argument('--quiet', action='store_true', help='no summary on stdout')


def conditions(args):
    """Return the Conditions the arguments ask for, each checked (bad input refused)."""
    tool = load_tool_args(args)
    thermal = load_thermal(args.thermal)
    cadence = Cadence(rest_s=args.rest, retract_s=args.retract, idle_draw_a=args.idle_draw,
                      cadence_s=args.cadence)
    packs = [p.strip() for p in args.pack.split(',') if p.strip()]
    if not packs:
        raise UsageError('--pack: expected a pack name or file')
    out = []
    for name, amb in itertools.product(packs, args.ambient):
        cell_t = amb if args.cell_temperature is None else args.cell_temperature
        battery = load_pack(name, soc=args.soc, temperature_c=cell_t)
        label = '%s %g degC' % (name, amb) if len(packs) * len(args.ambient) > 1 else name
        out.append(Condition(
            name=label, tool=tool, battery=battery, thermal=thermal, connector=args.connector,
            ambient_c=amb, winding_c=args.winding, oil_c=args.oil, cadence=cadence,
            model=args.model, hold_temperatures=args.hold_temperatures,
            max_crimps=args.max_crimps, max_hours=args.max_hours).check())
    return out


def format_result(res):
    t = res['totals']
    c = res['condition']
    lines = ['charge: %s, %s model, %s degC air: %d crimps per charge%s'
             % (c['name'], c['model'], c['ambient_c'], t['crimps_per_charge'],
                '' if t['complete'] else ' (INCOMPLETE)'),
             '  ended by: %s' % t['ended_by'],
             '  energy used %.1f kJ of %.1f kJ, left %.1f kJ; tool time %.0f s in %.1f s '
             '(%.0f x)' % (t['energy_used_j'] / 1e3, t['energy_at_start_j'] / 1e3,
                           t['energy_left_j'] / 1e3, t['tool_time_s'], t['wall_time_s'],
                           t['speed_vs_tool'])]
    for key in ('first', 'last'):
        r = t[key]
        if r:
            lines.append('  %-5s crimp %3d: %6.2f s, %6.0f J from the cells, %6.0f J at the '
                         'tool, min %5.2f V' % (key, r['crimp'], r['crimp_time_s'],
                                                r['energy_cells_j'], r['energy_tool_j'],
                                                r['min_terminal_v']))
    e = t['end_temperatures_c']
    lines.append('  at the end: winding %.1f degC, oil %.1f degC, hottest cell %.1f degC'
                 % (e['winding'], e['oil'], e['cell_max']))
    return '\n'.join(lines)


def _progress_line(stream):
    def show(row):
        stream.write('\rcharge: crimp %3d  %5.2f s  %6.0f J  min %5.2f V  SoC %5.3f  winding '
                     '%5.1f  oil %5.1f  cell %5.1f degC ' % (
                         row['crimp'], row['crimp_time_s'], row['energy_cells_j'],
                         row['min_terminal_v'], row['soc_after'], row['winding_c'],
                         row['oil_c'], row['cell_max_c']))
        stream.flush()
    return show


def write_outputs(results, args):
    """Write --json, --csv and --plot (atomically)."""
    if args.json:
        with atomic_write(args.json) as fh:
            json.dump({'charges': results}, fh, indent=2)
            fh.write('\n')
    if args.csv:
        with atomic_write(args.csv) as fh:
            w = csv.DictWriter(fh, fieldnames=['condition'] + ROW_FIELDS)
            w.writeheader()
            for res in results:
                for row in res['rows']:
                    w.writerow(dict(row, condition=res['condition']['name']))
    if args.plot:
        with atomic_write(args.plot, 'wb') as fh:
            plot_charge(results, fh)


def _body(args):
    for option, path in (('--json', args.json), ('--csv', args.csv), ('--plot', args.plot)):
        check_output(path, option)
    conds = conditions(args)
    tty = sys.stderr.isatty()
    if len(conds) == 1 and args.scheduler is None:
        results = [run_charge(conds[0], progress=_progress_line(sys.stderr) if tty else None)]
        if tty:
            sys.stderr.write('\n')
    else:
        def bar(done, total):
            if tty:
                sys.stderr.write('\rcharge: %d/%d charges' % (done, total))
                sys.stderr.flush()
        results = run_charges(conds, jobs=args.jobs, scheduler=args.scheduler, progress=bar)
        if tty:
            sys.stderr.write('\n')
    write_outputs(results, args)
    if not args.quiet and args.json != '-':
        print('\n'.join(format_result(r) for r in results))
    if any(r['totals']['ended_by'] == 'interrupted' for r in results):
        print('charge: interrupted: the outputs hold the crimps done, marked incomplete',
              file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK


def main(argv=None):
    return run_main('charge', add_arguments, _body, sys.argv[1:] if argv is None else argv,
                    DESCRIPTION)
