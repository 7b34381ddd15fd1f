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
The real-time stepper against an offline run: the same model, sample for sample.

A shell publishes ``Stepper.outputs()`` at the end of each tick.  Stepping one sample
per call makes every sample a tick end, so this also covers the samples where the motor
switches on at the press and off at the cutoff, and the release.
"""

from crimp_twin.config import DEFAULT_CONNECTOR
from crimp_twin.model.simulate import InputSchedule, simulate
from crimp_twin.model.states import S, Y
from crimp_twin.model.stepper import Stepper
import numpy as np
import pytest

CUTOFF_PA = 30e5
PRESS_S = 0.050
RELEASE_S = 0.100  # after the cutoff


@pytest.fixture(scope='module')
def both(tool):
    ts = tool.electronics.sample_period_s
    stepper = Stepper(tool, DEFAULT_CONNECTOR, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA)
    rows = []
    release = None
    while release is None or stepper.t < release + RELEASE_S:
        if abs(stepper.t - PRESS_S) < 0.5 * ts:
            stepper.set_input(trigger=True)
        out = stepper.outputs()
        if release is None and out['cutoff_time_s'] is not None:
            release = out['t'] + RELEASE_S
        if release is not None and abs(stepper.t - release) < 0.5 * ts:
            stepper.set_input(trigger=False)
            out = stepper.outputs()
        rows.append(out)
        assert stepper.step_until(stepper.t) == 1
        assert stepper.t < 30.0, 'no cutoff'
    schedule = InputSchedule(np.array([0.0, PRESS_S, release]), np.array([0.0, 1.0, 0.0]),
                             np.array([18.0] * 3), np.zeros(3))
    offline = simulate(tool, DEFAULT_CONNECTOR, schedule, rows[-1]['t'] + ts,
                       cutoff_pressure_pa=CUTOFF_PA, output_period_s=ts)
    return rows, offline, release


def test_the_run_crosses_a_press_a_cutoff_and_a_release(both):
    rows, offline, release = both
    on = np.array([r['motor_on'] for r in rows])
    assert on.any() and not on[0] and not on[-1]
    assert np.count_nonzero(np.diff(on.astype(int))) == 2  # on at the press, off at the cutoff
    assert not rows[-1]['latched'] and rows[-1]['cutoff_time_s'] is not None  # released
    assert offline.t.size >= len(rows)


def test_stepper_outputs_are_the_offline_rows(both):
    rows, offline, _ = both
    n = len(rows)
    t = np.array([r['t'] for r in rows])
    np.testing.assert_allclose(t, offline.t[:n], rtol=0, atol=1e-12)
    for flag, column in (('motor_on', offline.motor_on), ('latched', offline.latched),
                         ('trigger', offline.trigger)):
        assert [r[flag] for r in rows] == [bool(v > 0.5) for v in column[:n]], flag
    np.testing.assert_array_equal([r['sensor_pa'] for r in rows], offline.sensor_pa[:n])
    for key, column in (('motor_current_a', offline.output(Y.CURRENT)),
                        ('motor_torque_nm', offline.output(Y.LOAD_TORQUE)),
                        ('ram_force_n', offline.output(Y.RAM_FORCE)),
                        ('cylinder_pressure_pa', offline.state(S.P_CYL)),
                        ('ram_position_m', offline.state(S.X_RAM)),
                        ('energy_j', offline.state(S.ENERGY))):
        got = np.array([r[key] for r in rows])
        scale = np.max(np.abs(column[:n]))
        np.testing.assert_allclose(got, column[:n], rtol=1e-9, atol=1e-9 * scale, err_msg=key)


def test_outputs_do_not_advance_the_stepper(tool):
    stepper = Stepper(tool, DEFAULT_CONNECTOR, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA)
    stepper.set_input(trigger=True)
    before = stepper.est.copy(), stepper.x.copy(), stepper.t
    first, second = stepper.outputs(), stepper.outputs()
    assert first == second
    assert first['motor_on'] and first['trigger_time_s'] == 0.0
    assert (stepper.est == before[0]).all() and (stepper.x == before[1]).all()
    assert stepper.t == before[2]


def test_set_cutoff_is_the_offline_set_point(tool):
    ts = tool.electronics.sample_period_s
    stepper = Stepper(tool, DEFAULT_CONNECTOR, voltage_v=18.0, cutoff_pressure_pa=CUTOFF_PA)
    low = 0.5 * CUTOFF_PA
    stepper.set_cutoff(low)
    assert stepper.cutoff_pressure_pa == low
    stepper.set_input(trigger=True)
    while stepper.outputs()['cutoff_time_s'] is None:
        assert stepper.step_until(stepper.t) == 1
        assert stepper.t < 30.0, 'no cutoff'
    out = stepper.outputs()
    assert low <= out['sensor_pa'] < CUTOFF_PA
    offline = simulate(tool, DEFAULT_CONNECTOR, InputSchedule.constant(voltage_v=18.0),
                       out['t'] + 0.1, cutoff_pressure_pa=low, output_period_s=ts)
    assert out['cutoff_time_s'] == pytest.approx(offline.cutoff_time_s, abs=1e-12)


@pytest.mark.parametrize('bad', [0.0, -1e5, float('nan'), float('inf')])
def test_set_cutoff_refuses_a_non_physical_set_point(tool, bad):
    stepper = Stepper(tool, DEFAULT_CONNECTOR)
    with pytest.raises(ValueError, match='cutoff set point'):
        stepper.set_cutoff(bad)
    assert stepper.cutoff_pressure_pa == tool.electronics.cutoff_pressure_pa
