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

"""Spring-loaded ball check valve: seat geometry (Eqs. 12, 14) and ball motion (Eq. 13)."""

import math

from ._jit import kernel
from .smooth import cap, pos
from .states import V


@kernel
def geometry(x_b, prm, b):
    """
    Flow area and pressure area of a ball on a sharp-edged seat.

    The ball (radius r_b) sits on a seat edge of radius r_v; seated, its centre is
    z0 = sqrt(r_b^2 - r_v^2) above the edge plane, so the contact angle of Eq. 14 is
    alpha_0 = 2 asin(r_v / r_b).  Lifted by x_b, the gap from the edge to the ball is
    s = sqrt(r_v^2 + (z0 + x_b)^2) - r_b and the line from the edge to the ball centre
    meets the ball at radius r_p = r_b r_v / sqrt(r_v^2 + (z0 + x_b)^2), which is
    d_p / 2 of Eq. 14 exactly.  The flow area is the lateral area of that frustum,
    pi (r_v + r_p) s (erratum 8: the paper prints pi (r_v - r_p) sqrt(...), which is not
    zero when seated), capped smoothly at the orifice area, plus a leakage area.
    Returns (A, dA/dx_b, A_pb, dA_pb/dx_b).
    """
    rb = prm[b + V.R_B]
    rv = prm[b + V.R_V]
    y, dy = pos(x_b, 0.1 * prm[b + V.D_C])
    z = prm[b + V.Z0] + y
    dist = math.sqrt(rv * rv + z * z)
    s = dist - rb
    rp = rb * rv / dist
    ddist = z / dist
    drp = -rb * rv * z / (dist * dist * dist)
    a_geo = math.pi * (rv + rp) * s
    da_geo = math.pi * (drp * s + (rv + rp) * ddist)
    a_orif = prm[b + V.A_ORIF]
    a_cap, da_cap = cap(a_geo, a_orif)
    area = prm[b + V.A_LEAK] + a_cap
    darea = da_cap * da_geo * dy
    apb = math.pi * rp * rp
    dapb = 2.0 * math.pi * rp * drp * dy
    return area, darea, apb, dapb


@kernel
def contact(pen, vel_in, k, c, d):
    """
    Penalty contact force for penetration ``pen`` closing at speed ``vel_in``.

    F = k pos(pen) + c w(pen) vel_in, with w = d pos / d pen a smooth contact indicator,
    so the force and damping fade out continuously as the bodies separate.
    Returns (F, dF/dpen, dF/dvel_in).
    """
    pp, w = pos(pen, d)
    r2 = pen * pen + d * d
    dw = 0.5 * d * d / (r2 * math.sqrt(r2))
    return k * pp + c * w * vel_in, k * w + c * dw * vel_in, c * w


@kernel
def ball_acceleration(x_b, v_b, dp, apb, dapb, prm, b):
    """
    Ball acceleration, Eq. 13, with seat and lift-stop contacts.

    m_b x'' = dp A_pb - c_b x' - k_cv (x + x_cv) + F_seat - F_stop; dp is the pressure
    difference that opens the valve.  Returns (a, da/dx, da/dv, da/ddp).
    """
    inv_m = 1.0 / prm[b + V.M_B]
    kc = prm[b + V.K_C]
    cc = prm[b + V.C_C]
    dc = prm[b + V.D_C]
    f_seat, dfs_dpen, dfs_dvin = contact(-x_b, -v_b, kc, cc, dc)
    f_stop, dft_dpen, dft_dvin = contact(x_b - prm[b + V.X_MAX], v_b, kc, cc, dc)
    k = prm[b + V.K_CV]
    force = dp * apb - prm[b + V.C_B] * v_b - k * (x_b + prm[b + V.X_CV]) + f_seat - f_stop
    dforce_dx = dp * dapb - k - dfs_dpen - dft_dpen
    dforce_dv = -prm[b + V.C_B] - dfs_dvin - dft_dvin
    return force * inv_m, dforce_dx * inv_m, dforce_dv * inv_m, apb * inv_m
