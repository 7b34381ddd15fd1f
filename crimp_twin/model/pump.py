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

"""Radial piston pump: kinematics (Eq. 9), cam torque (Eq. 10) and chamber (Eq. 8)."""

import math

from ._jit import kernel
from .states import P


@kernel
def piston(theta_m, omega_m, prm):
    """
    Piston position and velocity from the motor angle and speed, Eqs. 6 and 9.

    Erratum 4: the piston follows the cam angle theta_s = theta_m / R_GT, not the motor
    angle.  Returns (x_p, xdot_p, dxdot_dtheta_m, dxdot_domega_m, sin, cos, omega_s).
    """
    r = prm[P.R_GT]
    e = prm[P.ECC]
    th = theta_m / r
    om = omega_m / r
    s = math.sin(th)
    c = math.cos(th)
    return e * (1.0 - c), e * s * om, e * c * om / r, e * s / r, s, c, om


@kernel
def cam_torque(sin_s, cos_s, omega_s, p_pump, prm):
    """
    Cam shaft torque T_s, Eq. 10/18 with the lever arm corrected (erratum 6).

    The piston force F = m_p e omega_s^2 cos + c_p xdot_p + p_p A_p acts on the cam with
    lever arm dx_p/dtheta_s = e sin(theta_s); the printed pressure term lacks the sine
    and the printed damping term lacks one sine (its mean would be zero).  The small
    term m_p e sin(theta_s) omega_s' (variable inertia m_p e^2 sin^2, under 1e-4 of
    I_m R_GT^2 here) is neglected, as in the paper.  Takes sin and cos of the cam angle
    and the cam speed from ``piston`` (computed once per right-hand side).
    Returns (T_s, dT_s/dtheta_m, dT_s/domega_m, dT_s/dp_p).
    """
    r = prm[P.R_GT]
    e = prm[P.ECC]
    mp = prm[P.M_P]
    cp = prm[P.C_P]
    ap = prm[P.A_P]
    s = sin_s
    c = cos_s
    om = omega_s
    force = mp * e * om * om * c + cp * e * om * s + p_pump * ap
    dforce_dth = -mp * e * om * om * s + cp * e * om * c
    ts = e * s * force
    dts_dth = e * c * force + e * s * dforce_dth
    dts_dom = e * s * (2.0 * mp * e * om * c + cp * e * s)
    return ts, dts_dth / r, dts_dom / r, e * s * ap


@kernel
def chamber_volume(cos_s, sin_s, prm):
    """Pump chamber volume V_po + A_p (2e - x_p), Eq. 8 (erratum 4), and dV/dtheta_m."""
    e = prm[P.ECC]
    ap = prm[P.A_P]
    return prm[P.V_PO] + ap * e * (1.0 + cos_s), -ap * e * sin_s / prm[P.R_GT]


@kernel
def piston_loss_power(xdot_p, prm):
    """Power dissipated by piston damping c_p xdot_p^2 [W]."""
    return prm[P.C_P] * xdot_p * xdot_p
