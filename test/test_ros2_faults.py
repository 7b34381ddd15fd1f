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
A stuck pressure sensor in the node, through the real ``ros2`` client (issue 32, done-when).

``ros2 run crimp_twin sim`` with faults enabled and ``ros2 run crimp_twin monitor`` beside
it; ``ros2 service call ~/inject_fault`` sticks the sensor at 0 bar, ``ros2 topic pub``
presses the trigger, and ``ros2 topic echo`` shows the cylinder pressure pass the cutoff the
electronics no longer see, reach the relief valve's cracking pressure (the parameter file's)
and stay below its full-open pressure while the tool state is no FAULT: the tool survives.
The live monitor names the sensor on /diagnostics (``ros2 topic echo --filter``).  Skipped
where the client lacks the verbs (test_ros2_cli's helpers, the network rule of conftest).
"""

import importlib.util
import re

from crimp_twin.config import load_tool
from helpers import wait_for
import pytest
from test_ros2_cli import NO_DAEMON, ros2_until, Started

NS = '/stk'
VOLTAGE_V = 18.0      # the ideal source's, given to the node and to the monitor alike
HOLD_SAMPLES = 50     # echoed samples the pressure must hold after it reached the relief


@pytest.fixture(scope='module')
def env(ros_env):
    missing = [m for m in ('ros2topic', 'ros2service', 'ros2run')
               if importlib.util.find_spec(m) is None]
    if missing:
        pytest.skip('the ros2 command here lacks %s' % ', '.join(missing))
    return dict(ros_env)


def _pressures_bar(text, atm_pa):
    """Return the gauge pressures [bar] of an echo of ``--field fluid_pressure``."""
    return [(float(v) - atm_pa) / 1e5
            for v in re.findall(r'^([-+]?\d[0-9.eE+-]*)\s*$', text, re.M)]


def test_ros2_a_stuck_sensor_the_relief_valve_holds_and_the_monitor_names_it(
        ros2, env, tmp_path):
    tool = load_tool()                       # the node's parameter file (its default)
    crack_bar = tool.cylinder.relief_cracking_pressure_pa / 1e5
    full_bar = tool.cylinder.relief_full_open_pressure_pa / 1e5
    cutoff_bar = tool.electronics.cutoff_pressure_pa / 1e5
    atm = tool.fluid.atmospheric_pressure_pa
    assert cutoff_bar < crack_bar < full_bar
    # battery_source explicit (its default is not this test's business); the factor 4
    # shortens the crimp: the stamps are clock time, the model runs 4x faster
    sim = Started([ros2, 'run', 'crimp_twin', 'sim', '--ros-args', '-r', '__ns:=' + NS,
                   '-p', 'faults_enabled:=true', '-p', 'battery_source:=ideal',
                   '-p', 'initial_voltage_v:=%r' % VOLTAGE_V, '-p', 'real_time_factor:=4.0',
                   '-p', 'max_lag_s:=5.0'], env, str(tmp_path / 'sim.out'))
    monitor = Started([ros2, 'run', 'crimp_twin', 'monitor', '--voltage', repr(VOLTAGE_V),
                       '--out', str(tmp_path / 'monitor'), '--ros-args', '-r', '__ns:=' + NS],
                      env, str(tmp_path / 'monitor.out'))
    echo = None
    try:
        sim.wait_for('ready: ')
        if 'crimp_twin_interfaces is not installed' in sim.output():
            pytest.skip('no crimp_twin_interfaces in the install: no ~/inject_fault')
        echo = Started([ros2, 'topic', 'echo', *NO_DAEMON, '--qos-reliability', 'reliable',
                        '--field', 'fluid_pressure', NS + '/cylinder_pressure',
                        'sensor_msgs/msg/FluidPressure'], env,
                       str(tmp_path / 'echo.out'))
        out = ros2_until(ros2, env, ['service', 'call', NS + '/crimp_twin/inject_fault',
                                     'crimp_twin_interfaces/srv/InjectFault',
                                     "{faults: ['sensor:stuck:0']}"], 'accepted=', log=sim)
        assert 'accepted=True' in out, out
        # the monitor (its baseline and the diagnosis's curves first) follows the sensor
        ros2_until(ros2, env, ['topic', 'info', *NO_DAEMON, NS + '/pressure_sensor'],
                   'Subscription count: 1', timeout=300.0, log=monitor)
        echo.wait_for('---')
        start = len(_pressures_bar(echo.output(), atm))
        out = ros2_until(ros2, env, ['topic', 'pub', '--once', '-w', '2',
                                     '--max-wait-time-secs', '60', '--keep-alive', '1',
                                     NS + '/trigger', 'std_msgs/msg/Bool', '{data: true}'],
                         'publishing #1', log=sim)

        def held():
            seen = _pressures_bar(echo.output(), atm)[start:]
            up = next((i for i, p in enumerate(seen) if p >= crack_bar), None)
            assert sim.proc.poll() is None, sim.output()
            return up is not None and len(seen) - up >= HOLD_SAMPLES
        wait_for(held, 'the cylinder pressure at the relief valve for %d samples'
                 % HOLD_SAMPLES, 240.0)
        state = ros2_until(ros2, env, ['topic', 'echo', *NO_DAEMON, '--once', '--field', 'data',
                                       NS + '/tool_state'], '---', log=sim)
        diag = ros2_until(ros2, env, [
            'topic', 'echo', *NO_DAEMON, '--once', '--full-length', '/diagnostics',
            '--filter', "any(s.name.endswith(': diagnosis') and s.level == b'\\x01' and "
                        "'pressure sensor' in [v.value for v in s.values if v.key == 'causes']"
                        ' for s in m.status)'], 'value: pressure sensor',
            timeout=120.0, log=monitor)
        ros2_until(ros2, env, ['topic', 'pub', '--once', '-w', '2', '--max-wait-time-secs',
                               '60', '--keep-alive', '1', NS + '/trigger', 'std_msgs/msg/Bool',
                               '{data: false}'], 'publishing #1', log=sim)
    finally:
        if echo is not None:
            echo.stop()
        rc_monitor = monitor.stop()
        rc_sim = sim.stop()
    seen = _pressures_bar(echo.output(), atm)[start:]
    up = next(i for i, p in enumerate(seen) if p >= crack_bar)
    # the electronics never cut off: the pressure passed their set point, reached the relief
    # valve's cracking pressure and stayed below its full-open pressure, above the cutoff
    assert max(seen[:up]) < crack_bar and any(p > cutoff_bar for p in seen[:up])
    hold = seen[up:up + HOLD_SAMPLES]
    assert max(hold) < full_bar and min(hold) > cutoff_bar, hold
    assert 'FAULT' not in state, state
    assert 'key: causes\n    value: pressure sensor' in diag, diag
    assert 'pressure sensor stuck at 0.0 bar' in diag, diag
    assert rc_sim == 0 and 'Traceback' not in sim.output(), sim.output()
    assert rc_monitor == 0 and 'Traceback' not in monitor.output(), monitor.output()
