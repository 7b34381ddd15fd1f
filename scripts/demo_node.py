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


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    env = environment(args)
    ros_args = args.ros_args
    if ros_args and ros_args[0] != '--ros-args':
        ros_args = ['--ros-args'] + ros_args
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
    print('\noperator summary:')
    print(op.stdout.rstrip() or '(no crimp completed)')
    print(watch_hint(env['ROS_DOMAIN_ID'], install=args.install))
    if op.returncode != 0:
        return op.returncode
    return 0 if sim_rc == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
