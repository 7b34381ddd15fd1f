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
``source .venv/setup.bash`` makes the ``make venv`` environment behave as a ROS install.

A checkout is laid out as ``make venv`` and ``make build`` leave it: this interpreter's
environment as ``.venv`` (with scripts/venv_setup.bash as its setup.bash) and the
session's colcon install as ``install``; ``ros2 interface``, ``ros2 pkg``, ``ros2 run``
and ``ros2 launch`` then run from a shell that has nothing else set.
"""

import os
import shutil
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def make_checkout(tmp_path, ros_workspace):
    """Lay out a checkout as make venv and make build leave it; return it and a bare env."""
    checkout = tmp_path / 'checkout'
    venv = checkout / '.venv'
    venv.mkdir(parents=True)
    for name in os.listdir(sys.prefix):
        (venv / name).symlink_to(os.path.join(sys.prefix, name))
    shutil.copy(os.path.join(REPO, 'scripts', 'venv_setup.bash'), str(venv / 'setup.bash'))
    (checkout / 'install').symlink_to(ros_workspace / 'install')
    env = {'PATH': '/usr/bin:/bin', 'HOME': str(tmp_path), 'LANG': 'C.UTF-8',
           'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
           'ROS_DOMAIN_ID': os.environ['ROS_DOMAIN_ID']}
    return checkout, venv, env


def test_venv_setup_gives_ros2_its_packages_and_ours(ros2, ros_workspace, tmp_path):
    checkout, venv, env = make_checkout(tmp_path, ros_workspace)
    script = ('source .venv/setup.bash && echo "APP=$AMENT_PREFIX_PATH" && '
              'ros2 interface show std_msgs/msg/Bool && '
              'ros2 pkg executables crimp_twin && '
              'ros2 run crimp_twin compile --check && '
              'ros2 launch crimp_twin sim.launch.py --show-args')
    done = subprocess.run(['bash', '-c', script], cwd=str(checkout), env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    out = done.stdout
    prefixes = out.split('APP=', 1)[1].splitlines()[0].split(':')
    # install/setup.bash (colcon's) may add the workspace by its real path as well, when
    # the session's install is a link to another tree: one prefix, named twice
    real = []
    for prefix in prefixes:
        if os.path.realpath(prefix) not in real:
            real.append(os.path.realpath(prefix))
    # the session's workspace may chain an underlay (the checkout's install/ holding
    # crimp_twin_interfaces, see conftest.ros_workspace): it comes between the two
    underlay = (ros_workspace / 'underlay').read_text().strip()
    assert real == ([os.path.realpath(checkout / 'install')]
                    + ([os.path.realpath(underlay)] if underlay else [])
                    + [os.path.realpath(venv)])
    assert 'bool data' in out
    assert 'crimp_twin sim\n' in out and 'crimp_twin compile\n' in out
    assert 'compile: compiled kernels in' in out
    assert "'namespace':" in out and "'params_file':" in out


def test_the_demo_hint_works_pasted_into_a_fresh_shell(ros2, ros_workspace, tmp_path):
    """Issue 29.12: the hint said `source install/setup.bash`, which gave ros2: not found."""
    from helpers import script_module
    checkout, _, env = make_checkout(tmp_path, ros_workspace)
    hint = script_module('demo_node').watch_hint('77', root=str(checkout))
    lines = [line.strip() for line in hint.splitlines()]
    setup = lines.index(next(line for line in lines if line.startswith('source ')))
    assert lines[setup + 1].startswith('export ROS_DOMAIN_ID=77 ')
    pasted = '\n'.join(lines[setup:setup + 2]) + (
        '\necho "DISTRO=$ROS_DISTRO VERSION=$ROS_VERSION DOMAIN=$ROS_DOMAIN_ID"'
        '\nros2 pkg executables crimp_twin\n')
    elsewhere = tmp_path / 'elsewhere'  # a fresh shell, in any folder
    elsewhere.mkdir()
    env.pop('ROS_DOMAIN_ID')
    done = subprocess.run(['bash', '-e', '-c', pasted], cwd=str(elsewhere), env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    # rclpy 9 is Kilted's (REP 2000), as the wheels of requirements-ros.txt are
    import importlib.metadata
    assert importlib.metadata.version('rclpy').startswith('9.')
    assert 'DISTRO=kilted VERSION=2 DOMAIN=77' in done.stdout
    assert 'crimp_twin sim\n' in done.stdout
