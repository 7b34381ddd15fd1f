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

"""``crimp``: one crimp, trigger pressed at t = 0 until the cutoff, as a summary."""

import argparse
import datetime
import json
import sys
import time

from .common import (add_fault_argument, add_params_arguments, EXIT_OK, load_tool_args,
                     positive_float, run_main, UsageError, voltage)
from ..bag.errors import BagError
from ..bag.storage import DEFAULT_STORAGE, STORAGES
from ..bag.writer import write_result_bag
from ..config import check_voltage, load_pack
from ..files import atomic_write, check_output
from ..model.crimp import run_crimp
from ..model.faults import check_set, truth
from ..model.reduced import reduced_crimp
from ..plotting import plot_crimp

DESCRIPTION = 'Run one crimp offline (trigger held from t = 0 to the cutoff) and summarise it.'


def epoch(text):
    """``type=`` validator: seconds since 1970, or an ISO 8601 date and time (UTC)."""
    try:
        return float(text)
    except ValueError:
        pass
    try:
        when = datetime.datetime.fromisoformat(text.replace('Z', '+00:00'))
    except ValueError:
        raise argparse.ArgumentTypeError('expected seconds since 1970 or an ISO 8601 time, '
                                         'got %r' % text) from None
    if when.tzinfo is None:
        when = when.replace(tzinfo=datetime.timezone.utc)
    return when.timestamp()


def add_arguments(parser):
    add_params_arguments(parser)
    parser.add_argument('--voltage', type=voltage, default=None,
                        help='battery voltage in V (default: the pack nominal voltage)')
    parser.add_argument('--time-limit', type=positive_float, default=None,
                        help='end a crimp that never cuts off after this many seconds')
    parser.add_argument('--battery', default='ideal', metavar='SOURCE',
                        help="'ideal' (a constant --voltage, the paper's reading; the "
                             'default), a pack name (cp2.0, xc5.0) or a pack file: the pack '
                             'in the loop at its state (--soc, --temperature)')
    parser.add_argument('--soc', type=float, default=None,
                        help='state of charge of every cell of the pack, 0 to 1 '
                             "(default: the pack file's state)")
    parser.add_argument('--temperature', type=float, default=None, metavar='DEGC',
                        help="cell temperature in degC (default: the pack file's state)")
    parser.add_argument('--current', choices=('paper', 'physical'), default='paper',
                        help="with the ideal source: Eq. 5's current map (paper) or the "
                             "motor's own current (physical); a pack draws the physical one")
    parser.add_argument('--json', metavar='PATH', help="write the summary as JSON ('-': stdout)")
    parser.add_argument('--plot', metavar='PNG', help='write a figure of the crimp')
    parser.add_argument('--bag', metavar='DIR', help='write the run as a rosbag2 bag')
    parser.add_argument('--storage', choices=STORAGES, default=DEFAULT_STORAGE,
                        help='bag storage format (default: %(default)s)')
    parser.add_argument('--model', choices=('full', 'reduced'), default='full',
                        help='full model (Eq. 17) or the per-revolution reduced model, '
                             'docs/reduced.md (default: %(default)s)')
    parser.add_argument('--epoch', type=epoch, default=None, metavar='TIME',
                        help='bag time of t = 0: seconds since 1970 or an ISO 8601 UTC time '
                             '(2026-01-01T00:00:00); default: when the run starts, to the '
                             'second')
    add_fault_argument(parser, 'the crimp (onsets from the trigger press)')
    parser.add_argument('--quiet', action='store_true', help='no summary on stdout')


def format_summary(s):
    lines = [
        'crimp: %s at %.2f V: %s' % (s.connector, s.voltage_v,
                                     'completed' if s.completed else 'NOT COMPLETED'),
        '  %s' % s.reason,
        '  crimp time              %8.3f s' % s.crimp_time_s,
        '  energy                  %8.1f J' % s.energy_j,
        # a crimp that never cut off is no crimp: the pack's energy over its energy counts
        # nothing (a stall read 77.8 crimps per charge)
        '  crimps per charge       %8.1f' % s.crimps_per_charge if s.completed else
        '  crimps per charge              -  (no cutoff: not a crimp)',
        '  cylinder p at cutoff    %8.1f bar' % (s.cutoff_cylinder_pressure_pa / 1e5),
        '  peak pump pressure      %8.1f bar' % (s.peak_pump_pressure_pa / 1e5),
        '  ram travel              %8.2f mm' % (s.ram_travel_m * 1e3),
        '  ram force at cutoff     %8.1f kN' % (s.ram_force_at_cutoff_n / 1e3),
        '  mean motor torque       %8.4f N m' % s.mean_motor_torque_nm,
        '  low-to-high transition  %8.2f s' % s.transition_time_s,
        '  wall time               %8.3f s (%.1f x real time)'
        % (s.wall_time_s, s.real_time_factor),
    ]
    b = s.energy_budget
    if b:
        # the tool's books: the items against the electrical energy, the balls' landings
        # among them (crimp.energy_budget)
        lines[-1:-1] = [
            '  energy budget closure   %8.4f %% (ball impacts %.2f mJ in %d landings)'
            % (b['closure_pct'], b['ball_impacts_j'] * 1e3, b['ball_landings'])]
    if s.pack:
        b = s.pack
        lines[4:4] = [
            '  energy from the cells   %8.1f J' % b['chemical_j'],
            '  pack heat               %8.1f J (R0 %.1f, RC %.1f, contacts %.1f)'
            % (b['pack_heat_j'], b['heat_r0_j'], b['heat_rc_j'], b['heat_contact_j']),
            '  pack books residual     %8.4f %%' % b['residual_pct'],
            '  whole chain closure     %8.4f %%' % b['closure_with_tool_pct'],
        ]
    if s.faults:
        lines += ['  fault                   %s' % f['spec'] for f in s.faults]
        lines.append('  peak cylinder pressure  %8.1f bar' % (s.peak_cylinder_pressure_pa / 1e5))
        lines.append('  relief valve            %s' % (
            'shut' if not s.relief_volume_m3 > 0.0 else 'opened at %.3f s, let out %.2f cm^3'
            % (s.relief_open_time_s, s.relief_volume_m3 * 1e6)))
    return '\n'.join(lines)


def _body(args):
    started = time.perf_counter()
    started_s = float(int(time.time()))  # the default bag epoch: a real date, whole seconds
    check_output(args.json, '--json')
    check_output(args.plot, '--plot')
    tool = load_tool_args(args)
    tool.connector(args.connector)
    check_voltage(tool, args.voltage)
    battery = None
    if args.battery != 'ideal':
        if args.voltage is not None:
            raise UsageError('--voltage sets the ideal source: a pack gives its own voltage '
                             '(set its --soc and --temperature)')
        battery = load_pack(args.battery, soc=args.soc, temperature_c=args.temperature)
    elif args.soc is not None or args.temperature is not None:
        raise UsageError('--soc and --temperature set a pack: give --battery cp2.0 (or '
                         'another pack)')
    ran, fallback = args.model, None
    faults = check_set(args.fault)
    if args.model == 'reduced':
        if faults:
            raise UsageError('--fault needs the full model (--model full): the reduced '
                             'model has no sensor, valves or cells to fail')
        if battery is not None or args.current != 'paper':
            raise UsageError('the reduced model has the ideal source and Eq. 5 only')
        if args.plot or args.bag:
            raise UsageError('--plot and --bag need time series: use --model full')
        summary, check = reduced_crimp(tool, args.connector, voltage_v=args.voltage,
                                       time_limit_s=args.time_limit)
        if not check.valid:
            # outside its validity the reduced figures are wrong by more than its
            # documented error (docs/reduced.md): the full model answers instead
            fallback = "outside the reduced model's validity (%s)" % check.reason
            print('crimp: %s: running the full model' % fallback, file=sys.stderr)
            summary, _ = run_crimp(tool, args.connector, voltage_v=args.voltage,
                                   time_limit_s=args.time_limit)
            ran = 'full'
    else:
        summary, result = run_crimp(tool, args.connector, voltage_v=args.voltage,
                                    time_limit_s=args.time_limit, battery=battery,
                                    current=args.current, faults=faults)
    data = summary.as_dict()
    data['model'], data['fallback'] = ran, fallback
    if not summary.completed:
        data['crimps_per_charge'] = None  # no cutoff: not a crimp, nothing per charge
    data['params_file'] = args.params or 'packaged'
    data['overrides'] = list(args.set)
    data['command_wall_time_s'] = time.perf_counter() - started
    if args.json:
        with atomic_write(args.json) as fh:
            json.dump(data, fh, indent=2, sort_keys=True)
            fh.write('\n')
    if args.plot:
        with atomic_write(args.plot, 'wb') as fh:
            plot_crimp(result, summary, fh)
    if args.bag:
        try:
            write_result_bag(result, tool, args.bag, storage=args.storage,
                             epoch_offset_s=started_s if args.epoch is None else args.epoch,
                             metadata={'source': 'crimp_twin crimp (offline model run)'},
                             fault_truth=truth(faults, 0.0) if faults else None)
        except BagError as exc:
            raise UsageError(str(exc)) from None
    if not args.quiet and args.json != '-':
        print(format_summary(summary))
    return EXIT_OK


def main(argv=None):
    return run_main('crimp', add_arguments, _body, sys.argv[1:] if argv is None else argv,
                    DESCRIPTION)
