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

"""Oil with entrained air (Eq. 11, corrected) and the regularised orifice (Eq. 2)."""

import math

from ._jit import kernel
from .smooth import pos
from .states import P


@kernel
def bulk_modulus(p_gauge, prm):
    """
    Effective bulk modulus of oil with entrained air, Eq. 11 corrected.

    Erratum 1: the printed denominator has (p_a + p) to the power 1; the compliance of
    a polytropic gas bubble volume alpha (p_a/P)^(1/n) is 1/(n P), which gives the
    power (n + 1)/n used here.  The absolute pressure is floored smoothly at P_MIN
    (about the oil's vapour pressure) so no reachable state gives a negative base.

    Parameters
    ----------
    p_gauge : float
        Gauge pressure [Pa].
    prm : ndarray
        Packed parameters.

    Returns
    -------
    beta : float
        Effective bulk modulus [Pa].
    dbeta_dp : float
        Its derivative with respect to gauge pressure [1].

    """
    beta_l = prm[P.BETA_L]
    alpha = prm[P.ALPHA]
    inv_n = 1.0 / prm[P.N_POLY]
    pmin = prm[P.P_MIN]
    pa = prm[P.P_ATM]
    pabs, dpabs = pos(pa + p_gauge - pmin, 0.1 * pmin)
    pabs += pmin
    inv_p = 1.0 / pabs
    a1 = alpha * math.exp(math.log(pa * inv_p) * inv_n)     # air volume fraction at pabs
    num = 1.0 + a1
    t = a1 * beta_l * inv_n * inv_p
    den = 1.0 + t
    inv_den = 1.0 / den
    beta = beta_l * num * inv_den
    dnum = -a1 * inv_n * inv_p
    dden = -t * (1.0 + inv_n) * inv_p
    dbeta = beta_l * (dnum * den - num * dden) * inv_den * inv_den
    return beta, dbeta * dpabs


@kernel
def orifice(area, dp, prm):
    """
    Orifice flow, Eq. 2, with the square-root singularity removed.

    q = C_d A sqrt(2/rho) dp / (dp^2 + p_cr^2)^(1/4): the turbulent law for
    |dp| >> p_cr, laminar-like (linear) below, finite slope at dp = 0.

    Returns
    -------
    q : float
        Volume flow in the direction of dp [m^3/s].
    dq_dA : float
        Derivative with respect to area [m/s].
    dq_ddp : float
        Derivative with respect to the pressure drop [m^3/(s Pa)].

    """
    pcr = prm[P.P_CR]
    k = prm[P.C_D] * prm[P.SQ2RHO]
    r2 = dp * dp + pcr * pcr
    q4 = math.sqrt(math.sqrt(r2))
    inv = 1.0 / (q4 * r2)     # one division for both
    g = dp * r2 * inv
    dg = (0.5 * dp * dp + pcr * pcr) * inv
    return k * area * g, k * g, k * area * dg
