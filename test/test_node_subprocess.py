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
The installed node: colcon build into a temporary workspace, ``ros2 run``-style start.

``sim`` is resolved as ros2run does it (the ament index prefix that has the package, then
``lib/crimp_twin/sim``), started with the environment ``install/setup.bash`` would give
(AMENT_PREFIX_PATH, PYTHONPATH) plus this session's ROS_DOMAIN_ID and localhost discovery
(test/conftest.py), driven through a crimp over DDS and stopped with SIGINT.

Nothing here races the wall clock: the test waits for what the node reports (its
``ready:`` line on stderr, its latched IDLE, then CUTOFF and IDLE) for as long as the
process lives.  WATCHDOG_S only ends a wait on a process that hangs; on a loaded machine
a start that loads (or compiles) the kernels may take minutes, and that is not a failure.
"""

import os
import signal
import subprocess
import sys
import time

from crimp_twin.bag.reader import read_bag
from crimp_twin.node.action import HOME_TOLERANCE_M
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Bool, String

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGE = 'crimp_twin'
WATCHDOG_S = 900.0  # a hung process, not a slow one
ATM = 101325.0


def get_prefix_path(package, ament_prefix_path):
    """Return the first prefix whose ament index lists ``package`` (ament_index_python)."""
    for prefix in ament_prefix_path.split(os.pathsep):
        marker = os.path.join(prefix, 'share', 'ament_index', 'resource_index', 'packages',
                              package)
        if prefix and os.path.isfile(marker):
            return prefix
    return None


def get_executable_path(package, executable, ament_prefix_path):
    """Resolve ``ros2 run package executable``: ``<prefix>/lib/<package>/<executable>``."""
    prefix = get_prefix_path(package, ament_prefix_path)
    assert prefix is not None, 'package %s not in the ament index' % package
    path = os.path.join(prefix, 'lib', package, executable)
    assert os.path.isfile(path) and os.access(path, os.X_OK), path
    return path


@pytest.fixture(scope='module')
def workspace(ros_workspace):
    return ros_workspace


@pytest.fixture(scope='module')
def env(ros_env):
    return ros_env


def installed(env, executable):
    return get_executable_path(PACKAGE, executable, env['AMENT_PREFIX_PATH'])


def test_the_installed_package_is_the_one_imported(env, workspace):
    out = subprocess.run([sys.executable, '-c', 'import crimp_twin; print(crimp_twin.__file__)'],
                         env=env, cwd=str(workspace), capture_output=True, text=True,
                         timeout=60)
    assert out.stdout.strip().startswith(os.path.realpath(workspace / 'install')), \
        out.stdout + out.stderr


@pytest.mark.parametrize('executable, args, words', [
    ('sim', ['--ros-args', '-p', 'publish_rate_hz:=-5.0'], 'publish_rate_hz'),
    ('sim', ['--ros-args', '-p', 'connector:=nope'], 'unknown connector'),
    ('sim', ['--frobnicate'], 'unrecognized arguments'),
    ('sim', ['--ros-args', '-p', 'battery_source:=mains'],
     "'battery_source': expected one of pack, topic, ideal, got 'mains'"),
    ('operator', ['--crimps', '0'], '--crimps'),
    ('operator', ['--voltage', 'nan'], '--voltage'),
])
def test_bad_arguments_exit_2_with_one_line(env, workspace, executable, args, words):
    done = subprocess.run([installed(env, executable)] + args, env=env, cwd=str(workspace),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert words in done.stderr
    assert 'Traceback' not in done.stderr
    assert len([line for line in done.stderr.splitlines() if 'error' in line]) == 1


class Driver(Node):
    """Presses the trigger of the subprocess twin and watches it."""

    def __init__(self, context):
        super().__init__('crimp_driver', context=context)
        self.trigger = self.create_publisher(Bool, 'trigger', 10)
        self.retract = self.create_publisher(Bool, 'retract', 10)
        self.states = []
        self.pressure = None
        state_qos = rclpy.qos.QoSProfile(
            depth=1, reliability=rclpy.qos.ReliabilityPolicy.RELIABLE,
            durability=rclpy.qos.DurabilityPolicy.TRANSIENT_LOCAL)
        self.create_subscription(String, 'tool_state', lambda m: self.states.append(m.data),
                                 state_qos)
        self.create_subscription(FluidPressure, 'cylinder_pressure', self._on_pressure,
                                 qos_profile_sensor_data)
        self.peak = 0.0
        self.ram_m = None
        self.create_subscription(JointState, 'ram', lambda m: setattr(
            self, 'ram_m', m.position[0]), qos_profile_sensor_data)

    def _on_pressure(self, msg):
        self.pressure = msg.fluid_pressure
        self.peak = max(self.peak, msg.fluid_pressure)


def spin_until(executor, predicate, what, timeout, proc=None):
    end = time.monotonic() + timeout
    while not predicate():
        if proc is not None and proc.poll() is not None:
            raise AssertionError('sim exited (%s) while waiting for %s' % (proc.returncode, what))
        if time.monotonic() > end:
            raise AssertionError('timed out after %g s waiting for %s' % (timeout, what))
        executor.spin_once(timeout_sec=0.02)


def test_installed_sim_crimps_over_dds_and_stops_on_sigint(env, workspace):
    err_path = workspace / 'sim.err'
    with open(err_path, 'w') as err:
        proc = subprocess.Popen(
            [installed(env, 'sim'), '--ros-args', '-p', 'cutoff_pressure_bar:=30.0',
             '-p', 'record_bag:=%s' % (workspace / 'sim_bag')],
            env=env, cwd=str(workspace), stdout=subprocess.DEVNULL, stderr=err)
    context = rclpy.Context()
    rclpy.init(context=context)
    driver = Driver(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(driver)
    try:
        spin_until(executor, lambda: 'ready: ' in err_path.read_text(),
                   "the sim's ready line", WATCHDOG_S, proc)
        spin_until(executor, lambda: driver.states[-1:] == ['IDLE']
                   and driver.trigger.get_subscription_count() > 0
                   and driver.pressure is not None, 'discovery of the sim', WATCHDOG_S,
                   proc)
        assert abs(driver.pressure - ATM) < 0.1e5
        driver.trigger.publish(Bool(data=True))
        spin_until(executor, lambda: driver.states[-1] == 'CUTOFF', 'CUTOFF', WATCHDOG_S,
                   proc)
        assert driver.peak > ATM + 29e5
        driver.trigger.publish(Bool(data=False))
        spin_until(executor, lambda: driver.states[-1] == 'IDLE', 'IDLE', WATCHDOG_S, proc)
        # open the die (the operator's goals start from the ram at home)
        driver.retract.publish(Bool(data=True))
        spin_until(executor, lambda: driver.states[-1] == 'RETRACTING', 'RETRACTING',
                   WATCHDOG_S, proc)
        spin_until(executor, lambda: driver.pressure < ATM + 0.1e5, 'the pressure to fall',
                   WATCHDOG_S, proc)
        spin_until(executor, lambda: driver.ram_m is not None
                   and driver.ram_m <= HOME_TOLERANCE_M, 'the ram home', WATCHDOG_S, proc)
        driver.retract.publish(Bool(data=False))
        spin_until(executor, lambda: driver.states[-1] == 'IDLE', 'IDLE', WATCHDOG_S, proc)

        # the scripted operator, also as ros2 run would start it (its own waits are the
        # watchdog too: it ends on the node's answers)
        op = subprocess.run([installed(env, 'operator'), '--crimps', '1',
                             '--timeout', '%g' % WATCHDOG_S], env=env, cwd=str(workspace),
                            capture_output=True, text=True, timeout=2 * WATCHDOG_S)
        assert op.returncode == 0, op.stdout + op.stderr
        assert op.stdout.startswith('crimp 1: ') and ' J' in op.stdout
        assert proc.poll() is None
    finally:
        executor.shutdown()
        driver.destroy_node()
        rclpy.try_shutdown(context=context)
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        try:
            rc = proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise
    stderr = err_path.read_text()
    assert rc == 0, stderr
    assert 'Traceback' not in stderr, stderr
    assert 'cutoff: crimp 1 took' in stderr
    # SIGINT closed the recording: complete, under its own name
    assert not os.path.exists(str(workspace / 'sim_bag') + '.partial')
    rec = read_bag(str(workspace / 'sim_bag'), required=['trigger', 'ram', 'tool_state'])
    assert 'CUTOFF' in rec.series['tool_state'].text
