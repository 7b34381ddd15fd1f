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


"""``rig``: the paper's subsystem experiments (Figs. 7-11) on the twin, one per sub-command."""

import argparse
import csv
import json
import math
import sys

from .common import (ArgumentParser, EXIT_OK, load_tool_args, nonneg_float, positive_float,
                     run_main, voltage)
from ..config import check_voltage
from ..files import atomic_write, check_output
from ..model import rigs
from ..plotting import plot_rig

DESCRIPTION = ("Run one of the paper's subsystem experiments on the twin: motor (Figs. 7-8), "
               'pump (Figs. 9-10) or cylinder (Fig. 11).')

DEFAULT_TORQUES = '0,0.05,0.1,0.15,0.2,0.3,0.4,0.5'
DEFAULT_LOADS_BAR = '0,50,100,200,300,400,500,600,690'


def float_list(text):
    """``type=`` validator: comma-separated finite numbers >= 0."""
    try:
        values = [float(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError('expected comma-separated numbers, got %r'
                                         % text) from None
    if not values or any(not math.isfinite(v) or v < 0.0 for v in values):
        raise argparse.ArgumentTypeError('expected one or more finite numbers >= 0, got %r'
                                         % text)
    return values


def _common(parser):
    parser.add_argument('--params', metavar='FILE',
                        help='tool parameter file (default: the packaged M18 file)')
    parser.add_argument('--set', action='append', metavar='KEY=VALUE', default=[],
                        help='override a parameter by its dotted YAML path, repeatable')
    parser.add_argument('--voltage', type=voltage, default=None,
                        help='battery voltage in V (default: the pack nominal voltage)')
    parser.add_argument('--json', metavar='PATH', help="write the figures as JSON ('-': stdout)")
    parser.add_argument('--csv', metavar='PATH',
                        help='write the table (motor-static, pump-open) or the time series')
    parser.add_argument('--plot', metavar='PNG',
                        help="write a figure in the layout of the paper's figure")
    parser.add_argument('--quiet', action='store_true', help='no summary on stdout')


def add_arguments(parser):
    sub = parser.add_subparsers(dest='rig', metavar='RIG', parser_class=ArgumentParser)
    sub.required = True
    p = sub.add_parser('motor-dynamic', help='no-load start, run and stop (Fig. 7)')
    _common(p)
    p.add_argument('--run-time', type=positive_float, default=0.5,
                   help='seconds of running before the stop (default: %(default)s)')
    p.add_argument('--coast', action='store_true',
                   help='stop by coasting (winding open) instead of the drive braking')
    p = sub.add_parser('motor-static', help='speed and current against brake torques (Fig. 8)')
    _common(p)
    p.add_argument('--torques', type=float_list, default=float_list(DEFAULT_TORQUES),
                   metavar='T1,T2,...',
                   help='brake torques on the motor shaft in N m (default: %s)' % DEFAULT_TORQUES)
    p = sub.add_parser('pump-closed', help='piston cycling in a pre-charged closed volume '
                       '(Fig. 9)')
    _common(p)
    p.add_argument('--pressure-bar', type=nonneg_float, required=True,
                   help='pre-charge pressure of the closed volume, gauge bar')
    p.add_argument('--cam-speed', type=positive_float, default=None, metavar='RAD_S',
                   help='hold the cam at this speed (default: driven by motor and gear train)')
    p.add_argument('--test-volume', type=nonneg_float, default=None, metavar='M3',
                   help='test volume joined to the pump chamber in m^3 (default: 2e-4)')
    p = sub.add_parser('pump-open', help='delivered flow against relief-valve load pressures '
                       '(Fig. 10)')
    _common(p)
    p.add_argument('--pressures-bar', type=float_list, default=float_list(DEFAULT_LOADS_BAR),
                   metavar='P1,P2,...',
                   help='load pressures, gauge bar (default: %s)' % DEFAULT_LOADS_BAR)
    p.add_argument('--cam-speed', type=positive_float, default=None, metavar='RAD_S',
                   help='hold the cam at this speed (default: driven by motor and gear train)')
    p = sub.add_parser('cylinder', help='ram from retracted to full pressure, no load '
                       '(Fig. 11)')
    _common(p)
    p.add_argument('--time-limit', type=positive_float, default=None,
                   help='end a run that never cuts off after this many seconds')


def run_rig(tool, args):
    """Run the rig named by ``args.rig``; return a rigs.RigResult."""
    v = args.voltage
    if args.rig == 'motor-dynamic':
        return rigs.motor_dynamic(tool, voltage_v=v, run_s=args.run_time, coast=args.coast)
    if args.rig == 'motor-static':
        return rigs.motor_static(tool, args.torques, voltage_v=v)
    if args.rig == 'pump-closed':
        kw = {} if args.test_volume is None else {'test_volume_m3': args.test_volume}
        return rigs.pump_closed(tool, args.pressure_bar * 1e5, cam_speed_rad_s=args.cam_speed,
                                voltage_v=v, **kw)
    if args.rig == 'pump-open':
        return rigs.pump_open(tool, [q * 1e5 for q in args.pressures_bar],
                              cam_speed_rad_s=args.cam_speed, voltage_v=v)
    return rigs.cylinder(tool, voltage_v=v, time_limit_s=args.time_limit)


def _fmt(value):
    if isinstance(value, float):
        return '%.6g' % value
    return str(value)


def format_result(result):
    lines = ['rig %s:' % result.rig]
    for key, value in result.summary.items():
        lines.append('  %-28s %s' % (key, _fmt(value)))
    if result.rows:
        keys = list(result.rows[0])
        lines.append('  ' + '  '.join('%14s' % k for k in keys))
        for row in result.rows:
            lines.append('  ' + '  '.join('%14s' % _fmt(row[k]) for k in keys))
    return '\n'.join(lines)


def write_csv(result, fh):
    """Write the rows of a tabular rig, else its time series, as CSV."""
    writer = csv.writer(fh)
    if result.rows:
        keys = list(result.rows[0])
        writer.writerow(keys)
        for row in result.rows:
            writer.writerow([repr(float(row[k])) for k in keys])
        return
    keys = list(result.series)
    writer.writerow(keys)
    for i in range(len(result.series[keys[0]])):
        writer.writerow([repr(float(result.series[k][i])) for k in keys])


def _body(args):
    for option in ('json', 'csv', 'plot'):
        check_output(getattr(args, option, None), '--' + option)
    tool = load_tool_args(args)
    check_voltage(tool, args.voltage)
    result = run_rig(tool, args)
    if args.json:
        with atomic_write(args.json) as fh:
            data = result.as_dict()
            data['params_file'] = args.params or 'packaged'
            data['overrides'] = list(args.set)
            json.dump(data, fh, indent=2, sort_keys=True, allow_nan=True)
            fh.write('\n')
    if args.csv:
        with atomic_write(args.csv) as fh:
            write_csv(result, fh)
    if args.plot:
        with atomic_write(args.plot, 'wb') as fh:
            plot_rig(result, fh)
    if not args.quiet and args.json != '-':
        print(format_result(result))
    return EXIT_OK


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    return run_main('rig', add_arguments, _body, argv, DESCRIPTION)
