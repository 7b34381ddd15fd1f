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

import math
import os
import sys

from .common import (add_params_arguments, atomic_write, EXIT_FAIL, EXIT_OK, load_tool_args,
                     positive_float, run_main, UsageError, voltage)

DESCRIPTION = ('Drive the twin offline with the trigger and voltage recorded in a rosbag2 bag '
               'and compare its outputs with the recorded ones: max error, max %% error and '
               "RMS error per signal (the paper's Table 1). Exit 0: all within the limits, "
               '1: a limit exceeded, 2: unusable input.')
THRESHOLDS_FILE = 'validate.yaml'
LIMIT_FIELDS = ('max_pct', 'rms_pct')


def key_value(text):
    """``type=`` validator: KEY=VALUE."""
    import argparse
    if '=' not in text or not text.split('=', 1)[0].strip() or not text.split('=', 1)[1]:
        raise argparse.ArgumentTypeError('expected KEY=VALUE, got %r' % text)
    key, value = text.split('=', 1)
    return key.strip(), value.strip()


def add_arguments(parser):
    parser.add_argument('bag', metavar='BAG', help='rosbag2 bag folder (or .mcap / .db3 file)')
    add_params_arguments(parser)
    parser.add_argument('--map', action='append', type=key_value, default=[],
                        metavar='KEY=TOPIC',
                        help='bag topic of a node topic, repeatable, e.g. '
                             "--map trigger=/tool/trigger (keys: the node's topic names); "
                             'a mapped topic must be in the bag')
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
    parser.add_argument('--report', metavar='PREFIX',
                        help='write PREFIX.md, PREFIX.json and PREFIX.png')
    parser.add_argument('--out', metavar='DIR',
                        help='write DIR/validate.md, .json and .png (DIR is created)')
    parser.add_argument('--live', action='store_true',
                        help='feed the inputs to a running sim node over DDS instead of the '
                             'offline model (needs rclpy)')
    parser.add_argument('--quiet', action='store_true', help='no report on stdout')


def load_limits(path):
    """Read a limits file: {'lead_s': float, 'thresholds': {signal: {max_pct, rms_pct}}}."""
    from ..bag.compare import SIGNAL_NAMES
    from ..config import config_dir, read_yaml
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
    from ..bag.compare import SIGNAL_NAMES
    for field, pairs in (('max_pct', args.max_pct), ('rms_pct', args.rms_pct)):
        for name, value in pairs:
            if name not in SIGNAL_NAMES:
                raise UsageError('--%s %s: unknown signal (signals: %s)'
                                 % (field.replace('_', '-'), name, ', '.join(SIGNAL_NAMES)))
            limits.setdefault(name, {'max_pct': None, 'rms_pct': None})[field] = \
                _limit_value(value, '--%s %s' % (field.replace('_', '-'), name))
    return limits


def topic_names(pairs):
    from ..bag.topics import BY_KEY
    names = {}
    for key, topic in pairs:
        if key not in BY_KEY or BY_KEY[key].role == 'meta':
            raise UsageError('--map %s=%s: unknown topic key %r (keys: %s)' % (
                key, topic, key, ', '.join(k for k, t in BY_KEY.items() if t.role != 'meta')))
        names[key] = topic if topic.startswith('/') else '/' + topic
    return names


def write_reports(cmp, args):
    from ..bag import report
    if args.out:
        try:
            os.makedirs(args.out, exist_ok=True)
        except OSError as exc:
            raise UsageError('--out %s: %s' % (args.out, exc.strerror)) from None
        prefix = os.path.join(args.out, 'validate')
    else:
        prefix = args.report
    if not prefix:
        return []
    written = []
    with atomic_write(prefix + '.md') as fh:
        fh.write(report.markdown(cmp))
    with atomic_write(prefix + '.json') as fh:
        fh.write(report.to_json(cmp))
    with atomic_write(prefix + '.png', 'wb') as fh:
        report.plot(cmp, fh)
    written += [prefix + ext for ext in ('.md', '.json', '.png')]
    return written


def body(args):
    from ..bag import BagError
    from ..bag import compare as cmp_mod
    from ..bag import reader
    from ..bag import report
    if args.live:
        raise UsageError('--live is not available yet: it needs the sim node '
                         '(crimp_twin/node/sim_node.py); see docs/bags.md for the '
                         'ros2 bag play recipe')
    lead, limits = load_limits(args.thresholds)
    limits = apply_limit_options(limits, args)
    if args.lead is not None:
        lead = args.lead
    tool = load_tool_args(args)
    if args.connector not in tool.connectors:
        raise UsageError('unknown connector %r (known: %s)'
                         % (args.connector, ', '.join(sorted(tool.connectors))))
    mapped = topic_names(args.map)
    required = ['trigger'] + ([] if args.voltage is not None else ['battery_voltage'])
    required += [k for k in mapped if k not in required]
    try:
        rec = reader.read_bag(args.bag, mapped, required=required, stamps=args.stamps)
        cmp = cmp_mod.compare(rec, tool, args.connector, thresholds=limits,
                              voltage_v=args.voltage, lead_s=lead, overrides=args.set)
    except BagError as exc:
        raise UsageError(str(exc)) from None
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
