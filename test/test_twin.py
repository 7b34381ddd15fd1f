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
The ROS-free ``Twin``: a crimp, the input queue, the cutoff, the goal, faults, bad input.

No rclpy here (fast, no DDS).  The crimp's figures are checked against the offline
``run_crimp`` (the whole-crimp integrator path, independent of the stepper's ticks).
"""

import os
import subprocess
import sys

from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.faults import parse
from crimp_twin.model.simulate import IntegrationError
from crimp_twin.twin import core, OwnedLock, ToolState, Twin, TwinError
from crimp_twin.twin.realtime import RETRACT, TRIGGER, VOLTAGE
import pytest

C = '750mcm_cu_splice'
CUTOFF_PA = 40e5
TICK_NS = 10_000_000  # the clock the tests hand the twin: 10 ms ticks
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class Ticks:
    """A twin and the clock handed to it (a test's own: no wall clock is read)."""

    def __init__(self, tool, **kwargs):
        self.records = []
        self.twin = Twin(tool, C, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA,
                         record=lambda *a, **k: self.records.append((a, k)), **kwargs)
        self.clock_ns = 0
        self.ticks = []

    def tick(self, n=1, max_lag_s=1.0):
        for _ in range(n):
            self.clock_ns += TICK_NS
            self.ticks.append(self.twin.advance(self.clock_ns, max_lag_s))
        return self.ticks[-1]

    def until(self, predicate, limit_s=40.0):
        while not predicate(self.tick()):
            assert self.twin.t < limit_s, 'not within %g s of model time' % limit_s
        return self.ticks[-1]


@pytest.fixture(scope='module')
def offline(tool):
    ref, _ = run_crimp(tool, C, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA)
    return ref


PROBE = """
import sys

class Block:
    def find_spec(self, name, path=None, target=None):
        top = name.split('.')[0]
        if top in ('rclpy', 'rosbags', 'std_msgs', 'sensor_msgs') or name.startswith(
                ('crimp_twin.node', 'crimp_twin.cli')):
            raise ImportError('blocked: ' + name)
        return None

sys.meta_path.insert(0, Block())
from crimp_twin.config import load_tool
from crimp_twin.twin import Twin
twin = Twin(load_tool(), '750mcm_cu_splice', voltage_v=18.0, cutoff_pressure_pa=20e5)
twin.put('trigger', True)
print(twin.advance(50_000_000, 1.0).state)
"""


def test_the_twin_runs_with_rclpy_the_node_and_the_clis_unimportable():
    env = dict(os.environ, PYTHONPATH=REPO)
    out = subprocess.run([sys.executable, '-c', PROBE], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == 'ADVANCING'


def test_the_tool_states_are_the_published_words():
    words = ['IDLE', 'ADVANCING', 'CUTOFF', 'RETRACTING', 'FAULT', 'UNDERVOLTAGE',
             'LOADING', 'INACTIVE']
    assert [s.value for s in ToolState] == words
    for state, word in zip(ToolState, words):
        assert state == word and str(state) == word and '%s' % state == word
        assert '{}'.format(state) == word and ToolState(word) is state


def test_a_press_crimps_to_the_cutoff_as_offline(tool, offline):
    run = Ticks(tool)
    assert run.tick().state == ToolState.IDLE
    assert run.twin.put(TRIGGER, True) is None
    run.until(lambda t: t.state == ToolState.CUTOFF)
    assert ToolState.ADVANCING in {t.state for t in run.ticks}
    record = run.twin.crimps[-1]
    assert record.crimp_time_s == pytest.approx(offline.crimp_time_s, rel=0.01)
    assert record.energy_j == pytest.approx(offline.energy_j, rel=0.01)
    # the electronics cut at the set point (within a sample's rise and the sensor's step)
    assert run.twin.outputs['sensor_pa'] >= CUTOFF_PA - 0.2e5
    assert not run.twin.outputs['motor_on']
    # what it recorded: the press, at the model time it applied
    assert ((('write_inputs', record.trigger_time_s), {'trigger': True})
            in [((a[0], pytest.approx(a[1], abs=1e-3)), k) for a, k in run.records])


def test_inputs_act_at_their_model_times_in_order_never_on_a_given_sample(tool):
    run = Ticks(tool)
    run.tick(3)   # the model at 30 ms
    ts = run.twin.sample_period_s
    # two changes queued for one advance, at 33.5 ms and 36.5 ms: in time order, each
    # from its own sample on
    run.twin.put(VOLTAGE, 16.0, 0.0335)
    run.twin.put(TRIGGER, True, 0.0365)
    out = run.tick().out
    assert out['trigger_time_s'] == pytest.approx(0.036, abs=0.5 * ts)
    assert out['voltage_v'] == 16.0
    # a change stamped inside a sample already given out applies from the next sample
    # (the sample after the last one given: the one that ends at given + ts)
    given = out['t']
    run.twin.put(RETRACT, True, given - 5 * ts)
    run.tick()
    writes = [a for a, k in run.records if 'retract' in k]
    assert writes[-1][1] == pytest.approx(given + ts, abs=0.5 * ts)


def test_a_goal_crimps_releases_and_retracts_as_offline(tool, offline):
    run = Ticks(tool)
    run.tick()
    assert run.twin.goal_problem() is None
    goal = run.twin.start_goal(cutoff_pa=CUTOFF_PA + 0.0)
    goal.claimed = True
    # the goal holds the triggers; a second goal is refused with the reason
    assert 'a ~/crimp goal holds the triggers' in run.twin.put(TRIGGER, True)
    assert run.twin.goal_problem() == 'a goal is running (one goal at a time)'
    with pytest.raises(TwinError, match='one goal at a time'):
        run.twin.start_goal()
    end = run.until(lambda t: t.result is not None)
    result = end.result
    assert result.success and result.outcome == core.CUTOFF and result.reason == ''
    assert result.energy_j == pytest.approx(offline.energy_j, rel=0.01)
    assert result.crimp_time_s == pytest.approx(offline.crimp_time_s, rel=0.01)
    assert result.final_state == 'IDLE'
    assert result.final_ram_position_m <= core.HOME_TOLERANCE_M
    feedback = [t.feedback for t in run.ticks if t.feedback]
    assert feedback[0]['state'] == 'ADVANCING'
    assert 'RETRACTING' in {f['state'] for f in feedback}
    assert run.twin.goal is None and run.twin.goal_problem() is None


def test_a_cancel_before_the_cutoff_releases_and_retracts(tool):
    run = Ticks(tool)
    run.tick()
    goal = run.twin.start_goal()
    goal.claimed = True
    run.until(lambda t: t.state == ToolState.ADVANCING)
    run.tick(20)
    goal.cancel_requested = True
    result = run.until(lambda t: t.result is not None).result
    assert not result.success and result.outcome == core.CANCELLED
    assert result.reason == 'cancelled before the cutoff'
    assert ToolState.RETRACTING in {t.state for t in run.ticks}


def test_a_stall_ends_the_goal(tool):
    class Rule:
        stall_window_s, stall_pressure_pa, stall_travel_m = 0.5, 1000e5, 1.0

    run = Ticks(tool, stall=Rule())
    run.tick()
    run.twin.start_goal().claimed = True
    result = run.until(lambda t: t.result is not None).result
    assert result.outcome == core.STALL and not result.success
    assert result.reason.startswith('stall: no pressure rise')


def test_a_failed_integration_is_a_fault_until_reset_and_ends_the_goal(tool, monkeypatch):
    run = Ticks(tool)
    run.tick()
    run.twin.start_goal().claimed = True
    run.tick(5)

    def broken(*args, **kwargs):
        raise IntegrationError('step size underflow at t = 0.1 s')

    monkeypatch.setattr(run.twin.stepper, 'step_until', broken)
    tick = run.tick()
    assert tick.state == ToolState.FAULT and run.twin.fault.startswith('step size')
    assert tick.result.outcome == core.FAULT and 'the model failed' in tick.result.reason
    assert 'in FAULT' in run.twin.goal_problem()
    monkeypatch.undo()
    run.tick()
    assert run.twin.state == ToolState.FAULT   # held until reset
    assert run.twin.reset() is None            # (no goal left to abort)
    assert run.twin.fault is None and run.tick().state == ToolState.IDLE


def test_faults_are_injected_recorded_and_cleared(tool):
    run = Ticks(tool)
    run.tick()
    run.twin.inject_faults([parse('sensor:offset:10')])
    assert run.twin.injected_faults() == ['sensor:offset:10:0:0']
    assert run.records[-1][0][0] == 'write_fault_truth'
    out = run.tick().out
    assert out['sensor_pa'] == pytest.approx(10e5, abs=0.2e5)   # the offset at rest [bar]
    run.twin.inject_faults([])
    assert run.twin.injected_faults() == []


def test_bad_input_is_refused_with_the_field_and_the_reason(tool):
    twin = Twin(tool, C, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA)
    with pytest.raises(TwinError, match="input 'pressure': unknown"):
        twin.put('pressure', 1.0)
    with pytest.raises(TwinError, match="input 'voltage_v': expected a finite number"):
        twin.put(VOLTAGE, float('nan'))
    with pytest.raises(TwinError, match="input 'trigger': expected a boolean"):
        twin.put(TRIGGER, 1)
    assert len(twin.inputs) == 0


def test_a_twin_with_a_lock_refuses_a_caller_that_does_not_hold_it(tool):
    lock = OwnedLock()
    twin = Twin(tool, C, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA, lock=lock)
    with pytest.raises(RuntimeError, match='without its lock'):
        twin.advance(TICK_NS, 1.0)
    with pytest.raises(RuntimeError, match='without its lock'):
        twin.abort_goal('shutdown')
    with lock:
        assert lock.held()
        assert twin.advance(TICK_NS, 1.0).state == ToolState.IDLE
    assert not lock.held()


def _crimp_at_18v(tool, cutoff_pa, **source):
    """Press a fresh twin at a constant 18 V until its cutoff; return the CrimpRecord."""
    twin = Twin(tool, C, voltage_v=18.0, cutoff_pressure_pa=cutoff_pa, **source)
    twin.put(TRIGGER, True, 0.0)
    clock_ns = 0
    while not twin.crimps:
        clock_ns += 100 * TICK_NS
        twin.advance(clock_ns, 1.0)
        assert twin.t < 40.0, 'no cutoff within 40 s of model time'
    return twin, twin.crimps[-1]


def test_the_topic_source_reads_a_terminal_voltage_as_offline_simulate_does(tool):
    """battery_source topic: the voltage input is cp2.0's terminal voltage at the tool."""
    from crimp_twin.config import load_pack
    from crimp_twin.model.crimp import POST_CUTOFF_S
    from crimp_twin.model.simulate import InputSchedule, simulate
    from crimp_twin.model.states import P, S
    battery = load_pack('cp2.0')
    twin, record = _crimp_at_18v(tool, CUTOFF_PA, battery=battery, battery_source='topic')
    assert twin.battery is None and twin.heat is None   # no pack stepped
    # the independent path: the whole-crimp integrator on the same terminal voltage
    ref = simulate(tool, C, InputSchedule.constant(trigger=True, voltage_v=18.0), 40.0,
                   stop_after_cutoff=POST_CUTOFF_S, cutoff_pressure_pa=CUTOFF_PA,
                   terminal_of=battery)
    assert record.crimp_time_s == pytest.approx(ref.cutoff_time_s, abs=1e-9)
    at_cut = ref.t <= ref.cutoff_time_s + 1e-9
    assert record.energy_j == pytest.approx(ref.x[at_cut][-1, S.ENERGY], rel=1e-9)
    # the pack's share taken out of the lumped resistance once, the physical current
    prm = twin.stepper.prm
    assert prm[P.R_F] == pytest.approx(tool.motor.resistance_ohm - battery.lumped_share_ohm())
    assert prm[P.PHYS_I] == 1.0 and prm[P.I_DRIVE] == battery.pack.drive_draw_a
    # read as the ideal source's voltage the same 18 V runs slower: its share twice
    _, ideal = _crimp_at_18v(tool, CUTOFF_PA, battery=battery, battery_source='ideal')
    assert ideal.crimp_time_s - record.crimp_time_s > 0.03  # 2.27 s against 2.22 s


def test_the_ideal_source_is_the_as_is_crimp(tool):
    """battery_source ideal: the paper's reading, today's offline crimp at 18 V exactly."""
    from crimp_twin.config import load_pack
    from helpers import as_is_crimp
    ref = as_is_crimp()[0]
    twin, record = _crimp_at_18v(tool, tool.electronics.cutoff_pressure_pa,
                                 battery=load_pack('cp2.0'), battery_source='ideal')
    assert twin.battery is None and twin.battery_source == 'ideal'
    assert record.crimp_time_s == pytest.approx(ref.crimp_time_s, abs=1e-9)
    assert record.energy_j == pytest.approx(ref.energy_j, rel=1e-9)
    # the README's as-is figures (the offline crimp's own test holds them to the paper)
    assert (round(record.energy_j, 1), round(record.crimp_time_s, 3)) == (2623.1, 11.378)


def test_the_battery_source_is_checked(tool):
    from crimp_twin.config import load_pack
    assert Twin(tool, C, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA).battery_source == 'ideal'
    with pytest.raises(TwinError, match='battery_source: expected one of pack, topic, ideal, '
                                        "got 'mains'"):
        Twin(tool, C, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA, battery_source='mains',
             battery=load_pack('cp2.0'))
    with pytest.raises(TwinError, match='battery_source topic: needs the pack'):
        Twin(tool, C, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA, battery_source='topic')


def test_a_fault_injected_on_a_pack_outlives_the_press(tool):
    """The heat sets the tool's parameters at each press: the injected faults stay."""
    from crimp_twin.config import load_pack
    run = Ticks(tool, battery=load_pack('cp2.0'))
    run.tick()
    run.twin.inject_faults([parse('sensor:stuck:0')])
    run.twin.put(TRIGGER, True)
    # past the 40 bar cutoff of a healthy sensor (2.2 s) the motor runs on
    run.until(lambda t: t.out['cylinder_pressure_pa'] > 2 * CUTOFF_PA, limit_s=10.0)
    out = run.twin.outputs
    assert out['motor_on'] and run.twin.t > 2.0
    assert out['sensor_pa'] == 0.0 and not out['latched']
    assert run.twin.injected_faults() == ['sensor:stuck:0:0:0']


@pytest.mark.parametrize('source', ['pack', 'topic', 'ideal'])
def test_a_fresh_twin_crimps_as_the_reference_crimp_of_its_source(tool, source):
    """The stepper's ticks against the whole-crimp integrator, each source (the demo's)."""
    from crimp_twin.config import load_pack
    battery = load_pack('cp2.0')
    twin, record = _crimp_at_18v(tool, CUTOFF_PA, battery=battery, battery_source=source)
    ref = core.reference_crimp(tool, C, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA,
                               battery_source=source, battery=battery)
    assert record.crimp_time_s == pytest.approx(ref.crimp_time_s, abs=1e-9)
    assert record.energy_j == pytest.approx(ref.energy_j, rel=1e-9)
    assert (twin.heat is not None) == (source == 'pack')
