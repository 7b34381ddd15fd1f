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

"""``validate BAG``: replay a recording's inputs through the twin and compare (Table 1)."""

import argparse
import math
import os
import sys

from .common import (add_params_arguments, EXIT_FAIL, EXIT_OK, load_tool_args, positive_float,
                     run_main, UsageError, voltage)
from ..bag import BagError, compare as cmp_mod, reader, report
from ..bag.compare import Conditions, SIGNAL_NAMES
from ..bag.mapping import mappings, PRESSURE_UNITS, to_si
from ..config import (check_connector, check_voltage, config_dir, DEFAULT_PACK, load_pack,
                      load_thermal, read_yaml, reference_bag)
from ..files import atomic_write, check_output
from ..model.params import ParamError

DESCRIPTION = ('Drive the twin offline with the trigger and voltage recorded in a rosbag2 bag '
               'and compare its outputs with the recorded ones: max error, max % error and '
               "RMS error per signal (the paper's Table 1). Exit 0: all within the limits, "
               '1: a limit exceeded, 2: unusable input.')
THRESHOLDS_FILE = 'validate.yaml'
LIMIT_FIELDS = ('max_pct', 'rms_pct')
TEMPERATURE_CHOICES = ('recorded', 'calibration')


def key_value(text):
    """``type=`` validator: KEY=VALUE."""
    if '=' not in text or not text.split('=', 1)[0].strip() or not text.split('=', 1)[1]:
        raise argparse.ArgumentTypeError('expected KEY=VALUE, got %r' % text)
    key, value = text.split('=', 1)
    return key.strip(), value.strip()


def add_arguments(parser):
    example = reference_bag()
    if example:
        parser.epilog = 'example: %%(prog)s %s (the synthetic reference recording)' % example
    parser.add_argument('bag', metavar='BAG', help='rosbag2 bag folder (or .mcap / .db3 file)')
    add_params_arguments(parser)
    add_mapping_arguments(parser)
    add_replay_arguments(parser)
    parser.add_argument('--report', metavar='PREFIX',
                        help='write PREFIX.md, PREFIX.json and PREFIX.png')
    parser.add_argument('--out', metavar='DIR',
                        help='write DIR/validate.md, .json and .png (DIR is created)')
    parser.add_argument('--live', action='store_true',
                        help='feed the inputs to a running sim node over DDS instead of the '
                             'offline model (needs rclpy; resets the node first)')
    parser.add_argument('--live-timeout', type=positive_float, default=10.0, metavar='S',
                        help='--live: how long to wait for the node and each of its answers '
                             '(default: %(default)s s)')
    parser.add_argument('--node', default='crimp_twin', metavar='NAME',
                        help="--live: the sim node's name (default: %(default)s)")
    parser.add_argument('--quiet', action='store_true', help='no report on stdout')


def add_mapping_arguments(parser):
    """Add --map, --joint, --unit and --map-file (validate and calibrate share them)."""
    parser.add_argument('--map', action='append', type=key_value, default=[],
                        metavar='KEY=TOPIC',
                        help='bag topic of a node topic, repeatable, e.g. '
                             "--map trigger=/tool/trigger (keys: the node's topic names); "
                             'a mapped topic must be in the bag')
    parser.add_argument('--joint', action='append', type=key_value, default=[],
                        metavar='KEY=JOINT',
                        help='joint of a JointState topic, e.g. --joint ram=ram_joint (a '
                             'multi-joint message without it is an error)')
    parser.add_argument('--unit', action='append', type=key_value, default=[],
                        metavar='KEY=UNIT',
                        help='unit of a recorded topic: pressures %s (default pa, absolute); '
                             'ram m or mm (position and velocity)' % ', '.join(PRESSURE_UNITS))
    parser.add_argument('--namespace', default=None, metavar='NS',
                        help='the namespace of the sim node that recorded the bags: its '
                             "topics, e.g. /t1/trigger, are read (default: the one the bag's "
                             'metadata names, else the root); --map overrides a topic; with '
                             "validate --live, the running sim node's namespace instead "
                             '(default /)')
    parser.add_argument('--map-file', metavar='YAML',
                        help='topics:, joints: and units: mappings (KEY: value) in one file; '
                             '--map, --joint and --unit override it')


def add_replay_arguments(parser):
    """Add the limits and replay options (validate and calibrate share them)."""
    parser.add_argument('--thresholds', metavar='FILE',
                        help='limits file (default: the packaged config/validate.yaml)')
    parser.add_argument('--max-pct', action='append', type=key_value, default=[],
                        metavar='SIGNAL=PCT', help='limit of the max %% error of a signal')
    parser.add_argument('--rms-pct', action='append', type=key_value, default=[],
                        metavar='SIGNAL=PCT', help='limit of the RMS %% error of a signal')
    parser.add_argument('--voltage', type=voltage, default=None,
                        help='constant battery voltage in V when the bag has none')
    parser.add_argument('--stamps', choices=('header', 'log'), default='header',
                        help='time of stamped messages: header stamp or bag log time '
                             '(default: %(default)s)')
    parser.add_argument('--lead', type=positive_float, default=None, metavar='S',
                        help='model time before the trigger press (default: from the '
                             'limits file, 0.5 s)')
    parser.add_argument('--pack', default=None, metavar='NAME',
                        help="the recorded voltage is this pack's terminal voltage (a name "
                             'such as cp2.0, or a file): the twin drives the motor with it '
                             "and leaves the pack's share of motor.resistance_ohm out "
                             '(default: cp2.0 for a bag of the node on a pack, whose '
                             "voltage is its pack's BatteryState on /battery; else the "
                             'source voltage behind the lumped fit)')
    parser.add_argument('--temperatures', choices=TEMPERATURE_CHOICES, default='recorded',
                        help='recorded: the twin at the winding and oil temperatures the bag '
                             'records at the press (thermal laws of the packaged '
                             "config/thermal_m18.yaml); calibration: at the calibration's "
                             "(default: %(default)s; a bag without them: the calibration's)")


def load_limits(path):
    """Read a limits file: {'lead_s': float, 'thresholds': {signal: {max_pct, rms_pct}}}."""
    path = path or os.path.join(config_dir(), THRESHOLDS_FILE)
    doc = read_yaml(path)
    if not isinstance(doc, dict) or not isinstance(doc.get('thresholds'), dict):
        raise UsageError('%s: expected a mapping with a "thresholds" section' % path)
    unknown = set(doc) - {'thresholds', 'lead_s'}
    if unknown:
        raise UsageError('%s: unknown key(s) %s' % (path, ', '.join(sorted(unknown))))
    limits = {}
    for name, entry in doc['thresholds'].items():
        if name not in SIGNAL_NAMES:
            raise UsageError('%s: unknown signal %r (signals: %s)'
                             % (path, name, ', '.join(SIGNAL_NAMES)))
        if not isinstance(entry, dict):
            raise UsageError('%s: thresholds.%s: expected a mapping' % (path, name))
        bad = set(entry) - set(LIMIT_FIELDS) - {'provenance'}
        if bad:
            raise UsageError('%s: thresholds.%s: unknown key(s) %s'
                             % (path, name, ', '.join(sorted(bad))))
        limits[name] = {f: _limit_value(entry.get(f), '%s: thresholds.%s.%s' % (path, name, f))
                        for f in LIMIT_FIELDS}
    lead = doc.get('lead_s', 0.5)
    if not isinstance(lead, (int, float)) or not 0.0 <= lead <= 10.0:
        raise UsageError('%s: lead_s must be a number of seconds in [0, 10]' % path)
    return float(lead), limits


def _limit_value(value, where):
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise UsageError('%s: expected a percentage, got %r' % (where, value)) from None
    if not math.isfinite(v) or v <= 0.0:
        raise UsageError('%s: expected a percentage > 0, got %r' % (where, value))
    return v


def apply_limit_options(limits, args):
    for field, pairs in (('max_pct', args.max_pct), ('rms_pct', args.rms_pct)):
        for name, value in pairs:
            if name not in SIGNAL_NAMES:
                raise UsageError('--%s %s: unknown signal (signals: %s)'
                                 % (field.replace('_', '-'), name, ', '.join(SIGNAL_NAMES)))
            limits.setdefault(name, {'max_pct': None, 'rms_pct': None})[field] = \
                _limit_value(value, '--%s %s' % (field.replace('_', '-'), name))
    return limits


REPORT_EXTENSIONS = ('.md', '.json', '.png')


def report_prefix(args):
    """Return the report files' path prefix (or None), checked before any work."""
    if args.out:
        if os.path.lexists(args.out) and not os.path.isdir(args.out):
            raise UsageError('--out %s: exists and is not a folder' % args.out)
        prefix = os.path.join(args.out, 'validate')
        if not os.path.isdir(args.out):
            check_output(args.out, '--out')  # its parent must exist and be writable
            return prefix
    else:
        prefix = args.report
    for ext in REPORT_EXTENSIONS if prefix else ():
        check_output(prefix + ext, '--out' if args.out else '--report')
    return prefix


def write_reports(cmp, args):
    prefix = report_prefix(args)
    if args.out:
        try:
            os.makedirs(args.out, exist_ok=True)
        except OSError as exc:
            raise UsageError('--out %s: %s' % (args.out, exc.strerror)) from None
    if not prefix:
        return []
    written = []
    with atomic_write(prefix + '.md') as fh:
        fh.write(report.markdown(cmp))
    with atomic_write(prefix + '.json') as fh:
        fh.write(report.to_json(cmp))
    with atomic_write(prefix + '.png', 'wb') as fh:
        report.plot(cmp, fh)
    written += [prefix + ext for ext in REPORT_EXTENSIONS]
    return written


def schedule_events(sched):
    """Return an InputSchedule as input changes [(t_s, topic key, value)], all at t = 0."""
    cols = (('trigger', sched.trigger > 0.5), ('retract', sched.retract > 0.5),
            ('battery_voltage', sched.voltage_v))
    events, last = [], {}
    for i, t in enumerate(sched.t_s):
        for key, col in cols:
            value = col[i].item()
            if i == 0 or value != last[key]:
                events.append((float(t), key, value))
                last[key] = value
    return events


def compare_live(rec, tool, args, *, limits, lead_s):
    """Feed the recording's inputs to a running sim node and compare what it published."""
    # on this host unless the caller chose otherwise; ROS_DOMAIN_ID is the caller's
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    try:
        import rclpy
        from ..node import live
    except ImportError as exc:
        raise UsageError('--live needs rclpy (%s)' % exc) from None
    pl = cmp_mod.plan(rec, lead_s=lead_s)
    sched, vsource, input_nan = cmp_mod.build_schedule(rec, pl.t0_ns, tool=tool,
                                                       voltage_v=args.voltage)
    context = rclpy.Context()
    rclpy.init(context=context, args=['validate'])
    try:
        run = live.run_live(schedule_events(sched), end_s=(pl.out_end_ns - pl.t0_ns) * 1e-9,
                            context=context, namespace=args.namespace or '/', node_name=args.node,
                            timeout_s=args.live_timeout, signals=[s.name for s in pl.present])
    except live.LiveError as exc:
        raise UsageError('--live: %s' % exc) from None
    finally:
        rclpy.try_shutdown(context=context)
    atm = tool.fluid.atmospheric_pressure_pa
    series = {}
    for sig in pl.present:
        if sig.name not in run.series:
            raise UsageError('--live: %s published nothing on %s'
                             % (run.node, live.STREAMS[sig.name][0]))
        stamp_ns, value = run.series[sig.name]
        series[sig.name] = (run.model_seconds(stamp_ns), value - atm if sig.pressure else value)
    twin = cmp_mod.Twin(
        series=series, edge_s=pl.lead_ns * 1e-9,
        model_time_s=run.wall_time_s * run.real_time_factor, wall_time_s=run.wall_time_s,
        cutoff_time_s=run.cutoff_after_press_s(),
        source='live node `%s` over DDS (real-time factor %g, %g Hz, %d inputs sent; the '
        'press took effect in the sample starting %+.2f ms from its publication)'
        % (run.node, run.real_time_factor, run.publish_rate_hz, run.inputs_sent,
           (run.press_ns - run.published_ns) * 1e-6))
    return cmp_mod.assess(rec, pl, twin, tool, connector=run.connector, thresholds=limits,
                          voltage_source=vsource, input_nan=input_nan)


def limits_and_lead(args):
    """Return the lead time [s] and the limits file with --max-pct / --rms-pct applied."""
    lead, limits = load_limits(args.thresholds)
    limits = apply_limit_options(limits, args)
    return (lead if args.lead is None else args.lead), limits


def open_recording(path, args, maps, atmospheric_pa):
    """
    Read a bag with the topics validate needs, in SI; BagError or UsageError if unusable.

    ``maps`` is ``mappings(args)``: (topics, joints, units).
    """
    mapped, joints, units = maps
    required = ['trigger'] + ([] if args.voltage is not None else ['battery_voltage'])
    required += [k for k in mapped if k not in required]
    # the node's topics under its namespace: given, or the one the bag names (issue 29:
    # a namespaced recording needed nine --map flags)
    # (with --live, --namespace is the running node's: the bag's topics are its own)
    given = None if getattr(args, 'live', False) else args.namespace
    ns = given if given is not None else reader.recorded_namespace(path)
    ns = '/' + ns.strip('/') if ns.strip('/') else ''
    names = {k: ns + name for k, name in reader.default_names().items()}
    # the node on a pack records no /battery_voltage: its pack's BatteryState on /battery
    # (the terminal voltage) is read instead, unless a voltage topic or --voltage is given
    fallbacks = ({} if 'battery_voltage' in mapped or args.voltage is not None
                 else {'battery_voltage': names['battery']})
    rec = reader.read_bag(path, dict(names, **mapped), required=required, stamps=args.stamps,
                          joints=joints, fallbacks=fallbacks)
    to_si(rec, units, atmospheric_pa)
    factor = rec.custom_data.get('real_time_factor', '1')
    if factor != '1':
        raise UsageError('%s: recorded by a node at real_time_factor %s: its stamps are '
                         'clock time, not model time; record at factor 1 to validate'
                         % (path, factor))
    return rec


def conditions_of(rec, args):
    """
    Return the compare.Conditions of a recording: its temperatures, whose voltage it is.

    The voltage is a pack's terminal voltage where ``--pack`` says so or where the node
    recorded one (``Recording.terminal_pack``: the node on a pack, whose BatteryState on
    /battery is read for the missing /battery_voltage, ``open_recording``; the node with
    ``battery_source`` topic): then ``--pack``'s pack, else the one the bag names, else
    ``DEFAULT_PACK``.  A voltage topic
    given with --map is the source voltage behind the lumped fit unless ``--pack`` says
    otherwise.  The part of motor.resistance_ohm that is not copper is the pack's share
    of the lumped fit (``DEFAULT_PACK``'s without a pack), as the monitor takes it.
    """
    recorded = None if args.voltage is not None else rec.terminal_pack(DEFAULT_PACK)
    terminal = args.voltage is None and (args.pack is not None or recorded is not None)
    name = args.pack or recorded or DEFAULT_PACK
    try:
        pack = load_pack(name)
    except (ParamError, OSError, ValueError) as exc:
        raise UsageError('--pack %s: %s' % (name, str(exc).splitlines()[0])) from None
    try:
        thermal = load_thermal() if args.temperatures == 'recorded' else None
    except (ParamError, OSError, ValueError) as exc:
        # the packaged thermal laws, not the pack: a broken install, not a bad --pack
        raise UsageError('--temperatures recorded: the packaged thermal file did not load '
                         '(%s); --temperatures calibration runs without it'
                         % str(exc).splitlines()[0]) from None
    return Conditions(thermal=thermal, share_ohm=pack.lumped_share_ohm(),
                      terminal_of=pack if terminal else None, pack_label=name)


def body(args):
    if args.live and args.set:
        raise UsageError('--set changes the offline model; with --live the running node '
                         'is the twin: set its parameters instead')
    report_prefix(args)  # a bad report path is refused before the bag is read
    lead, limits = limits_and_lead(args)
    tool = load_tool_args(args)
    check_voltage(tool, args.voltage)
    check_connector(tool, args.connector)
    try:
        rec = open_recording(args.bag, args, mappings(args), tool.fluid.atmospheric_pressure_pa)
        if args.live:
            cmp = compare_live(rec, tool, args, limits=limits, lead_s=lead)
        else:
            cmp = cmp_mod.compare(rec, tool, args.connector, thresholds=limits,
                                  voltage_v=args.voltage, lead_s=lead, overrides=args.set,
                                  conditions=conditions_of(rec, args))
    except BagError as exc:
        raise UsageError(str(exc)) from None
    del rec  # the report needs only the comparison (a bag of 10**6 samples: issue 29)
    written = write_reports(cmp, args)
    if not args.quiet:
        sys.stdout.write(report.markdown(cmp))
        for path in written:
            print('wrote %s' % path)
    return EXIT_OK if cmp.passed else EXIT_FAIL


def main(argv=None):
    return run_main('validate', add_arguments, body, argv, DESCRIPTION)


if __name__ == '__main__':
    sys.exit(main())
