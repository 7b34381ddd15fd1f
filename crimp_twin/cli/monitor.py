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

"""``monitor BAGS... --out DIR``: follow a tool crimp after crimp (verdict, wear, alarms)."""

import argparse
import math
import os
import signal
import sys

from .common import (ArgumentParser, EXIT_FAIL, EXIT_OK, EXIT_USAGE, have_rclpy, parse_ros_cli,
                     positive_float, rcl_message, run_main, UsageError, voltage)
from .validate import add_mapping_arguments, key_value, open_recording
from ..bag import BagError
from ..bag.mapping import mappings
from ..bag.reader import interrupted_recording
from ..bag.storage import storage_of_file
from ..config import clip, DEFAULT_CONNECTOR, DEFAULT_PACK
from ..files import check_output
from ..model.params import ParamError
from ..monitor import crimps as cr
from ..monitor import report
from ..monitor.service import attach_diagnoser, build_monitor

DESCRIPTION = ('Follow one tool through its recorded crimps, in the order they were pressed: '
               'a verdict per crimp (pass, or fail with the reason), the wear state (leakage '
               'and motor resistance as multipliers of the baseline, with 95 %% intervals) '
               'carried by a Kalman filter, and alarms when a parameter is credibly outside '
               'its healthy band. Writes DIR/monitor.csv, monitor.json and trend.png. '
               'Without bags it runs the live node (ros2 run crimp_twin monitor). '
               'Exit 0: no alarm at the last crimp, 1: an alarm, 2: unusable input.')


def add_arguments(parser, *, bags_required=True):
    parser.add_argument('bags', nargs='+' if bags_required else '*', metavar='BAG',
                        help='bag folders, .mcap / .db3 files, or folders of bags, of one tool')
    parser.add_argument('--out', required=bags_required, metavar='DIR',
                        help='write DIR/monitor.csv, monitor.json and trend.png (created)')
    add_monitor_arguments(parser)
    add_mapping_arguments(parser)
    parser.add_argument('--voltage', type=voltage, default=None,
                        help='constant battery voltage in V when the bags have none')
    parser.add_argument('--stamps', choices=('header', 'log'), default='header',
                        help='time of stamped messages: header stamp or bag log time '
                             '(default: %(default)s)')
    parser.add_argument('--quiet', action='store_true', help='no table on stdout')
    parser.add_argument('--diagnose', action='store_true',
                        help='also name the failing part (leakage, check valve, air, motor '
                             'resistance, pressure sensor, weak cell with --pack) or the '
                             'connector, from full-model curves of each cause '
                             '(docs/monitor.md, diagnosis); about 40 full-model runs more '
                             'to start')


def add_monitor_arguments(parser):
    """Add the baseline and the estimator settings (offline and live share them)."""
    parser.add_argument('--baseline', metavar='PARAMS',
                        help='parameter file of the tool as calibrated or serviced (e.g. '
                             "calibrate's params.yaml); the wear state starts cleared there "
                             '(default: the packaged M18 file)')
    parser.add_argument('--connector', default=DEFAULT_CONNECTOR,
                        help='application load by name (default: %(default)s)')
    parser.add_argument('--set', action='append', metavar='KEY=VALUE', default=[],
                        help='override a baseline parameter by its dotted YAML path')
    parser.add_argument('--reference-voltage', type=positive_float, default=None, metavar='V',
                        help='battery voltage of the baseline full-model crimp (default: the '
                             "pack's nominal voltage)")
    parser.add_argument('--pack', default=None, metavar='NAME',
                        help='the bags come from a node on this pack (a name such as cp2.0, '
                             "or a file): their voltage is the pack's terminal voltage, so "
                             "the pack's share of motor.resistance_ohm is left out of the "
                             "monitor's model (default: the voltage is the source's)")
    parser.add_argument('--wear-sigma', action='append', type=key_value, default=[],
                        metavar='PARAM=S',
                        help='random-walk wear per crimp of a parameter (leakage, '
                             'resistance), in ln(multiplier) (default: 0.01)')
    parser.add_argument('--band', action='append', type=key_value, default=[],
                        metavar='PARAM=HIGH',
                        help='upper limit of the healthy band, multiplier of the baseline '
                             '(default: leakage 1.5, resistance 1.3)')


def is_bag(path):
    if os.path.isfile(path):
        return storage_of_file(path) is not None
    return os.path.isfile(os.path.join(path, 'metadata.yaml'))


def expand_bags(paths):
    """Bags named, and the bags inside named folders (sorted); UsageError for the rest."""
    out = []
    for path in paths:
        if not os.path.exists(path):
            raise UsageError('%s: no such bag or folder' % path)
        if is_bag(path) or not os.path.isdir(path):
            out.append(path)
            continue
        interrupted = interrupted_recording(path)
        if interrupted:  # (issue 29: it was 'a folder with no bags in it')
            raise UsageError(interrupted)
        inner = sorted(os.path.join(path, n) for n in os.listdir(path)
                       if is_bag(os.path.join(path, n)))
        if not inner:
            raise UsageError('%s: a folder with no bags in it (no metadata.yaml here or in '
                             'its subfolders)' % path)
        out += inner
    return out


def load_crimps(paths, args, atmospheric_pa):
    """
    Every crimp of the bags, in the order they were pressed, and the bags of a pack node.

    Returns (crimps, [(path, pack) of each bag whose voltage is a pack's terminal voltage:
    the node on a pack, its BatteryState on /battery; the node with battery_source topic]).
    """
    maps = mappings(args)
    crimps, terminal = [], []
    try:
        for path in paths:
            rec = open_recording(path, args, maps, atmospheric_pa)
            pack = rec.terminal_pack(DEFAULT_PACK)  # (validate.conditions_of's rule)
            if pack is not None:
                terminal.append((path, pack))
            crimps += cr.crimps_of(rec, atmospheric_pa, voltage_v=args.voltage)
    except BagError as exc:
        raise UsageError(str(exc)) from None
    return sorted(crimps, key=lambda c: c.press_ns), terminal


def line(rec):
    # beside a diagnosis the wear filter's alarm is its estimate above the band, not the
    # tool's alarm (core.Monitor.diagnosed_alarms)
    mark = ' ALARM' if rec.diagnosis is None else ' above band'
    wear = '  '.join('%s %.3fx [%.3f, %.3f]%s' % (
        p.label, p.multiplier, p.ci95[0], p.ci95[1], mark if p.status == 'alarm' else '')
        for p in rec.parameters)
    verdict = rec.verdict if not rec.reason else '%s: %s' % (rec.verdict, rec.reason)
    return '%4d  %-34s %s' % (rec.crimp, verdict, wear)


def body(args):
    if os.path.lexists(args.out) and not os.path.isdir(args.out):
        raise UsageError('--out %s: exists and is not a folder' % args.out)
    if not os.path.isdir(args.out):
        check_output(args.out, '--out')
    for name in report.OUTPUTS:
        if os.path.isdir(args.out):
            check_output(os.path.join(args.out, name), '--out')
    paths = expand_bags(args.bags)
    monitor = build_monitor(args, diagnose=False)   # (its diagnoser once --pack is known)
    crimps, terminal = load_crimps(paths, args, monitor.tool.fluid.atmospheric_pressure_pa)
    if terminal and args.pack is None and args.voltage is None:
        # the node recorded its pack's terminal voltage (validate's rule)
        bags = [path for path, _ in terminal]
        if len(terminal) < len(paths):
            raise UsageError("%s: the voltage is a pack's terminal voltage, in %s not: "
                             'monitor the two kinds of bag apart, or say with --pack NAME '
                             'that all are' % (bags[0], next(
                                 p for p in paths if p not in bags)))
        packs = sorted({pack for _, pack in terminal})
        if len(packs) > 1:
            raise UsageError('%s: the bags name different packs (%s): monitor them apart, '
                             'or say with --pack NAME which one' % (bags[0], ', '.join(packs)))
        args.pack = packs[0]
        monitor = build_monitor(args, diagnose=False)
        if not args.quiet:
            print('voltage read as the terminal voltage of pack %s (as the bags record; '
                  '--pack NAME for another)' % args.pack)
    if args.diagnose:
        attach_diagnoser(monitor, args.pack)
    if not crimps:
        raise UsageError('%s: no crimp with pressure samples in the bags' % args.bags[0])
    records = [monitor.process(c) for c in crimps]
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as exc:
        raise UsageError('--out %s: %s' % (args.out, exc.strerror)) from None
    written = report.write_outputs(args.out, monitor, records,
                                   title='%d crimps, baseline %s' % (len(records),
                                                                     monitor.baseline_label))
    last = records[-1]
    if not args.quiet:
        for rec in records:
            print(line(rec))
            for label in rec.new_alarms:
                p = next((q for q in rec.parameters if q.label == label), None)
                if rec.diagnosis is not None or p is None:
                    continue   # the diagnosis names the part: its line below
                left = ('%.0f crimps left before the cutoff is unreachable at the present '
                        'drift' % p.crimps_left if math.isfinite(p.crimps_left)
                        else 'no credible drift toward an unreachable cutoff')
                print('      ALARM %s: %.3fx baseline, 95 %% interval [%.3f, %.3f] above '
                      'the %.2fx band; %s' % (label, p.multiplier, p.ci95[0], p.ci95[1],
                                              p.band[1], left))
            d = rec.diagnosis
            if d is not None and d.status in ('alarm', 'notice') and (
                    rec.crimp == 1 or records[rec.crimp - 2].diagnosis.message != d.message):
                print('      DIAGNOSIS %s' % d.message)
        for path in written:
            print('wrote %s' % path)
    return EXIT_FAIL if last.alarms else EXIT_OK


def add_live_arguments(parser):
    """Add the options of the live monitor (``ros2 run crimp_twin monitor``)."""
    add_monitor_arguments(parser)
    add_mapping_arguments(parser)
    parser.add_argument('--voltage', type=voltage, default=None,
                        help='constant battery voltage in V when the tool publishes none')
    parser.add_argument('--out', metavar='DIR',
                        help='rewrite DIR/monitor.csv, .json and trend.png after each crimp '
                             '(DIR is created)')
    parser.add_argument('--diagnose', action=argparse.BooleanOptionalAction, default=True,
                        help='name the failing part (as the offline --diagnose) on '
                             '/diagnostics and in each record; about 40 full-model runs '
                             'more to start (default: on; --no-diagnose for the wear filter '
                             'alone)')


LIVE_DESCRIPTION = ('Follow a tool over DDS crimp by crimp: verdict, wear state and alarms '
                    '(docs/monitor.md). Topics: trigger, battery_voltage, cylinder_pressure, '
                    'ram, motor_current (relative names; --map or ROS remapping).')


def live_main(argv):
    """``ros2 run crimp_twin monitor [options] [--ros-args ...]``: the live node."""
    args = parse_ros_cli('monitor', argv, add_live_arguments, LIVE_DESCRIPTION)
    if isinstance(args, int):
        return args
    try:
        names, joints, units = mappings(args)
        if args.out:
            os.makedirs(args.out, exist_ok=True)
        monitor = build_monitor(args)
    except (UsageError, ParamError, OSError) as exc:
        print('monitor: error: %s' % clip(exc, 1000), file=sys.stderr)
        return EXIT_USAGE
    # rclpy in this verb only: the offline monitor runs without ROS (parse_ros_cli checked)
    import rclpy
    from ..node.monitor_node import MonitorNode
    signal.signal(signal.SIGINT, lambda signum, frame: None)
    try:
        rclpy.init(args=['monitor'] + argv)
    except Exception as exc:  # noqa: B902
        print('monitor: error: %s' % rcl_message(exc), file=sys.stderr)
        return EXIT_USAGE
    node = None
    try:
        node = MonitorNode(monitor, names=names, joints=joints, units=units,
                           voltage_v=args.voltage, out_dir=args.out,
                           reload=lambda path: build_monitor(args, baseline=path),
                           baseline=args.baseline)
        rclpy.spin(node)
    except Exception:  # noqa: B902  (SIGINT/SIGTERM shut the context down)
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return EXIT_OK


class _Probe(ArgumentParser):
    """The offline verb's parser, bags optional, that raises on a bad command line."""

    def error(self, message):
        raise UsageError(message)


def names_bags(argv):
    """
    Tell if a command line names bags (the offline verb) rather than the live node's inputs.

    The values of options (``--out DIR``, ``--baseline FILE``) are not bags; a command line
    that does not parse names bags, so that the offline verb says what is wrong in it.
    """
    probe = _Probe(prog='monitor', add_help=False)
    add_arguments(probe, bags_required=False)
    try:
        args, _ = probe.parse_known_args(argv)
    except UsageError:
        return True
    return bool(args.bags)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    own = argv[:argv.index('--ros-args')] if '--ros-args' in argv else argv
    if '--ros-args' in argv or not ({'-h', '--help'} & set(own) or names_bags(own)):
        if not have_rclpy('monitor'):
            return EXIT_USAGE   # the live node needs ROS; said in one line
        return live_main(argv)
    return run_main('monitor', add_arguments, body, argv, DESCRIPTION)


if __name__ == '__main__':
    sys.exit(main())
