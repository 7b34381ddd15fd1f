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

"""Motor and gear train: no-load speed, current model (Eqs. 3-7)."""

from crimp_twin.config import DEFAULT_CONNECTOR
from crimp_twin.model import gear, motor
from crimp_twin.model.simulate import InputSchedule, simulate
from crimp_twin.model.states import P, S, Y
from helpers import packed, tool
import pytest


@pytest.mark.parametrize('volts', [9.0, 18.0, 21.0])
def test_no_load_speed_matches_the_motor_constants(volts):
    """With the pump unloaded the speed settles at K_T V / (R c_m + K_T K_b)."""
    over = ('pump.eccentric_m=1e-7',)
    t = tool(*over)
    prm = packed(*over)
    res = simulate(t, 'no_load', InputSchedule.constant(trigger=True, voltage_v=volts), 1.0)
    kt, kb, r, cm = prm[P.K_T], prm[P.K_B], prm[P.R_F], prm[P.C_M]
    expected = kt * volts / (r * cm + kt * kb)
    assert res.x[-1, S.OMEGA_M] == pytest.approx(expected, rel=1e-4)
    # current model: i = c_is T_L + i_o with T_L ~ 0 when the motor runs free (the
    # smoothing of the positive part adds c_is I_EPS / 2 at T_L = 0)
    assert res.y[-1, Y.CURRENT] == pytest.approx(prm[P.I_O] + 0.5 * prm[P.C_IS] * prm[P.I_EPS],
                                                 rel=3e-3)


def test_current_is_zero_when_off_not_i_o():
    prm = packed()
    assert motor.linear_current(0.3, 0.0, prm) == (0.0, 0.0)
    i, di = motor.linear_current(0.3, 1.0, prm)
    assert i == pytest.approx(prm[P.C_IS] * 0.3 + prm[P.I_O], rel=1e-4)
    assert di == pytest.approx(prm[P.C_IS], rel=1e-4)


@pytest.mark.parametrize('tl', [-0.5, -0.05, -1e-3, 0.0, 1e-3])
def test_battery_current_is_never_below_the_offset(tl):
    """The drive does not regenerate: a back-driving load draws no negative current."""
    prm = packed()
    i, di = motor.linear_current(tl, 1.0, prm)
    assert i >= prm[P.I_O] and di >= 0.0
    if tl <= -0.05:
        assert i == pytest.approx(prm[P.I_O], abs=1e-3)


def test_battery_current_of_a_crimp_is_never_negative():
    from crimp_twin.model.crimp import run_crimp
    _, res = run_crimp(tool(), DEFAULT_CONNECTOR)
    on = res.motor_on > 0.5
    assert res.y[on, Y.CURRENT].min() >= packed()[P.I_O]
    assert res.y[~on, Y.CURRENT].max() == 0.0


@pytest.mark.parametrize('ts', [2.0, 0.5, -0.5, -2.0])
def test_gear_loss_is_dissipative_both_ways(ts):
    """T_L = T_s / (eta R) forward (Eq. 7); the loss never returns energy."""
    prm = packed()
    tl, _ = gear.load_torque(ts, prm)
    eta = 1.0 / (1.0 + prm[P.K_GEAR])
    r = prm[P.R_GT]
    if ts > 0:
        assert tl == pytest.approx(ts / (eta * r), rel=1e-3)
    # power into the gear (T_L omega_m) >= power out (T_s omega_s) for omega > 0
    assert tl * r >= ts - 1e-12
