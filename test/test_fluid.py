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

"""Fluid: effective bulk modulus (Eq. 11 corrected) and the regularised orifice (Eq. 2)."""

import math

from crimp_twin.model import fluid
from crimp_twin.model.integrator import advance, make_work, N_STATS
from crimp_twin.model.params import pack
from crimp_twin.model.simulate import initial_state
from crimp_twin.model.states import P, S, U
from helpers import packed, tool
import numpy as np
import pytest
from scipy.integrate import quad


def _mixture_volume(p, prm):
    """Volume of liquid plus entrained air per unit liquid volume, at gauge p."""
    pa, alpha, n, beta_l = prm[P.P_ATM], prm[P.ALPHA], prm[P.N_POLY], prm[P.BETA_L]
    return 1.0 - p / beta_l + alpha * (pa / (pa + p)) ** (1.0 / n)


@pytest.mark.parametrize('p_bar', [0.0, 1.0, 10.0, 100.0, 400.0, 690.0])
def test_bulk_modulus_is_minus_v_dp_dv(p_bar):
    """Check beta = -V dp/dV of liquid + polytropic air: the (n+1)/n power (erratum 1)."""
    prm = packed()
    p = p_bar * 1e5
    h = max(1.0, 1e-6 * p)
    v = _mixture_volume(p, prm)
    dv = (_mixture_volume(p + h, prm) - _mixture_volume(p - h, prm)) / (2 * h)
    beta_exact = -v / dv
    beta, _ = fluid.bulk_modulus(p, prm)
    # the formula neglects the liquid's own compression in the numerator: < p / beta_l
    assert beta == pytest.approx(beta_exact, rel=3e-6 + 1.2 * p / prm[P.BETA_L])


def test_bulk_modulus_limits_and_derivative():
    prm = packed()
    beta0, _ = fluid.bulk_modulus(0.0, prm)
    beta_hi, _ = fluid.bulk_modulus(690e5, prm)
    assert beta0 < 0.01 * prm[P.BETA_L]          # air dominates near atmospheric
    assert 0.97 * prm[P.BETA_L] < beta_hi < prm[P.BETA_L]
    no_air = pack(tool('fluid.air_fraction=0.0'), 'no_load')
    assert fluid.bulk_modulus(1e6, no_air)[0] == pytest.approx(no_air[P.BETA_L])
    for p in (-9e4, 0.0, 3e5, 5e7):
        b1, d = fluid.bulk_modulus(p, prm)
        b2, _ = fluid.bulk_modulus(p + 10.0, prm)
        b0, _ = fluid.bulk_modulus(p - 10.0, prm)
        assert d == pytest.approx((b2 - b0) / 20.0, rel=1e-4)


@pytest.mark.parametrize('p', [-2e5, -1.01e5, -1e6, -1e9])
def test_bulk_modulus_below_vacuum_stays_finite_and_positive(p):
    beta, d = fluid.bulk_modulus(p, packed())
    assert math.isfinite(beta) and beta > 0.0 and math.isfinite(d)


@pytest.mark.parametrize('dp', [1e5, 1e6, 6.9e7, -1e5, -6.9e7])
def test_orifice_turbulent_limit_sign_and_magnitude(dp):
    prm = packed()
    area = 2e-6
    q, dq_da, dq_ddp = fluid.orifice(area, dp, prm)
    exact = math.copysign(prm[P.C_D] * area * math.sqrt(2.0 * abs(dp) / prm[P.RHO]), dp)
    assert q == pytest.approx(exact, rel=2.0 * (prm[P.P_CR] / dp) ** 2 + 1e-9)
    assert q * dp > 0.0
    assert dq_da == pytest.approx(q / area)
    assert dq_ddp > 0.0


def test_orifice_regular_at_zero_drop():
    prm = packed()
    q0, _, slope0 = fluid.orifice(1e-6, 0.0, prm)
    assert q0 == 0.0
    assert math.isfinite(slope0) and slope0 > 0.0
    q1, _, _ = fluid.orifice(1e-6, 1.0, prm)
    assert q1 == pytest.approx(slope0 * 1.0, rel=1e-6)
    assert fluid.orifice(1e-6, -5e4, prm)[0] == pytest.approx(-fluid.orifice(1e-6, 5e4, prm)[0])


def test_closed_chamber_compression_follows_bulk_modulus():
    """
    Turn the cam with both check valves held shut: int dp / beta(p) = ln(V0 / V).

    The valves are held by a huge spring preload and have no leakage; the motor is
    replaced by a flywheel (huge inertia, motor off) turning at constant speed.
    """
    t = tool('inlet_valve.spring_preload_m=10.0', 'outlet_valve.spring_preload_m=10.0',
             'inlet_valve.leakage_area_m2=0.0', 'outlet_valve.leakage_area_m2=0.0',
             'motor.inertia_kg_m2=1e6', 'pump.piston_damping_per_circumference_n_s_per_m2=0.0',
             'pump.leakage_conductance_per_circumference_m2_per_pa_s=0.0')
    prm = pack(t, 'no_load')
    x = initial_state(t)
    omega = 50.0
    x[S.OMEGA_M] = omega
    u = np.zeros(3)
    u[U.VOLTAGE] = 0.0
    rtol, atol = 1e-10, np.full(x.size, 1e-12)
    atol[S.P_PUMP] = 1e-3
    stats = np.zeros(N_STATS, dtype=np.int64)
    work = make_work(x.size)
    r, e, ap, v0 = prm[P.R_GT], prm[P.ECC], prm[P.A_P], prm[P.V_PO]
    theta_s = 0.75
    t_end = theta_s * r / omega
    status, _ = advance(x, 0.0, t_end, u, prm, rtol, atol, 1e-7, 1e-3, stats, work)
    assert status == 0
    th = x[S.THETA_M] / r
    assert th == pytest.approx(theta_s, rel=1e-6)
    vol = v0 + ap * e * (1.0 + math.cos(th))
    vol0 = v0 + 2.0 * ap * e
    lhs, _ = quad(lambda p: 1.0 / fluid.bulk_modulus(p, prm)[0], 0.0, x[S.P_PUMP],
                  epsabs=0.0, epsrel=1e-10, limit=200)
    assert x[S.P_PUMP] > 50e5
    # 5e-4: the smoothed seat contact leaves an effective gap of ~1e-13 m^2 (leak)
    assert lhs == pytest.approx(math.log(vol0 / vol), rel=5e-4)
