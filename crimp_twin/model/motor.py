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

"""Motor: field-controlled DC model (Eqs. 3-4) and linear current model (Eq. 5)."""

import math

from ._jit import kernel
from .smooth import pos
from .states import P


@kernel
def field_current_rate(i_f, omega_m, on, voltage, r_source, prm):
    """
    Rate of the field current, Eq. 3; returns (rate, d/di_f, d/domega_m).

    ``voltage`` is the source's EMF and ``r_source`` the resistance behind it (the pack's,
    pack.py; 0 for the ideal source): while on, the winding sees the terminal voltage
    V_t = voltage - r_source (i_f + i_d), i_d the drive's own draw (P.I_DRIVE).

    When the electronics switch the motor off they short the winding through the
    bridge (V_f = 0): the back EMF drives a braking current, the "software braking" the
    paper mentions but does not model.  Deviation: the paper does not say what V_f is
    when the motor is off.  No battery current flows then (see ``linear_current``).
    On a coasting bench (``bench.Bench.coast_when_off``) the winding is open instead.
    """
    inv_l = 1.0 / prm[P.L_F]
    if on <= 0.5 and prm[P.B_COAST] > 0.5:
        # bench only (bench.py): winding open, the current decays through R_f / L_f
        return -prm[P.R_F] * i_f * inv_l, -prm[P.R_F] * inv_l, 0.0
    if on <= 0.5:
        return ((-prm[P.R_F] * i_f - prm[P.K_B] * omega_m) * inv_l,
                -prm[P.R_F] * inv_l, -prm[P.K_B] * inv_l)
    v = voltage - r_source * (i_f + prm[P.I_DRIVE])
    return ((v - prm[P.R_F] * i_f - prm[P.K_B] * omega_m) * inv_l,
            -(prm[P.R_F] + r_source) * inv_l, -prm[P.K_B] * inv_l)


@kernel
def speed_rate(i_f, omega_m, load_torque, prm):
    """
    Motor acceleration, Eq. 4 (Eq. 17 row 3 corrected, erratum 3).

    The printed row divides by R_GT I_m and multiplies c_m by the angle x_2; Eq. 4 is
    the consistent form: I_m omega' = K_T i_f - c_m omega - T_L.  Returns
    (rate, d/di_f, d/domega, d/dT_L).
    """
    inv_i = 1.0 / prm[P.I_M]
    return ((prm[P.K_T] * i_f - prm[P.C_M] * omega_m - load_torque) * inv_i,
            prm[P.K_T] * inv_i, -prm[P.C_M] * inv_i, -inv_i)


@kernel
def linear_current(load_torque, on, prm):
    """
    Battery current of Eq. 5 (Eq. 21 with c_is for i_mc, erratum 7) [A].

    i = c_is pos(T_L) + i_o while the motor is on, 0 A while off (not i_o).  Deviation:
    Eq. 5 is a static map fitted at positive load; applied to the instantaneous T_L it
    would draw negative current whenever the cam back-drives the motor (dead-volume
    re-expansion, piston inertia).  The drive does not regenerate into the pack, so only
    the positive part of T_L draws current (smoothed over I_EPS, 1e-5 N m).
    Returns (current, d/dT_L).
    """
    if on > 0.5:
        tp, dtp = pos(load_torque, prm[P.I_EPS])
        return prm[P.C_IS] * tp + prm[P.I_O], prm[P.C_IS] * dtp
    return 0.0, 0.0


@kernel
def pack_current(i_f, on, prm):
    """
    Return the physical current from the source: i_f + i_d while on, 0 A off [A].

    While on, the drive connects the winding to the pack (full duty: the crimper runs at
    one speed), so the pack carries the winding's current i_f, in either direction, plus
    the electronics' and drive's own draw i_d (P.I_DRIVE).  While off the winding is
    shorted through the bridge (``field_current_rate``): no current from the pack; the
    standby draw is below what the books carry.  Returns (current, d/di_f).
    """
    if on > 0.5:
        return i_f + prm[P.I_DRIVE], 1.0
    return 0.0, 0.0


@kernel
def brake_torque(omega_m, prm):
    """
    Bench brake on the motor shaft, T_b tanh(omega_m / 1 rad/s); returns (T, dT/domega).

    A dynamometer brake opposes the motion; the tanh makes it vanish smoothly at rest so
    a brake larger than the stall torque holds the rotor instead of reversing it.
    """
    tb = prm[P.B_BRAKE]
    if tb == 0.0:
        return 0.0, 0.0
    th = math.tanh(omega_m)
    return tb * th, tb * (1.0 - th * th)
