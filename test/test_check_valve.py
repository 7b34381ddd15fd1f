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

from crimp_twin.config import DEFAULT_CONNECTOR
from crimp_twin.model import check_valve, fluid
from crimp_twin.model.simulate import InputSchedule, simulate
from crimp_twin.model.states import P, S, V, Y
from helpers import packed, tool
import numpy as np
import pytest


@pytest.mark.parametrize('dp_bar', [10.0, 100.0, 690.0])
def test_seated_ball_passes_only_leakage(dp_bar):
    """Pressed on its seat by a reverse pressure, the ball is held; the area is leakage."""
    prm = packed()
    b = P.VALVE_OUT
    apb_seat = math.pi * prm[b + V.R_V] ** 2
    assert check_valve.region_of(0.0, -dp_bar * 1e5, prm, b) == check_valve.SEATED
    area, darea, apb, _ = check_valve.geometry(0.0, prm, b, check_valve.SEATED)
    assert area == prm[b + V.A_LEAK] and darea == 0.0
    # seated, the pressure acts on the seat circle (d_p of Eq. 14 equals d_v)
    assert apb == pytest.approx(apb_seat, rel=1e-12)
    # the free geometry closes to the same values at zero lift
    free = check_valve.geometry(0.0, prm, b, check_valve.FREE)
    assert free[0] == pytest.approx(area, rel=1e-9) and free[2] == pytest.approx(apb)
    # a held ball stands still whatever its velocity state says
    assert check_valve.ball_acceleration(0.0, 0.3, -dp_bar * 1e5, apb, 0.0, prm, b,
                                         check_valve.SEATED) == (0.0, 0.0, 0.0, 0.0)


def test_ball_leaves_its_seat_at_the_cracking_pressure_and_its_stop_below_its_hold():
    """Release thresholds: dp A_pb,seat = k_cv x_cv and dp A_pb,stop = k_cv (x_max + x_cv)."""
    prm = packed()
    for b in (P.VALVE_IN, P.VALVE_OUT):
        k, x_cv, x_max = prm[b + V.K_CV], prm[b + V.X_CV], prm[b + V.X_MAX]
        crack = k * x_cv / (math.pi * prm[b + V.R_V] ** 2)
        assert check_valve.region_of(0.0, 0.999 * crack, prm, b) == check_valve.SEATED
        assert check_valve.region_of(0.0, 1.001 * crack, prm, b) == check_valve.FREE
        assert check_valve.region_of(0.5 * x_max, -1e7, prm, b) == check_valve.FREE
        apb_stop = check_valve.geometry(x_max, prm, b, check_valve.FREE)[2]
        assert prm[b + V.APB_STOP] == pytest.approx(apb_stop, rel=1e-12)
        hold = k * (x_max + x_cv) / apb_stop
        assert check_valve.region_of(x_max, 1.001 * hold, prm, b) == check_valve.AT_STOP
        assert check_valve.region_of(x_max, 0.999 * hold, prm, b) == check_valve.FREE
        area_stop = check_valve.geometry(x_max, prm, b, check_valve.AT_STOP)
        assert area_stop[0] == check_valve.geometry(x_max, prm, b, check_valve.FREE)[0]
        assert area_stop[1] == 0.0 and area_stop[3] == 0.0


def test_flow_area_grows_with_lift_and_is_capped():
    prm = packed()
    lifts = np.linspace(1e-6, 3e-3, 200)
    free = check_valve.FREE
    areas = [check_valve.geometry(x, prm, P.VALVE_IN, free)[0] for x in lifts]
    assert np.all(np.diff(areas) > 0.0)
    assert areas[-1] <= prm[P.VALVE_IN + V.A_ORIF] + prm[P.VALVE_IN + V.A_LEAK]
    # small lift: frustum area ~ pi (r_v + r_p) s with s ~ x z0 / r_b
    rb, rv, z0 = (prm[P.VALVE_IN + V.R_B], prm[P.VALVE_IN + V.R_V], prm[P.VALVE_IN + V.Z0])
    x = 1e-5
    approx = math.pi * 2.0 * rv * x * z0 / rb
    assert check_valve.geometry(x, prm, P.VALVE_IN, free)[0] == pytest.approx(approx, rel=0.02)


def test_area_derivative_matches_finite_difference():
    """The free geometry, also its smooth extension just below the seat (stage values)."""
    prm = packed()
    free = check_valve.FREE
    for x in (-2e-7, 0.0, 1e-6, 1e-4, 5e-4):
        a, da, apb, dapb = check_valve.geometry(x, prm, P.VALVE_OUT, free)
        h = 1e-4 * max(abs(x), 2e-8)
        ap = check_valve.geometry(x + h, prm, P.VALVE_OUT, free)
        am = check_valve.geometry(x - h, prm, P.VALVE_OUT, free)
        assert da == pytest.approx((ap[0] - am[0]) / (2 * h), rel=1e-4, abs=1e-12)
        assert dapb == pytest.approx((ap[2] - am[2]) / (2 * h), rel=1e-4, abs=1e-12)


def test_ball_acceleration_derivatives_match_finite_difference():
    prm = packed()
    b = P.VALVE_IN
    free = check_valve.FREE
    x, v, dp = 2e-4, 0.05, 3e4

    def acc(x, v, dp):
        _, _, apb, dapb = check_valve.geometry(x, prm, b, free)
        return check_valve.ball_acceleration(x, v, dp, apb, dapb, prm, b, free)

    a, da_dx, da_dv, da_ddp = acc(x, v, dp)
    hx, hv, hp = 1e-9, 1e-6, 1.0
    assert da_dv == pytest.approx((acc(x, v + hv, dp)[0] - acc(x, v - hv, dp)[0]) / (2 * hv),
                                  rel=1e-6)
    assert da_ddp == pytest.approx((acc(x, v, dp + hp)[0] - acc(x, v, dp - hp)[0]) / (2 * hp),
                                   rel=1e-6)
    # da/dx of the acceleration alone (the pressure area's slope enters through dapb)
    assert da_dx == pytest.approx((acc(x + hx, v, dp)[0] - acc(x - hx, v, dp)[0]) / (2 * hx),
                                  rel=1e-4)


def test_pressurised_cylinder_holds_behind_the_closed_outlet_valve():
    """Motor off, cylinder at 300 bar: the outlet valve stays shut, only leakage flows."""
    t = tool()
    res0 = simulate(t, DEFAULT_CONNECTOR, InputSchedule.constant(trigger=True), 20.0,
                    stop_after_cutoff=0.0, cutoff_pressure_pa=300e5)
    x0 = res0.final_state.copy()
    res = simulate(t, DEFAULT_CONNECTOR, InputSchedule.constant(trigger=False), 1.0, x0=x0)
    prm = packed()
    leak = prm[P.VALVE_OUT + V.A_LEAK]
    q_leak_max = abs(fluid.orifice(leak, -310e5, prm)[0])
    # the motor coasts down through a few more strokes: look once it has stopped
    moving = np.nonzero(np.abs(res.x[:, S.OMEGA_M]) > 1.0)[0]
    later = res.t > res.t[moving[-1]] + 0.05
    assert later.sum() > 100
    assert np.all(res.x[later, S.XB_OUT] == 0.0)         # the ball is held on its seat
    assert res.y[later, Y.Q_OUTLET].min() >= -1.05 * q_leak_max   # reverse flow <= leakage
    p_later = res.x[later, S.P_CYL]
    assert p_later[-1] > 0.995 * p_later[0]
