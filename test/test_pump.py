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

"""Pump: kinematics and cam torque (Eqs. 9-10), seal friction and leakage (deviations 19-20)."""

import math

from crimp_twin.model import pump
from crimp_twin.model.states import P
from helpers import packed, tool
import numpy as np
import pytest


@pytest.mark.parametrize('v', [-0.5, -1e-3, 0.0, 1e-3, 0.5])
@pytest.mark.parametrize('p', [-0.5e5, 0.0, 140e5, 690e5])
def test_seal_friction_opposes_the_motion_and_dissipates(v, p):
    prm = packed()
    f, df_dv, _ = pump.seal_friction(v, p, prm)
    assert f * v >= 0.0                       # the cam supplies it: power F v >= 0
    assert pump.seal_loss_power(v, p, prm) >= 0.0
    assert df_dv >= 0.0
    bound = prm[P.F_SEAL_C] + prm[P.F_SEAL_P] * max(p, 0.0) + prm[P.F_SEAL_P] * prm[P.P_CR]
    assert abs(f) <= bound


def test_seal_friction_is_coulomb_plus_pressure_per_circumference():
    t = tool()
    prm = packed()
    fast = 100.0 * prm[P.V_SEAL]              # tanh = 1 well away from the reversal
    f0, _, _ = pump.seal_friction(fast, 0.0, prm)
    f1, _, df_dp = pump.seal_friction(fast, 400e5, prm)
    circ = math.pi * t.pump.piston_diameter_m
    assert f0 == pytest.approx(t.pump.seal_coulomb_friction_per_circumference_n_per_m * circ
                               + prm[P.F_SEAL_P] * 0.5 * prm[P.P_CR], rel=1e-6)
    assert (f1 - f0) / 400e5 == pytest.approx(
        t.pump.seal_pressure_friction_per_circumference_m * circ, rel=1e-3)
    assert df_dp == pytest.approx(prm[P.F_SEAL_P], rel=1e-6)


@pytest.mark.parametrize('p', [-0.5e5, 0.0, 100e5, 690e5])
def test_leakage_is_laminar_towards_the_reservoir(p):
    t = tool()
    prm = packed()
    q, dq = pump.leakage(p, prm)
    g = t.pump.leakage_conductance_per_circumference_m2_per_pa_s * math.pi * \
        t.pump.piston_diameter_m
    assert q == pytest.approx(g * (p - prm[P.P_OR]), abs=1e-30)
    assert dq == pytest.approx(g)
    assert q * (p - prm[P.P_OR]) >= 0.0       # it only ever loses pressure energy


def test_quasi_static_cam_torque_is_the_pressure_lever_arm():
    """At vanishing speed T_s = e sin(theta) (A_p p + F_seal) (Eq. 10, erratum 6)."""
    prm = packed()
    e, ap = prm[P.ECC], prm[P.A_P]
    for th in np.linspace(0.1, math.pi - 0.1, 7):
        s, c = math.sin(th), math.cos(th)
        om = 1e-3
        ts, _, _, dts_dp = pump.cam_torque(s, c, om, 300e5, prm)
        ff, _, _ = pump.seal_friction(e * om * s, 300e5, prm)
        assert ts == pytest.approx(e * s * (ap * 300e5 + ff), rel=1e-6)
        assert dts_dp > 0.0
