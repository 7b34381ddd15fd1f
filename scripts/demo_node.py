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
Demo of the node (``make demo``): start ``sim``, run the operator for one crimp, stop.

Twice: the node as configured (its defaults: the CP2.0 pack in the loop,
``battery_source: pack``, and the ``--ros-args`` given), then, unless ``--no-ideal`` or
the first run was on it, on the ideal source (``battery_source:=ideal``, the paper's
reading: the as-is crimp, 2623.1 J and 11.378 s).  After each run its first crimp is
printed beside the offline reference of the same source and state
(``twin.core.reference_crimp``: the whole-crimp integrator from rest) and their
difference; the node's own crimp is its goal's result, to the operator's 1 ms and 0.1 J.
The reference takes ``params_file``, ``connector``, ``cutoff_pressure_bar``,
``initial_voltage_v``, ``battery_source``, ``battery_pack`` and ``ambient_temperature_c``
from the ``-p NAME:=VALUE`` of ``--ros-args`` (not from a parameter file).

Runs ``python -m crimp_twin sim`` from this source tree, or, with ``--install PREFIX``,
the colcon-installed executables resolved as ``ros2 run`` does (``PREFIX/lib/crimp_twin``)
with the environment ``PREFIX/setup.bash`` would give.  Every process runs with
localhost-only discovery on one ROS domain (``--domain-id``, else $ROS_DOMAIN_ID, else
a free one, crimp_twin.rosenv).  The node's log goes to stderr; the operator's summary to stdout.
"""

import argparse
import os
import shlex
import signal
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from crimp_twin.rosenv import pin_to_localhost  # noqa: E402
PACKAGE = 'crimp_twin'

WATCH = """
To watch the twin, paste into another shell (same ROS_DOMAIN_ID, localhost only):
  source {setup}
  export ROS_DOMAIN_ID={domain} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
  ros2 run crimp_twin sim
  ros2 topic echo /tool_state
  ros2 topic echo /cylinder_pressure --field fluid_pressure
  ros2 topic echo /diagnostics
  ros2 topic pub --once /trigger std_msgs/msg/Bool '{{data: true}}'
  ros2 service call /crimp_twin/reset std_srvs/srv/Trigger
  ros2 param set /crimp_twin real_time_factor 2.0
  ros2 run crimp_twin operator --crimps 3
"""


def watch_hint(domain, root=ROOT, install=None):
    """
    Return the closing hint, to paste into a fresh shell.

    Its first line sources the checkout's ``.venv/setup.bash`` (the venv, ``ros2`` and
    the colcon install, ROS_DISTRO and ROS_VERSION), by its absolute path, so that it
    works from any folder; without that venv (a ROS 2 install of the machine's own, which
    the shell has sourced), the install's ``setup.bash``.
    """
    setup = os.path.join(root, '.venv', 'setup.bash')
    if not os.path.isfile(setup):
        setup = os.path.join(os.path.abspath(install or os.path.join(root, 'install')),
                             'setup.bash')
    return WATCH.format(setup=shlex.quote(setup), domain=domain)


def parse_args(argv):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--install', metavar='PREFIX', default=None,
                        help='colcon install prefix to run the installed executables from')
    parser.add_argument('--domain-id', type=int, default=None)
    parser.add_argument('--crimps', type=int, default=1)
    parser.add_argument('--timeout', type=float, default=90.0,
                        help='operator timeout, s (the first start may compile the model)')
    parser.add_argument('--no-ideal', action='store_true',
                        help='only the node as configured, not also on the ideal source')
    parser.add_argument('--ros-args', dest='ros_args', nargs=argparse.REMAINDER, default=[],
                        help='passed to sim, e.g. --ros-args -p cutoff_pressure_bar:=300.0')
    return parser.parse_args(argv)


def environment(args):
    """Localhost discovery, one domain and, for an install prefix, its setup.bash paths."""
    env = pin_to_localhost(args.domain_id)
    if args.install:
        prefix = os.path.abspath(args.install)
        site = os.path.join(prefix, 'lib', 'python%d.%d' % sys.version_info[:2],
                            'site-packages')
        additions = (('AMENT_PREFIX_PATH', prefix), ('PYTHONPATH', site))
    else:
        additions = (('PYTHONPATH', ROOT),)
    for name, value in additions:
        env[name] = os.pathsep.join(p for p in (value, env.get(name)) if p)
    return env


def command(args, env, executable):
    """Return the argv of ``ros2 run crimp_twin EXECUTABLE`` (or its python -m twin)."""
    if not args.install:
        return [sys.executable, '-m', PACKAGE, executable]
    for prefix in env['AMENT_PREFIX_PATH'].split(os.pathsep):
        marker = os.path.join(prefix, 'share', 'ament_index', 'resource_index', 'packages',
                              PACKAGE)
        if prefix and os.path.isfile(marker):
            path = os.path.join(prefix, 'lib', PACKAGE, executable)
            if os.access(path, os.X_OK):
                return [path]
            break
    raise SystemExit('demo_node: %s is not installed under %s (run make build)'
                     % (executable, args.install))


# the node's settings the offline reference follows, and how -p gives each
REFERENCE_PARAMETERS = {'params_file': str, 'connector': str, 'cutoff_pressure_bar': float,
                        'initial_voltage_v': float, 'battery_source': str,
                        'battery_pack': str, 'ambient_temperature_c': float}


def node_settings(ros_args):
    """Return {name: value} of REFERENCE_PARAMETERS that ``-p NAME:=VALUE`` in ``ros_args`` set."""
    found = {}
    for flag, given in zip(ros_args, ros_args[1:]):
        name, sep, value = given.partition(':=')
        if flag in ('-p', '--param') and sep and name in REFERENCE_PARAMETERS:
            found[name] = REFERENCE_PARAMETERS[name](value)
    return found


def reference(given):
    """
    Return (words, CrimpSummary): the offline crimp of a fresh node with ``given`` settings.

    The node's defaults (node/settings.py) where ``given`` has none; the first crimp of a
    fresh node is that of a fresh twin (``twin.core.reference_crimp``).
    """
    from crimp_twin.config import DEFAULT_CONNECTOR, load_pack, load_tool
    from crimp_twin.node import settings
    from crimp_twin.twin.core import reference_crimp
    tool = load_tool(given.get('params_file') or None)
    source = given.get('battery_source', settings.DEFAULT_BATTERY_SOURCE)
    name = given.get('battery_pack', settings.DEFAULT_BATTERY_PACK)
    ambient = given.get('ambient_temperature_c', settings.DEFAULT_AMBIENT_C)
    voltage = given.get('initial_voltage_v', tool.battery.nominal_voltage_v)
    cutoff_bar = given.get('cutoff_pressure_bar', tool.electronics.cutoff_pressure_pa / 1e5)
    battery = None if source == 'ideal' else load_pack(name)
    summary = reference_crimp(tool, given.get('connector', DEFAULT_CONNECTOR),
                              voltage_v=voltage, cutoff_pressure_pa=cutoff_bar * 1e5,
                              battery_source=source, battery=battery, ambient_c=ambient)
    words = {'pack': 'the %s pack in the loop at its file state, the tool and cells at %g degC'
                     % (name, ambient),
             'topic': 'battery_voltage %g V as the %s terminal voltage at the tool'
                      % (voltage, name),
             'ideal': "the ideal source at %g V, the paper's reading" % voltage}[source]
    return 'battery_source %s: %s' % (source, words), summary


def first_crimp(text):
    """Return (time_s, energy_j) of the operator's line ``crimp 1: T s, E J``, or None."""
    for line in text.splitlines():
        if line.startswith('crimp 1: '):
            t, e = line[len('crimp 1: '):].split(',')
            return float(t.split()[0]), float(e.split()[0])
    return None


def compared(node, ref):
    """Return the line of the node's first crimp beside the offline reference."""
    line = ('offline reference (twin.core.reference_crimp): %.3f s, %.1f J'
            % (ref.crimp_time_s, ref.energy_j))
    if node is None:
        return line
    return line + '; node - offline: %+.3f s, %+.2f %% energy' % (
        node[0] - ref.crimp_time_s, 100.0 * (node[1] / ref.energy_j - 1.0))


def run_node(args, env, ros_args):
    """Start sim with ``ros_args``, run the operator, stop sim; return (op, sim_rc)."""
    sim = subprocess.Popen(command(args, env, 'sim') + ros_args, env=env, cwd=ROOT)
    try:
        op = subprocess.run(command(args, env, 'operator')
                            + ['--crimps', str(args.crimps), '--timeout', str(args.timeout)],
                            env=env, cwd=ROOT, stdout=subprocess.PIPE, text=True)
    finally:
        if sim.poll() is None:
            sim.send_signal(signal.SIGINT)
        try:
            sim_rc = sim.wait(timeout=30)
        except subprocess.TimeoutExpired:
            sim.kill()
            sim_rc = sim.wait()
    return op, sim_rc


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    env = environment(args)
    ros_args = args.ros_args
    if ros_args and ros_args[0] != '--ros-args':
        ros_args = ['--ros-args'] + ros_args
    runs = [ros_args]
    if not args.no_ideal and node_settings(ros_args).get('battery_source') != 'ideal':
        runs.append((ros_args or ['--ros-args']) + ['-p', 'battery_source:=ideal'])
    status = 0
    for run_args in runs:
        words, ref = reference(node_settings(run_args))
        op, sim_rc = run_node(args, env, run_args)
        print('\noperator summary (%s):' % words)
        print(op.stdout.rstrip() or '(no crimp completed)')
        print(compared(first_crimp(op.stdout), ref))
        status = status or op.returncode or (0 if sim_rc == 0 else 1)
    print(watch_hint(env['ROS_DOMAIN_ID'], install=args.install))
    return status


if __name__ == '__main__':
    sys.exit(main())
