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

"""Gear train between motor and cam shaft (Eqs. 6-7)."""

from ._jit import kernel
from .smooth import sabs
from .states import P


@kernel
def load_torque(cam_torque, prm):
    """
    Load torque on the motor T_L from the cam torque T_s, Eq. 7.

    Eq. 7 gives T_L = T_s / (eta R_GT) for power flowing from motor to cam.  Written as
    T_L = (T_s + (1/eta - 1) |T_s|) / R_GT the gear loss (1/eta - 1)|T_s| omega_s is
    dissipative in both directions, so a back-driven gear (piston inertia, re-expansion)
    does not create energy; for T_s >> T_EPS it equals Eq. 7 exactly.
    Returns (T_L, dT_L/dT_s).
    """
    a, da = sabs(cam_torque, prm[P.T_EPS])
    inv_r = 1.0 / prm[P.R_GT]
    k = prm[P.K_GEAR]
    return (cam_torque + k * a) * inv_r, (1.0 + k * da) * inv_r


@kernel
def gear_loss_power(cam_torque, omega_m, prm):
    """Power lost in the gear train [W]."""
    a, _ = sabs(cam_torque, prm[P.T_EPS])
    return prm[P.K_GEAR] * a * omega_m / prm[P.R_GT]
