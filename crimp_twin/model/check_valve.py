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
Spring-loaded ball check valve: geometry (Eqs. 12, 14), ball (Eq. 13), seat and stop.

The ball's seat and its lift stop are rigid and the impacts plastic (issue 22; MODEL_NOTES
section 4 allows penalty contacts or events).  A ball is in one of three regions:

* SEATED: held at x_b = 0 with x_b' = 0 while the pressure force on it does not exceed the
  spring preload, dp A_pb,seat <= k_cv x_cv (``seat_margin`` <= 0);
* FREE: Eq. 13 without contact forces, between the seat and the stop;
* AT_STOP: held at x_b = x_max while dp A_pb,stop >= k_cv (x_max + x_cv)
  (``stop_margin`` >= 0).

A free ball that reaches its seat or stop stops there (its velocity is set to zero: the
impact is plastic) and is held if the force keeps it there; a held ball is released when
its margin changes sign.  The integrator locates these events (``integrator.advance``)
and holds each valve's region constant over a step, so the right-hand side is smooth
within every step.  Until issue 22 the seat and stop were penalty contacts (1e7 N/m,
70 N s/m, a 0.2 um smoothed onset); their microsecond transients at every impact set most
of the integrator's steps (docs/model.md, numerics).  What a landing takes out of the
ball (``landing_loss``: its kinetic energy, and the spring energy of the small move onto
the surface) is booked by the integrator (``integrator.land_balls``) as the energy
budget's ball impacts.
"""

import math

from ._jit import kernel
from .smooth import cap
from .states import V

SEATED = 0
FREE = 1
AT_STOP = 2


@kernel
def geometry(x_b, prm, b, region):
    """
    Flow area and pressure area of a ball on a sharp-edged seat, in ``region``.

    The ball (radius r_b) sits on a seat edge of radius r_v; seated, its centre is
    z0 = sqrt(r_b^2 - r_v^2) above the edge plane, so the contact angle of Eq. 14 is
    alpha_0 = 2 asin(r_v / r_b).  Lifted by x_b, the gap from the edge to the ball is
    s = sqrt(r_v^2 + (z0 + x_b)^2) - r_b and the line from the edge to the ball centre
    meets the ball at radius r_p = r_b r_v / sqrt(r_v^2 + (z0 + x_b)^2), which is
    d_p / 2 of Eq. 14 exactly.  The flow area is the lateral area of that frustum,
    pi (r_v + r_p) s (erratum 8: the paper prints pi (r_v - r_p) sqrt(...), which is not
    zero when seated), capped smoothly at the orifice area, plus a leakage area.  A held
    ball is at its seat (the leakage alone) or its stop whatever x_b says; a free ball's
    geometry is the analytic one at x_b (it extends smoothly past the seat and the stop
    for the integrator's stage values; a ball that a step ends past its seat or stop is
    put on it, ``integrator.land_balls``).
    Returns (A, dA/dx_b, A_pb, dA_pb/dx_b).
    """
    if region == SEATED:
        # the frustum is closed (s = 0, r_p = r_v): the leakage alone
        return prm[b + V.A_LEAK], 0.0, prm[b + V.APB_SEAT], 0.0
    rb = prm[b + V.R_B]
    rv = prm[b + V.R_V]
    if region == AT_STOP:
        y, dy = prm[b + V.X_MAX], 0.0
    else:
        y, dy = x_b, 1.0
    z = prm[b + V.Z0] + y
    dist = math.sqrt(rv * rv + z * z)
    inv_d = 1.0 / dist
    s = dist - rb
    rp = rb * rv * inv_d
    ddist = z * inv_d
    drp = -rp * ddist * inv_d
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
def seat_margin(dp, prm, b):
    """
    Net force lifting a seated ball [N]: dp A_pb,seat - k_cv x_cv (held while <= 0).

    dp is the pressure difference that opens the valve; A_pb,seat = pi r_v^2 (Eq. 14 at
    x_b = 0).  Its derivative with respect to dp is A_pb,seat.
    """
    return dp * prm[b + V.APB_SEAT] - prm[b + V.K_CV] * prm[b + V.X_CV]


@kernel
def stop_margin(dp, prm, b):
    """Net force holding a ball on its lift stop [N]: dp A_pb,stop - k_cv (x_max + x_cv)."""
    return (dp * prm[b + V.APB_STOP]
            - prm[b + V.K_CV] * (prm[b + V.X_MAX] + prm[b + V.X_CV]))


@kernel
def region_of(x_b, dp, prm, b):
    """
    Return the region of a ball at lift ``x_b`` under pressure difference ``dp``.

    SEATED at or below the seat while the seat margin is not positive, AT_STOP at or
    beyond the stop while the stop margin is not negative, FREE otherwise.  A state has
    one region: the integrator locks it at each step's start and moves a ball that
    reached its seat or stop onto it, at rest.
    """
    if x_b <= 0.0 and seat_margin(dp, prm, b) <= 0.0:
        return SEATED
    if x_b >= prm[b + V.X_MAX] and stop_margin(dp, prm, b) >= 0.0:
        return AT_STOP
    return FREE


@kernel
def ball_acceleration(x_b, v_b, dp, apb, dapb, prm, b, region):
    """
    Ball acceleration, Eq. 13, of a free ball; zero for a held one.

    m_b x'' = dp A_pb - c_b x' - k_cv (x + x_cv); dp is the pressure difference that
    opens the valve.  Returns (a, da/dx, da/dv, da/ddp).
    """
    if region != FREE:
        return 0.0, 0.0, 0.0, 0.0
    inv_m = 1.0 / prm[b + V.M_B]
    k = prm[b + V.K_CV]
    force = dp * apb - prm[b + V.C_B] * v_b - k * (x_b + prm[b + V.X_CV])
    dforce_dx = dp * dapb - k
    return force * inv_m, dforce_dx * inv_m, -prm[b + V.C_B] * inv_m, apb * inv_m


@kernel
def landing_loss(x_b, v_b, x_to, prm, b):
    """
    Energy a plastic landing takes out of a ball moved from (x_b, v_b) to (x_to, 0) [J].

    The ball's mechanical energy (Eq. 13) is 0.5 m_b v_b^2 + 0.5 k_cv (x_b + x_cv)^2; the
    landing removes all of the first and changes the second by the move onto the surface,
    0.5 k_cv (x_b - x_to) (x_b + x_to + 2 x_cv) (negative for a ball put back up onto its
    seat: the spring is compressed a little more).  Returns (total, kinetic).
    """
    kinetic = 0.5 * prm[b + V.M_B] * v_b * v_b
    spring = 0.5 * prm[b + V.K_CV] * (x_b - x_to) * (x_b + x_to + 2.0 * prm[b + V.X_CV])
    return kinetic + spring, kinetic
