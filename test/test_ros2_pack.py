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
The node on a pack through the real ``ros2`` client (issue 31): run, action, service, topic.

BatteryState falls over crimps, ``~/swap_battery`` puts in another pack, and the pack's
under-voltage cutoff ends a crimp, each seen with the ``ros2`` command as an operator would
(test_ros2_cli's helpers; skipped where the client or its action verb is absent).
"""

import importlib.util
import re
import subprocess

from crimp_twin.config import DEFAULT_CONNECTOR
import pytest
from test_ros2_cli import NO_DAEMON, ros2_until, Started

NODE = '/pk/crimp_twin'
GOAL = ['action', 'send_goal', NODE + '/crimp', 'crimp_twin_interfaces/action/Crimp',
        '{connector: %s}' % DEFAULT_CONNECTOR]


@pytest.fixture(scope='module')
def env(ros_env):
    # (send_goal needs the action verb)
    if importlib.util.find_spec('ros2action') is None:
        pytest.skip('the ros2 command here lacks the action verb (ros2action)')
    return dict(ros_env)


def percentage(ros2, env, log):
    out = ros2_until(ros2, env, ['topic', 'echo', *NO_DAEMON, '--once', '--qos-reliability',
                                 'reliable', '/pk/battery'], 'percentage:', log=log)
    return float(re.search(r'^percentage: (\S+)', out, re.M).group(1))


def crimp(ros2, env, log):
    done = subprocess.run([ros2] + GOAL, env=env, capture_output=True, text=True,
                          timeout=300)
    out = done.stdout + done.stderr
    assert done.returncode == 0 and 'Result:' in out, out + log.output()
    return out[out.index('Result:'):]


def swap(ros2, env, log, soc):
    ros2_until(ros2, env, ['param', 'set', *NO_DAEMON, NODE, 'swap_battery_soc', repr(soc)],
               'Set parameter successful', log=log)
    return ros2_until(ros2, env, ['service', 'call', NODE + '/swap_battery',
                                  'std_srvs/srv/Trigger', '{}'], 'success=', log=log)


def test_ros2_battery_falls_a_swap_restores_it_and_the_packs_cutoff_ends_a_crimp(
        ros2, env, tmp_path):
    node = Started([ros2, 'run', 'crimp_twin', 'sim', '--ros-args', '-r', '__ns:=/pk',
                    '-p', 'battery_source:=pack', '-p', 'battery_pack:=cp2.0'], env,
                   str(tmp_path / 'sim.out'))
    try:
        node.wait_for('ready: ')
        if 'crimp_twin_interfaces is not installed' in node.output():
            pytest.skip('no crimp_twin_interfaces in the install: no ~/crimp action')
        # the CP2.0 in its file's state: BatteryState falls crimp by crimp
        levels = [percentage(ros2, env, node)]
        for _ in range(2):
            result = crimp(ros2, env, node)
            assert 'outcome: cutoff' in result, result
            levels.append(percentage(ros2, env, node))
        assert levels[0] > levels[1] > levels[2], levels
        # a pack near empty: the pack's cutoff ends the next crimp before the cutoff pressure
        assert 'success=True' in swap(ros2, env, node, 0.03)
        assert percentage(ros2, env, node) == pytest.approx(0.03, abs=0.002)
        result = crimp(ros2, env, node)
        assert 'success: false' in result and 'outcome: aborted' in result, result
        assert 'under-voltage cutoff: a cell below 2.50 V under load' in result, result
        # a full pack restores it
        assert 'success=True' in swap(ros2, env, node, 1.0)
        assert percentage(ros2, env, node) == pytest.approx(1.0, abs=1e-3)
        out = ros2_until(ros2, env, ['topic', 'echo', *NO_DAEMON, '--once',
                                     '--qos-reliability', 'reliable', '/pk/oil_temperature'],
                         'temperature:', log=node)
        assert float(re.search(r'^temperature: (\S+)', out, re.M).group(1)) > 25.0
    finally:
        rc = node.stop()
    assert rc == 0, node.output()
    assert 'Traceback' not in node.output(), node.output()
