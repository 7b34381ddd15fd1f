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

"""Shared helpers of the command-line tools: validators, error handling, safe writes."""

import argparse
import math
import sys

from ..config import clip, DEFAULT_CONNECTOR, load_tool
from ..files import UsageError
from ..model.faults import FaultError, parse
from ..model.params import ParamError
from ..model.simulate import IntegrationError
from ..sweep import READINGS
from ..warmup import ensure_compiled

EXIT_OK = 0
EXIT_FAIL = 1
EXIT_USAGE = 2


class ArgumentParser(argparse.ArgumentParser):
    """argparse with a one-line error and exit status 2 (argparse's own convention)."""

    def error(self, message):
        self.exit(EXIT_USAGE, '%s: error: %s\n' % (self.prog, message))


def _number(text, low, strict):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError('expected a number, got %r' % text) from None
    if not math.isfinite(value) or value < low or (strict and value == low):
        raise argparse.ArgumentTypeError('expected a finite number %s %g, got %r'
                                         % ('>' if strict else '>=', low, text))
    return value


def positive_float(text):
    """``type=`` validator: a finite number > 0."""
    return _number(text, 0.0, True)


def nonneg_float(text):
    """``type=`` validator: a finite number >= 0."""
    return _number(text, 0.0, False)


def voltage(text):
    """
    ``type=`` validator: a finite battery voltage >= 0 [V].

    The upper limit is the pack's ``battery.max_voltage_v`` of the tool in use, known only
    once its parameter file is loaded: ``config.check_voltage`` applies it (the rule of
    ``model.params.voltage_problem``, which the node applies to its inputs).
    """
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError('expected a voltage in volts, got %r' % text) from None
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError('expected a finite voltage >= 0 V, got %r' % text)
    return value


def positive_int(text):
    """``type=`` validator: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError('expected an integer, got %r' % text) from None
    if value < 1:
        raise argparse.ArgumentTypeError('expected an integer >= 1, got %r' % text)
    return value


def fault(text):
    """``type=`` validator: one ``UNIT:MODE[:MAGNITUDE[:ONSET_S[:RAMP_S]]]`` (faults.py)."""
    try:
        return parse(text)
    except FaultError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_fault_argument(parser, what='the run'):
    """``--fault`` (repeatable), the shared fault interface of docs/faults.md."""
    parser.add_argument('--fault', type=fault, action='append', default=[],
                        metavar='UNIT:MODE[:MAG[:ONSET_S[:RAMP_S]]]',
                        help='inject a fault into %s (repeatable; units, modes and ranges '
                             'in docs/faults.md), e.g. sensor:stuck:0 or '
                             'piston_seal:blowby:3:2:5' % what)


def run_main(prog, add_arguments, body, argv=None, description=None, kernels=True):
    """
    Parse ``argv`` and run ``body(args)``; user errors become one line and exit 2.

    With ``kernels``, a cache that holds no compiled kernels for this machine is filled
    first, with progress lines (``crimp_twin.warmup.ensure_compiled``).
    """
    parser = ArgumentParser(prog=prog, description=description)
    add_arguments(parser)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2): a status, not a raise
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    try:
        if kernels:
            ensure_compiled(prog)
        return body(args)
    except (UsageError, ParamError) as exc:
        print('%s: error: %s' % (prog, clip(exc, 1000)), file=sys.stderr)
        return EXIT_USAGE
    except IntegrationError as exc:
        print('%s: error: %s' % (prog, clip(exc, 1000)), file=sys.stderr)
        return EXIT_FAIL
    except KeyboardInterrupt:
        print('%s: interrupted' % prog, file=sys.stderr)
        return 130


def rcl_message(exc):
    """Return rcl's error text without the C source locations it appends."""
    return str(exc).splitlines()[0].split(', at /')[0]


def have_rclpy(prog):
    """Return True if rclpy imports; else say so in one line on stderr and return False."""
    try:
        import rclpy  # noqa: F401
        import rclpy.utilities  # noqa: F401
    except ImportError as exc:
        print('%s: error: needs ROS 2 (rclpy), which is not importable (%s): source a ROS 2 '
              'install, or pip install the wheels of requirements-ros.txt' % (prog, exc),
              file=sys.stderr)
        return False
    return True


def parse_ros_cli(prog, argv, add_arguments, description=None):
    """
    Parse the own options of a ROS command line, leaving ``--ros-args ...`` to rclpy.

    Returns the parsed arguments, or an int exit status (0 for --help, 2 for a usage or
    ROS-argument error, reported as one line; 2 also when rclpy is missing).
    """
    parser = ArgumentParser(prog=prog, description=description)
    add_arguments(parser)
    if {'-h', '--help'} & set(argv[:argv.index('--ros-args')] if '--ros-args' in argv
                              else argv):
        parser.print_help()  # help needs no ROS
        return EXIT_OK
    if not have_rclpy(prog):
        return EXIT_USAGE
    # rclpy only here: the offline tools run without ROS
    from rclpy.utilities import remove_ros_args
    try:
        own = remove_ros_args([prog] + argv)[1:]
    except Exception as exc:  # noqa: B902  (rcl's argument errors are RCLError)
        print('%s: error: %s' % (prog, rcl_message(exc)), file=sys.stderr)
        return EXIT_USAGE
    try:
        return parser.parse_args(own)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE


def load_tool_args(args):
    """Load the parameter file named by ``--params`` with the ``--set`` overrides."""
    return load_tool(getattr(args, 'params', None), getattr(args, 'set', None) or ())


def add_params_arguments(parser):
    """Add ``--params``, ``--connector`` and ``--set`` to a parser."""
    parser.add_argument('--params', metavar='FILE',
                        help='tool parameter file (default: the packaged M18 file)')
    parser.add_argument('--connector', default=DEFAULT_CONNECTOR,
                        help='application load by name (default: %(default)s)')
    parser.add_argument('--set', action='append', metavar='KEY=VALUE', default=[],
                        help='override a parameter by its dotted YAML path, repeatable, '
                             'e.g. --set gear.ratio=25')


def add_reading_argument(parser, default):
    """Add ``--reading`` (the reading of the design study) and its former name ``--scaling``."""
    parser.add_argument('--reading', choices=READINGS, default=default,
                        help='reading of the design study: physical (pump losses, piston mass '
                             "and dead volume scale with the piston), paper (the paper's "
                             'procedure: only ratio, efficiency and piston change) or '
                             "as-computed (paper plus the paper's slip: the cam torque keeps "
                             'the as-is piston area; docs/validation.md) (default: %(default)s)')
    parser.add_argument('--scaling', dest='reading', choices=READINGS[:2],
                        help='former name of --reading (physical or paper)')
