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
from .smooth import pos
from .states import P


@kernel
def piston(theta_m, omega_m, prm):
    """
    Piston position and velocity from the motor angle and speed, Eqs. 6 and 9.

    Erratum 4: the piston follows the cam angle theta_s = theta_m / R_GT, not the motor
    angle.  Returns (x_p, xdot_p, dxdot_dtheta_m, dxdot_domega_m, sin, cos, omega_s).
    """
    inv_r = 1.0 / prm[P.R_GT]
    e = prm[P.ECC]
    th = theta_m * inv_r
    om = omega_m * inv_r
    s = math.sin(th)
    c = math.cos(th)
    return e * (1.0 - c), e * s * om, e * c * om * inv_r, e * s * inv_r, s, c, om


@kernel
def seal_friction(xdot_p, p_pump, prm):
    """
    Piston seal friction force, opposing the piston velocity [N].

    F = (F_c + F_pp pos(p_p)) tanh(xdot_p / v_s): a Coulomb part (seal preload) and a
    part proportional to the chamber pressure that energises the seal, both per unit
    seal circumference in the parameter file (so they scale with pi d_pp).  The paper
    lumps all piston losses into its viscous c_p (Eq. 10); this is the loss its
    conclusion says it left out ("pump efficiency").  The tanh makes the reversal at the
    dead centres smooth (v_s is a small fraction of the piston speed).
    Returns (F, dF/dxdot_p, dF/dp_p).
    """
    pp, dpp = pos(p_pump, prm[P.P_CR])
    fs = prm[P.F_SEAL_C] + prm[P.F_SEAL_P] * pp
    inv_vs = 1.0 / prm[P.V_SEAL]
    th = math.tanh(xdot_p * inv_vs)
    return fs * th, fs * (1.0 - th * th) * inv_vs, prm[P.F_SEAL_P] * dpp * th


@kernel
def torque_area(prm):
    """
    Piston area of the cam torque's pressure term [m^2]: A_P, or the as-computed slip's.

    The tool (flag zero) uses the piston's own area.  The as-computed reading of the
    design study (reading.py, docs/validation.md) keeps the as-is piston area here while
    the flow of Eq. 8 uses the design's piston: the slip that reproduces the paper's
    design study.  Under Eq. 22 (d_pp^2 / R_GT constant) it equals a motor load torque of
    T_s R_as / (eta R_GT^2) on the pressure term.
    """
    a = prm[P.SLIP_CAM_AREA]
    return a if a > 0.0 else prm[P.A_P]


@kernel
def cam_torque(sin_s, cos_s, omega_s, p_pump, prm):
    """
    Cam shaft torque T_s, Eq. 10/18 with the lever arm corrected (erratum 6).

    The piston force F = m_p e omega_s^2 cos + c_p xdot_p + p_p A_p + F_seal acts on the
    cam with lever arm dx_p/dtheta_s = e sin(theta_s); the printed pressure term lacks
    the sine and the printed damping term lacks one sine (its mean would be zero).  The
    seal friction F_seal (``seal_friction``) is an addition to the paper.  The pressure
    acts on ``torque_area`` (A_p, but for the as-computed reading).  The small
    term m_p e sin(theta_s) omega_s' (variable inertia m_p e^2 sin^2, under 1e-4 of
    I_m R_GT^2 here) is neglected, as in the paper.  Takes sin and cos of the cam angle
    and the cam speed from ``piston`` (computed once per right-hand side).
    Returns (T_s, dT_s/dtheta_m, dT_s/domega_m, dT_s/dp_p).
    """
    r = prm[P.R_GT]
    e = prm[P.ECC]
    mp = prm[P.M_P]
    cp = prm[P.C_P]
    ap = torque_area(prm)
    s = sin_s
    c = cos_s
    om = omega_s
    xpd = e * om * s
    ff, dff_dv, dff_dp = seal_friction(xpd, p_pump, prm)
    force = mp * e * om * om * c + cp * xpd + p_pump * ap + ff
    dforce_dth = -mp * e * om * om * s + (cp + dff_dv) * e * om * c
    dforce_dom = 2.0 * mp * e * om * c + (cp + dff_dv) * e * s
    ts = e * s * force
    dts_dth = e * c * force + e * s * dforce_dth
    dts_dom = e * s * dforce_dom
    inv_r = 1.0 / r
    return ts, dts_dth * inv_r, dts_dom * inv_r, e * s * (ap + dff_dp)


@kernel
def leakage(p_pump, prm):
    """
    Laminar leakage past the piston to the reservoir, g pi d_pp (p_p - p_OR) [m^3/s].

    An annular clearance c over a seal length L passes pi d c^3 / (12 mu L) per pascal;
    the paper assumes none ("the pump is sealed").  Returns (Q, dQ/dp_p).
    """
    g = prm[P.G_LEAK]
    return g * (p_pump - prm[P.P_OR]), g


@kernel
def chamber_volume(cos_s, sin_s, prm):
    """Pump chamber volume V_po + A_p (2e - x_p), Eq. 8 (erratum 4), and dV/dtheta_m."""
    e = prm[P.ECC]
    ap = prm[P.A_P]
    return prm[P.V_PO] + ap * e * (1.0 + cos_s), -ap * e * sin_s / prm[P.R_GT]


@kernel
def piston_loss_power(xdot_p, prm):
    """Power dissipated by viscous piston damping c_p xdot_p^2 [W]."""
    return prm[P.C_P] * xdot_p * xdot_p


@kernel
def seal_loss_power(xdot_p, p_pump, prm):
    """Power dissipated by seal friction, F_seal xdot_p >= 0 [W]."""
    return seal_friction(xdot_p, p_pump, prm)[0] * xdot_p
