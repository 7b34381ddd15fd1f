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
Single-acting spring-return cylinder (Eqs. 15-16), the return valve and the relief valve.

Both valves drain the cylinder to the reservoir through the regularised orifice of
fluid.orifice.  The return valve opens with the release trigger.  The relief valve (the
paper: "only actuated if the pressure sensor fails") is shut below its cracking pressure
and opens over a band of pressure to its full area, as a direct-acting poppet's spring
lets it; its cracking pressure lies above the cutoff, so in a healthy crimp it never
opens and its area is exactly zero.  The faults of faults.py enter here as their
parameters (a leak area past either seat, a stuck opening), never as a branch on a mode.
"""

from ._jit import kernel
from .smooth import contact
from .states import F, P


@kernel
def return_valve_area(opening, prm):
    """
    Flow area of the return valve [m^2] for its commanded opening (0 shut, 1 open).

    A stuck valve (F.RET_STUCK) holds F.RET_STUCK_OPEN whatever it is told; a worn seat
    adds F.RET_LEAK.
    """
    if prm[F.RET_STUCK] > 0.5:
        opening = prm[F.RET_STUCK_OPEN]
    return opening * prm[P.A_RET] + prm[F.RET_LEAK]


@kernel
def relief_valve_area(p_c, prm):
    """
    Flow area of the relief valve at cylinder pressure p_c, and its derivative.

    Shut (exactly 0) below F.REL_CRACK; from there to F.REL_FULL the opening follows a
    smoothstep 3 s^2 - 2 s^3 of s = (p_c - crack) / (full - crack), continuous with its
    slope at both ends; a stuck valve holds F.REL_STUCK_OPEN; a leak adds F.REL_LEAK.
    Returns (area [m^2], d area / d p_c [m^2/Pa]).
    """
    area = prm[F.REL_AREA]
    leak = prm[F.REL_LEAK]
    if prm[F.REL_STUCK] > 0.5:
        return prm[F.REL_STUCK_OPEN] * area + leak, 0.0
    crack = prm[F.REL_CRACK]
    if area == 0.0 or p_c <= crack:
        return leak, 0.0
    band = prm[F.REL_FULL] - crack
    s = (p_c - crack) / band
    if s >= 1.0:
        return area + leak, 0.0
    return area * s * s * (3.0 - 2.0 * s) + leak, area * 6.0 * s * (1.0 - s) / band


@kernel
def volume(x_r, prm):
    """Cylinder oil volume V_co + A_r x_r (Eq. 15 with a dead volume) [m^3]."""
    return prm[P.V_CO] + prm[P.A_R] * x_r


@kernel
def ram_acceleration(x_r, v_r, p_c, f_app, df_app, prm):
    """
    Ram acceleration, Eq. 16, with rear and front end stops.

    m_r x'' = p_c A_r - c_r x' - k_r (x + x_ro) - F_A + F_rear - F_front.
    Returns (a, da/dx, da/dv, da/dp_c).
    """
    inv_m = 1.0 / prm[P.M_R]
    ks = prm[P.K_STOP]
    cs = prm[P.C_STOP]
    ds = prm[P.D_STOP]
    f_rear, dfr_dpen, dfr_dvin = contact(-x_r, -v_r, ks, cs, ds)
    f_front, dff_dpen, dff_dvin = contact(x_r - prm[P.STROKE], v_r, ks, cs, ds)
    ar = prm[P.A_R]
    kr = prm[P.K_R]
    force = (p_c * ar - prm[P.C_R] * v_r - kr * (x_r + prm[P.X_RO]) - f_app
             + f_rear - f_front)
    dforce_dx = -kr - df_app - dfr_dpen - dff_dpen
    dforce_dv = -prm[P.C_R] - dfr_dvin - dff_dvin
    return force * inv_m, dforce_dx * inv_m, dforce_dv * inv_m, ar * inv_m


@kernel
def stop_force(x_r, v_r, prm):
    """Net force of the rear and front end stops on the ram, F_rear - F_front [N]."""
    ks = prm[P.K_STOP]
    cs = prm[P.C_STOP]
    ds = prm[P.D_STOP]
    f_rear = contact(-x_r, -v_r, ks, cs, ds)[0]
    f_front = contact(x_r - prm[P.STROKE], v_r, ks, cs, ds)[0]
    return f_rear - f_front
