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
The package through the real ``ros2`` client: launch, param, topic, lifecycle.

The client is the one of this environment (the ros-tools wheels) or of a ROS 2 install;
without either the tests skip (conftest.ros2).  Each command runs with ``--no-daemon``, so
no ros2 daemon outlives the test, on this session's domain and on localhost only.  The
colcon build compiled the model's kernels into the install tree; the timeouts stay
generous for a loaded machine, and every wait is a poll for an outcome, not a timing
assertion.
"""

import importlib.util
import os
import signal
import subprocess
import time

from crimp_twin.config import DEFAULT_CONNECTOR
import pytest

START_TIMEOUT_S = 240.0
# no daemon to outlive the test; and discovery gets longer than the default half second.
# A command waits its spin time more than once (`ros2 param get` took 14.8 s with 5 s, 6.5 s
# with 2 s, on a loaded machine); a discovery that needs longer is retried (ros2_until).
NO_DAEMON = ('--no-daemon', '--spin-time', '2')


@pytest.fixture(scope='module')
def env(ros_env):
    if importlib.util.find_spec('composition_interfaces') is None:
        # launch_ros.actions imports it: a ROS 2 install has it, the PyPI wheels do not
        pytest.skip('no composition_interfaces (launch_ros needs it): install the wheels of '
                    '../shared/ros-tools (make venv) or source a ROS 2 install')
    return dict(ros_env)


def ros2_until(ros2, env, args, expect, timeout=120.0, log=None):
    """Run ``ros2 ARGS`` until its output holds ``expect`` (discovery takes a while)."""
    end = time.monotonic() + timeout
    while True:
        done = subprocess.run([ros2] + list(args), env=env, capture_output=True, text=True,
                              timeout=max(timeout, 60.0))
        if expect in done.stdout + done.stderr:
            return done.stdout + done.stderr
        if time.monotonic() > end:
            raise AssertionError('ros2 %s: no %r after %g s:\n%s%s%s'
                                 % (' '.join(args), expect, timeout, done.stdout, done.stderr,
                                    '' if log is None else '\nnode output:\n' + log.output()))
        time.sleep(1.0)


class Started:
    """A process in a session of its own, its output in a file; stopped as by Ctrl-C."""

    def __init__(self, argv, env, path):
        self.path = path
        # PYTHONFAULTHANDLER: a process that does not stop dumps its threads' stacks
        with open(path, 'w') as out:
            self.proc = subprocess.Popen(argv, env=dict(env, PYTHONFAULTHANDLER='1'),
                                         stdout=out, stderr=subprocess.STDOUT,
                                         start_new_session=True)

    def output(self):
        with open(self.path, 'r', errors='replace') as fh:
            return fh.read()

    def wait_for(self, text, timeout=START_TIMEOUT_S):
        end = time.monotonic() + timeout
        while text not in self.output():
            assert self.proc.poll() is None or text in self.output(), \
                'exited (%s) before %r:\n%s' % (self.proc.returncode, text, self.output())
            assert time.monotonic() < end, \
                'no %r after %g s:\n%s' % (text, timeout, self.output())
            time.sleep(0.5)

    def stop(self):
        """Ctrl-C: SIGINT to the process group (ros2 run leaves its child to the terminal's)."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
        try:
            return self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            # where it hangs, for the report: faulthandler dumps every thread on SIGABRT
            os.killpg(self.proc.pid, signal.SIGABRT)  # the group of this process only
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
            raise AssertionError('no exit 60 s after SIGINT; the stacks at SIGABRT:\n'
                                 + self.output()) from None


def test_sim_yaml_applies_under_any_namespace():
    import yaml
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(root, 'config', 'sim.yaml')) as fh:
        doc = yaml.safe_load(fh)
    assert list(doc) == ['/**'] and 'ros__parameters' in doc['/**']


def test_ros2_launch_namespace_parameter_file_and_operator(ros2, env, tmp_path):
    share = os.path.join(env['AMENT_PREFIX_PATH'].split(os.pathsep)[0], 'share', 'crimp_twin')
    assert os.path.isfile(os.path.join(share, 'launch', 'sim.launch.py'))
    with open(os.path.join(share, 'config', 'sim.yaml')) as fh:
        text = fh.read()
    assert 'max_lag_s: 0.1' in text
    params = tmp_path / 'mine.yaml'
    params.write_text(text.replace('max_lag_s: 0.1', 'max_lag_s: 0.25'))
    launch = Started([ros2, 'launch', 'crimp_twin', 'sim.launch.py', 'namespace:=tool1',
                      'params_file:=%s' % params, 'publish_rate_hz:=50', 'operator:=true',
                      'crimps:=1'], env, str(tmp_path / 'launch.out'))
    try:
        launch.wait_for('crimp 1: ')
        assert '[tool1.crimp_twin]' in launch.output()
        # the file keyed /** reached the node under /tool1; the argument overrode the rate
        ros2_until(ros2, env, ['param', 'get', *NO_DAEMON, '/tool1/crimp_twin',
                               'max_lag_s'], 'Double value is: 0.25')
        ros2_until(ros2, env, ['param', 'get', *NO_DAEMON, '/tool1/crimp_twin',
                               'publish_rate_hz'], 'Double value is: 50.0')
    finally:
        rc = launch.stop()
    out = launch.output()
    assert rc == 0, out
    assert 'Traceback' not in out, out
    assert out.count('process has finished cleanly') == 2, out


@pytest.fixture(scope='module')
def sim(ros2, env, tmp_path_factory):
    """``ros2 run crimp_twin sim`` under /cli, running for the tests below."""
    folder = tmp_path_factory.mktemp('sim')
    node = Started([ros2, 'run', 'crimp_twin', 'sim', '--ros-args', '-r', '__ns:=/cli'], env,
                   str(folder / 'sim.out'))
    try:
        node.wait_for('ready: ')
        yield node
    finally:
        rc = node.stop()
    assert rc == 0, node.output()


def test_ros2_topic_echo_with_reliable_qos_gets_the_streams(ros2, env, sim):
    out = ros2_until(ros2, env, ['topic', 'echo', *NO_DAEMON, '--once',
                                 '--qos-reliability', 'reliable', '/cli/ram'], 'position:')
    assert 'ram' in out and 'effort:' in out


def test_ros2_param_describe_shows_type_and_range(ros2, env, sim):
    out = ros2_until(ros2, env, ['param', 'describe', *NO_DAEMON, '/cli/crimp_twin',
                                 'real_time_factor'], 'Type: double')
    from crimp_twin.node.settings import RTF_MAX, RTF_MIN
    assert 'Min value: %r' % RTF_MIN in out and 'Max value: %r' % RTF_MAX in out
    out = ros2_until(ros2, env, ['param', 'describe', *NO_DAEMON, '/cli/crimp_twin',
                                 'connector'], 'Type: string')
    assert 'Read only: true' in out.replace('True', 'true')


def test_ros2_param_set_an_integer_keeps_the_double(ros2, env, sim):
    ros2_until(ros2, env, ['param', 'set', *NO_DAEMON, '/cli/crimp_twin',
                           'real_time_factor', '1'], 'Set parameter successful')
    ros2_until(ros2, env, ['param', 'get', *NO_DAEMON, '/cli/crimp_twin',
                           'real_time_factor'], 'Double value is: 1.0')
    out = ros2_until(ros2, env, ['param', 'set', *NO_DAEMON, '/cli/crimp_twin',
                                 'publish_rate_hz', '5000'], 'Setting parameter failed',
                     log=sim)
    assert 'out of range' in out


def test_ros2_refuses_a_set_point_no_crimp_reaches(ros2, env, sim):
    """Issue 29.2, through the real client: 1e-300 bar was accepted, and a goal succeeded."""
    out = ros2_until(ros2, env, ['param', 'set', *NO_DAEMON, '/cli/crimp_twin',
                                 'cutoff_pressure_bar', '1.0e-300'],
                     'Setting parameter failed', log=sim)
    assert 'cutoff_pressure_bar' in out
    if importlib.util.find_spec('ros2action') is None:
        pytest.skip('the ros2 command here lacks the action verb (ros2action)')
    for goal, words in (('{cutoff_pressure_pa: 1.0e-295}', 'got 1e-295 Pa'),
                        ('{voltage_v: 5.0e-324}', 'below the pack minimum')):
        done = subprocess.run([ros2, 'action', 'send_goal', '/cli/crimp_twin/crimp',
                               'crimp_twin_interfaces/action/Crimp', goal], env=env,
                              capture_output=True, text=True, timeout=300)
        assert 'Goal was rejected' in done.stdout + done.stderr, done.stdout + done.stderr
        # the reason: the node's last_rejection (its warning is rate-limited to one per 5 s),
        # in full and with YAML's line folding undone
        end = time.monotonic() + 120.0
        while True:
            echo = subprocess.run([ros2, 'topic', 'echo', *NO_DAEMON, '--once', '--full-length',
                                   '/diagnostics'], env=env, capture_output=True, text=True,
                                  timeout=120)
            if words in ' '.join(echo.stdout.split()):
                break
            assert time.monotonic() < end, echo.stdout + echo.stderr + sim.output()


def test_ros2_run_refuses_an_undeclared_parameter(ros2, env):
    out = subprocess.run([ros2, 'run', 'crimp_twin', 'sim', '--ros-args', '-p',
                          'publish_rate:=50.0'], env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 2
    assert "unknown parameter 'publish_rate'" in out.stderr and 'Traceback' not in out.stderr


def test_ros2_lifecycle_set_drives_sim_managed_and_shutdown_closes_the_bag(
        ros2, env, tmp_path):
    bag = tmp_path / 'managed_bag'
    node = Started([ros2, 'run', 'crimp_twin', 'sim_managed', '--ros-args', '-r',
                    '__ns:=/lc', '-p', 'record_bag:=%s' % bag], env, str(tmp_path / 'lc.out'))
    name = '/lc/crimp_twin'
    try:
        ros2_until(ros2, env, ['lifecycle', 'get', *NO_DAEMON, name], 'unconfigured')
        assert not os.path.exists(str(bag) + '.partial')
        ros2_until(ros2, env, ['lifecycle', 'set', *NO_DAEMON, name, 'configure'],
                   'Transitioning successful', timeout=START_TIMEOUT_S)
        ros2_until(ros2, env, ['lifecycle', 'get', *NO_DAEMON, name], 'inactive')
        assert os.path.isdir(str(bag) + '.partial')
        ros2_until(ros2, env, ['lifecycle', 'set', *NO_DAEMON, name, 'activate'],
                   'Transitioning successful')
        ros2_until(ros2, env, ['topic', 'echo', *NO_DAEMON, '--once', '--qos-reliability',
                               'reliable', '/lc/ram'], 'position:')
        ros2_until(ros2, env, ['lifecycle', 'set', *NO_DAEMON, name, 'deactivate'],
                   'Transitioning successful')
        node.wait_for('inactive: model held at')
        ros2_until(ros2, env, ['lifecycle', 'set', *NO_DAEMON, name, 'shutdown'],
                   'Transitioning successful')
        ros2_until(ros2, env, ['lifecycle', 'get', *NO_DAEMON, name], 'finalized')
        # shutdown closed the recording: complete, under its own name
        assert os.path.isdir(str(bag)) and not os.path.exists(str(bag) + '.partial')
    finally:
        rc = node.stop()
    assert rc == 0, node.output()
    assert 'Traceback' not in node.output()


def _ram_position(ros2, env):
    out = ros2_until(ros2, env, ['topic', 'echo', *NO_DAEMON, '--once', '--qos-reliability',
                                 'reliable', '/t1/ram'], 'position:')
    return float(out.split('position:')[1].split('\n- ')[1].split()[0])


def test_ros2_action_send_goal_crimps_under_a_namespace_and_a_cancel_retracts(
        ros2, env, tmp_path):
    from crimp_twin.config import load_tool
    from crimp_twin.model.crimp import run_crimp
    if importlib.util.find_spec('ros2action') is None:
        pytest.skip('the ros2 command here lacks the action verb (ros2action)')
    # the paper's reading (the default is the pack): the goal is the offline as-is crimp's
    launch = Started([ros2, 'launch', 'crimp_twin', 'sim.launch.py', 'namespace:=t1',
                      'robot_state_publisher:=true', 'battery_source:=ideal'], env,
                     str(tmp_path / 'launch.out'))
    goal = [ros2, 'action', 'send_goal', '--feedback', '/t1/crimp_twin/crimp',
            'crimp_twin_interfaces/action/Crimp', '{connector: %s}' % DEFAULT_CONNECTOR]
    try:
        launch.wait_for('ready: ')
        if 'robot_state_publisher is not installed' not in launch.output():
            launch.wait_for('[robot_state_publisher')
        done = subprocess.run(goal, env=env, capture_output=True, text=True, timeout=300)
        out = done.stdout + done.stderr
        assert done.returncode == 0 and 'SUCCEEDED' in out, out + launch.output()
        assert 'state: ADVANCING' in out and 'outcome: cutoff' in out, out
        result = out[out.index('Result:'):]
        energy = float(result.split('energy_j:')[1].split()[0])
        ref, _ = run_crimp(load_tool(), DEFAULT_CONNECTOR)
        assert energy == pytest.approx(ref.energy_j, rel=0.01)
        # a cancelled goal leaves the tool retracted and IDLE. The cancel goes through the
        # action's own cancel service (as a cell's client sends it); Ctrl-C of send_goal is
        # not used: ros2action cancels on Ctrl-C only if the goal's status message reached
        # it, and under load it may not have (CI saw send_goal exit 2 with no cancel sent).
        cancel = Started(goal, env, str(tmp_path / 'cancel.out'))
        cancel.wait_for('state: ADVANCING')
        cancel.wait_for('ram_position_m: 0.00')  # (pressing: feedback flows)
        # an empty request (zero goal id and stamp) cancels every goal of the server
        ros2_until(ros2, env, ['service', 'call', '/t1/crimp_twin/crimp/_action/cancel_goal',
                               'action_msgs/srv/CancelGoal', '{}'], 'GoalInfo(',
                   log=launch)
        cancel.wait_for('Goal finished with status: CANCELED')
        assert cancel.proc.wait(timeout=60) == 0, cancel.output()
        ros2_until(ros2, env, ['topic', 'echo', *NO_DAEMON, '--once', '/t1/tool_state'],
                   'IDLE', log=launch)
        end = time.monotonic() + 60.0
        while _ram_position(ros2, env) > 2e-4:
            assert time.monotonic() < end, 'the ram is not home:\n' + launch.output()
        assert 'cancelled before the cutoff' in launch.output()
    finally:
        rc = launch.stop()
    out = launch.output()
    assert rc == 0, out
    assert 'Traceback' not in out, out
