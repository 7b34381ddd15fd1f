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

"""Single-acting spring-return cylinder (Eqs. 15-16) and the return valve."""

from ._jit import kernel
from .smooth import contact
from .states import P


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
