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

"""Check valves: seat geometry (Eqs. 12, 14), no reverse flow beyond leakage (Eq. 13)."""

import math

from crimp_twin.model import check_valve, fluid
from crimp_twin.model.simulate import InputSchedule, simulate
from crimp_twin.model.states import P, S, V, Y
from helpers import packed, tool
import numpy as np
import pytest


@pytest.mark.parametrize('dp_bar', [10.0, 100.0, 690.0])
def test_seated_ball_passes_only_leakage(dp_bar):
    """Pressed on its seat by a reverse pressure, the valve's area is its leakage area."""
    prm = packed()
    b = P.VALVE_OUT
    apb_seat = math.pi * prm[b + V.R_V] ** 2
    force = prm[b + V.K_CV] * prm[b + V.X_CV] + dp_bar * 1e5 * apb_seat
    x_b = -force / prm[b + V.K_C]
    area, _, apb, _ = check_valve.geometry(x_b, prm, b)
    leak = prm[b + V.A_LEAK]
    # the smoothed contact onset adds < 15 % of the leakage at 10 bar, far less above
    assert leak <= area <= leak * 1.15
    # seated, the pressure acts on the seat circle (d_p of Eq. 14 equals d_v)
    assert apb == pytest.approx(apb_seat, rel=1e-3)


def test_flow_area_grows_with_lift_and_is_capped():
    prm = packed()
    lifts = np.linspace(1e-6, 3e-3, 200)
    areas = [check_valve.geometry(x, prm, P.VALVE_IN)[0] for x in lifts]
    assert np.all(np.diff(areas) > 0.0)
    assert areas[-1] <= prm[P.VALVE_IN + V.A_ORIF] + prm[P.VALVE_IN + V.A_LEAK]
    # small lift: frustum area ~ pi (r_v + r_p) s with s ~ x z0 / r_b
    rb, rv, z0 = (prm[P.VALVE_IN + V.R_B], prm[P.VALVE_IN + V.R_V], prm[P.VALVE_IN + V.Z0])
    x = 1e-5
    approx = math.pi * 2.0 * rv * x * z0 / rb
    assert check_valve.geometry(x, prm, P.VALVE_IN)[0] == pytest.approx(approx, rel=0.02)


def test_area_derivative_matches_finite_difference():
    prm = packed()
    for x in (-2e-5, 0.0, 1e-6, 1e-4, 5e-4):
        a, da, apb, dapb = check_valve.geometry(x, prm, P.VALVE_OUT)
        h = 1e-4 * max(abs(x), 2e-8)
        ap = check_valve.geometry(x + h, prm, P.VALVE_OUT)
        am = check_valve.geometry(x - h, prm, P.VALVE_OUT)
        assert da == pytest.approx((ap[0] - am[0]) / (2 * h), rel=1e-4, abs=1e-12)
        assert dapb == pytest.approx((ap[2] - am[2]) / (2 * h), rel=1e-4, abs=1e-12)


def test_pressurised_cylinder_holds_behind_the_closed_outlet_valve():
    """Motor off, cylinder at 300 bar: the outlet valve stays shut, only leakage flows."""
    t = tool()
    res0 = simulate(t, '750mcm_cu_splice', InputSchedule.constant(trigger=True), 20.0,
                    stop_after_cutoff=0.0, cutoff_pressure_pa=300e5)
    x0 = res0.final_state.copy()
    res = simulate(t, '750mcm_cu_splice', InputSchedule.constant(trigger=False), 1.0, x0=x0)
    prm = packed()
    leak = prm[P.VALVE_OUT + V.A_LEAK]
    q_leak_max = abs(fluid.orifice(leak, -310e5, prm)[0])
    # the motor coasts down through a few more strokes: look once it has stopped
    moving = np.nonzero(np.abs(res.x[:, S.OMEGA_M]) > 1.0)[0]
    later = res.t > res.t[moving[-1]] + 0.05
    assert later.sum() > 100
    assert res.x[later, S.XB_OUT].max() < 0.0            # the ball stays seated
    assert res.y[later, Y.Q_OUTLET].min() >= -1.05 * q_leak_max   # reverse flow <= leakage
    p_later = res.x[later, S.P_CYL]
    assert p_later[-1] > 0.995 * p_later[0]
