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
The assembled right-hand side, Eq. 17, and its exact Jacobian.

``rhs_jac`` is the compiled hot path: it fills dx/dt and, on request, the analytic
Jacobian d(dx/dt)/dx, built by the chain rule from the subsystem functions (each of
which returns its own partial derivatives).  ``rhs(t, x, u, p)`` is the checked public
wrapper.  Rows follow Eq. 17; comments give the equation and every deviation.
"""

import numpy as np

from . import check_valve, cylinder, fluid, gear, load, motor, pump
from ._jit import kernel
from .states import N_INPUTS, N_STATES, P, S, U, Y

# The nonzeros ``rhs_jac`` can write, row by row (the columns of each row of df/dx):
# the static pattern of the unrolled LU (static_lu.py, scripts/make_static_lu.py).  A
# term added to the Jacobian outside it is not lost: the integrator then factors those
# steps with its dense LU (test_integrator checks that no entry lies outside today).
JAC_PATTERN = (
    (S.I_F, S.OMEGA_M),                                          # row 1
    (S.OMEGA_M,),                                                # row 2
    (S.I_F, S.THETA_M, S.OMEGA_M, S.P_PUMP),                     # row 3
    (S.THETA_M, S.OMEGA_M, S.P_PUMP, S.XB_IN, S.XB_OUT, S.P_CYL),  # row 4
    (S.VB_IN,),                                                  # row 5
    (S.P_PUMP, S.XB_IN, S.VB_IN),                                # row 6
    (S.VB_OUT,),                                                 # row 7
    (S.P_PUMP, S.XB_OUT, S.VB_OUT, S.P_CYL),                     # row 8
    (S.P_PUMP, S.XB_OUT, S.P_CYL, S.X_RAM, S.V_RAM),             # row 9
    (S.V_RAM,),                                                  # row 10
    (S.P_CYL, S.X_RAM, S.V_RAM),                                 # row 11
    (S.I_F, S.THETA_M, S.OMEGA_M, S.P_PUMP),                     # energy
    (S.I_F,),                                                    # charge
    (S.I_F,),                                                    # charge squared
)
JAC_MASK = np.zeros((N_STATES, N_STATES), np.int8)
for _row, _cols in enumerate(JAC_PATTERN):
    JAC_MASK[_row, list(_cols)] = 1
JAC_MASK[np.arange(N_STATES), np.arange(N_STATES)] = 1   # G has the diagonal
JAC_MASK.setflags(write=False)


@kernel
def valve_regions(x, prm):
    """Regions (check_valve.SEATED, FREE, AT_STOP) of the inlet and outlet balls at x."""
    p_p = x[S.P_PUMP]
    return (check_valve.region_of(x[S.XB_IN], prm[P.P_OR] - p_p, prm, P.VALVE_IN),
            check_valve.region_of(x[S.XB_OUT], p_p - x[S.P_CYL], prm, P.VALVE_OUT))


@kernel
def rhs_jac(x, u, prm, f, jac, want_jac):
    """
    Fill ``f`` with dx/dt and, if ``want_jac``, ``jac`` with df/dx (in place).

    The valve regions are those of x (``valve_regions``), or, when u has the two extra
    entries U.REGION_IN and U.REGION_OUT, those: the integrator locks them over a step
    so that the right-hand side is smooth within it (check_valve).
    """
    i_f = x[S.I_F]            # A
    theta = x[S.THETA_M]      # rad
    omega = x[S.OMEGA_M]      # rad/s
    p_p = x[S.P_PUMP]         # Pa (gauge)
    xbi = x[S.XB_IN]          # m
    vbi = x[S.VB_IN]          # m/s
    xbo = x[S.XB_OUT]         # m
    vbo = x[S.VB_OUT]         # m/s
    p_c = x[S.P_CYL]          # Pa (gauge)
    x_r = x[S.X_RAM]          # m
    v_r = x[S.V_RAM]          # m/s
    on = u[U.MOTOR_ON]
    volt = u[U.VOLTAGE]       # V: the source's EMF, behind R_SRC (0 for the ideal source)
    r_src = prm[P.R_SRC]      # ohm
    phys = prm[P.PHYS_I] > 0.5
    p_or = prm[P.P_OR]
    if u.shape[0] > N_INPUTS:
        r_in = int(u[U.REGION_IN])
        r_out = int(u[U.REGION_OUT])
    else:
        r_in, r_out = valve_regions(x, prm)

    # Motor electrical, Eq. 3 (row 1), at the terminal voltage of the source.
    di, di_di, di_dom = motor.field_current_rate(i_f, omega, on, volt, r_src, prm)

    # Pump kinematics (Eq. 9) and chamber volume (Eq. 8, erratum 4).  On a bench with
    # the gear train disengaged (bench.py) the piston stands still: cam = 0.
    cam = 1.0 - prm[P.B_CAM_OFF]
    _, xpd, dxpd_dth, dxpd_dom, s, c, om_s = pump.piston(theta, omega, prm)
    xpd *= cam
    dxpd_dth *= cam
    dxpd_dom *= cam
    v_p, dvp_dth = pump.chamber_volume(c, s, prm)

    # Cam torque, Eqs. 10/18 (erratum 6), and load torque on the motor, Eq. 7, plus a
    # bench brake on the motor shaft (zero in the tool).
    ts, dts_dth, dts_dom, dts_dpp = pump.cam_torque(s, c, om_s, p_p, prm)
    ts *= cam
    dts_dth *= cam
    dts_dom *= cam
    dts_dpp *= cam
    tl, dtl_dts = gear.load_torque(ts, prm)
    tb, dtb_dom = motor.brake_torque(omega, prm)
    tl += tb

    # Motor mechanical, Eq. 4 (row 3, erratum 3).
    dom, dom_di, dom_dom, dom_dtl = motor.speed_rate(i_f, omega, tl, prm)

    # Check-valve areas (Eqs. 12, 14, erratum 8) and flows (Eqs. 19-20, erratum 2).
    a_in, da_in, apb_in, dapb_in = check_valve.geometry(xbi, prm, P.VALVE_IN, r_in)
    a_out, da_out, apb_out, dapb_out = check_valve.geometry(xbo, prm, P.VALVE_OUT, r_out)
    q_in, dqin_da, dqin_ddp = fluid.orifice(a_in, p_or - p_p, prm)
    q_out, dqout_da, dqout_ddp = fluid.orifice(a_out, p_p - p_c, prm)
    # A bench with the valves blocked (bench.py): no flow through either valve.
    open_v = 1.0 - prm[P.B_NO_VALVES]
    q_in *= open_v
    dqin_da *= open_v
    dqin_ddp *= open_v
    q_out *= open_v
    dqout_da *= open_v
    dqout_ddp *= open_v
    # Return valve (release trigger): an orifice from cylinder to reservoir.
    a_ret = cylinder.return_valve_area(u[U.RETURN], prm)
    q_ret = dqret_ddp = 0.0
    if a_ret != 0.0:    # closed (trigger held): no flow, and no square roots to take
        q_ret, _, dqret_ddp = fluid.orifice(a_ret, p_c - p_or, prm)
    # Relief valve (an addition to the paper's equations; its text has the valve): an
    # orifice from cylinder to reservoir whose area opens with p_c above its cracking
    # pressure.  Shut below it (the healthy crimp): no flow, nothing computed.
    a_rel, da_rel = cylinder.relief_valve_area(p_c, prm)
    q_rel = dqrel_ddp = 0.0
    if a_rel != 0.0:
        q_rel, dqrel_da, dqrel_ddp = fluid.orifice(a_rel, p_c - p_or, prm)
        dqrel_ddp += dqrel_da * da_rel

    # Pump pressure, Eq. 8 / row 4: p' = beta / V (Q_in - Q_out - Q_leak + A_p xdot_p),
    # with the leakage past the piston (an addition to the paper, pump.leakage).
    q_leak, dqleak_dpp = pump.leakage(p_p, prm)
    beta_p, dbeta_p = fluid.bulk_modulus(p_p, prm)
    ap = prm[P.A_P]
    n4 = q_in - q_out - q_leak + ap * xpd
    inv_vp = 1.0 / v_p
    k4 = beta_p * inv_vp
    dpp = k4 * n4

    # Ball valves, Eq. 13 (rows 6 and 8); a ball held on its seat or stop stands still.
    abi, dabi_dx, dabi_dv, dabi_ddp = check_valve.ball_acceleration(
        xbi, vbi, p_or - p_p, apb_in, dapb_in, prm, P.VALVE_IN, r_in)
    abo, dabo_dx, dabo_dv, dabo_ddp = check_valve.ball_acceleration(
        xbo, vbo, p_p - p_c, apb_out, dapb_out, prm, P.VALVE_OUT, r_out)
    free_in = 1.0 if r_in == check_valve.FREE else 0.0
    free_out = 1.0 if r_out == check_valve.FREE else 0.0

    # Cylinder pressure, Eq. 15 / row 9 (erratum 5: the swept volume enters as -A_r v).
    beta_c, dbeta_c = fluid.bulk_modulus(p_c, prm)
    v_c = cylinder.volume(x_r, prm)
    ar = prm[P.A_R]
    n9 = q_out - ar * v_r - q_ret - q_rel
    inv_vc = 1.0 / v_c
    k9 = beta_c * inv_vc
    dpc = k9 * n9

    # Ram, Eq. 16 (row 11) with the application force F_A(x_r).
    fa, dfa = load.application_force(x_r, prm)
    ar_acc, dar_dx, dar_dv, dar_dpc = cylinder.ram_acceleration(x_r, v_r, p_c, fa, dfa, prm)

    # Electrical energy at the tool (auxiliary): V_t i with the physical current i_f + i_d
    # and V_t = V - R_src i (pack.py), or, the paper's reading, V i with i from Eq. 5.
    if phys:
        cur, dcur_di = motor.pack_current(i_f, on, prm)
        v_t = volt - r_src * cur
        dcur_dtl = 0.0
    else:
        cur, dcur_dtl = motor.linear_current(tl, on, prm)
        dcur_di = 0.0
        v_t = volt

    f[S.I_F] = di
    f[S.THETA_M] = omega
    f[S.OMEGA_M] = dom
    f[S.P_PUMP] = dpp
    f[S.XB_IN] = vbi * free_in
    f[S.VB_IN] = abi
    f[S.XB_OUT] = vbo * free_out
    f[S.VB_OUT] = abo
    f[S.P_CYL] = dpc
    f[S.X_RAM] = v_r
    f[S.V_RAM] = ar_acc
    f[S.ENERGY] = v_t * cur
    if phys:
        f[S.CHARGE] = cur
        f[S.CHARGE_SQ] = cur * cur
    else:
        f[S.CHARGE] = 0.0
        f[S.CHARGE_SQ] = 0.0
    # Bench conditions (bench.py): a held speed, a held cylinder pressure, a clamped ram.
    fix_om = prm[P.B_FIX_OMEGA] > 0.5
    hold_pc = prm[P.B_HOLD_PC] > 0.5
    lock = prm[P.B_LOCK_RAM] > 0.5
    if fix_om:
        f[S.OMEGA_M] = 0.0
    if hold_pc:
        f[S.P_CYL] = 0.0
    if lock:
        f[S.X_RAM] = 0.0
        f[S.V_RAM] = 0.0
    if open_v == 0.0:
        f[S.XB_IN] = 0.0
        f[S.VB_IN] = 0.0
        f[S.XB_OUT] = 0.0
        f[S.VB_OUT] = 0.0

    if not want_jac:
        return
    jac[:, :] = 0.0
    # row 1
    jac[S.I_F, S.I_F] = di_di
    jac[S.I_F, S.OMEGA_M] = di_dom
    # row 2
    jac[S.THETA_M, S.OMEGA_M] = 1.0
    # row 3: through T_L(T_s(theta, omega, p_p))
    g = dom_dtl * dtl_dts
    jac[S.OMEGA_M, S.I_F] = dom_di
    jac[S.OMEGA_M, S.THETA_M] = g * dts_dth
    jac[S.OMEGA_M, S.OMEGA_M] = dom_dom + g * dts_dom + dom_dtl * dtb_dom
    jac[S.OMEGA_M, S.P_PUMP] = g * dts_dpp
    # row 4
    dn4_dpp = -dqin_ddp - dqout_ddp - dqleak_dpp
    jac[S.P_PUMP, S.THETA_M] = -dpp * inv_vp * dvp_dth + k4 * ap * dxpd_dth
    jac[S.P_PUMP, S.OMEGA_M] = k4 * ap * dxpd_dom
    jac[S.P_PUMP, S.P_PUMP] = dbeta_p * inv_vp * n4 + k4 * dn4_dpp
    jac[S.P_PUMP, S.XB_IN] = k4 * dqin_da * da_in
    jac[S.P_PUMP, S.XB_OUT] = -k4 * dqout_da * da_out
    jac[S.P_PUMP, S.P_CYL] = k4 * dqout_ddp
    # rows 5-6 (zero while the ball is held)
    jac[S.XB_IN, S.VB_IN] = free_in
    jac[S.VB_IN, S.XB_IN] = dabi_dx
    jac[S.VB_IN, S.VB_IN] = dabi_dv
    jac[S.VB_IN, S.P_PUMP] = -dabi_ddp
    # rows 7-8
    jac[S.XB_OUT, S.VB_OUT] = free_out
    jac[S.VB_OUT, S.XB_OUT] = dabo_dx
    jac[S.VB_OUT, S.VB_OUT] = dabo_dv
    jac[S.VB_OUT, S.P_PUMP] = dabo_ddp
    jac[S.VB_OUT, S.P_CYL] = -dabo_ddp
    # row 9
    jac[S.P_CYL, S.P_PUMP] = k9 * dqout_ddp
    jac[S.P_CYL, S.XB_OUT] = k9 * dqout_da * da_out
    dn9_dpc = -dqout_ddp - dqret_ddp - dqrel_ddp
    jac[S.P_CYL, S.P_CYL] = dbeta_c * inv_vc * n9 + k9 * dn9_dpc
    jac[S.P_CYL, S.X_RAM] = -dpc * inv_vc * ar
    jac[S.P_CYL, S.V_RAM] = -k9 * ar
    # rows 10-11
    jac[S.X_RAM, S.V_RAM] = 1.0
    jac[S.V_RAM, S.P_CYL] = dar_dpc
    jac[S.V_RAM, S.X_RAM] = dar_dx
    jac[S.V_RAM, S.V_RAM] = dar_dv
    # energy row
    ge = volt * dcur_dtl * dtl_dts
    jac[S.ENERGY, S.THETA_M] = ge * dts_dth
    jac[S.ENERGY, S.OMEGA_M] = ge * dts_dom + volt * dcur_dtl * dtb_dom
    jac[S.ENERGY, S.P_PUMP] = ge * dts_dpp
    if phys:
        jac[S.ENERGY, S.I_F] = (volt - 2.0 * r_src * cur) * dcur_di
        jac[S.CHARGE, S.I_F] = dcur_di
        jac[S.CHARGE_SQ, S.I_F] = 2.0 * cur * dcur_di
    if fix_om:
        jac[S.OMEGA_M, :] = 0.0
    if hold_pc:
        jac[S.P_CYL, :] = 0.0
    if lock:
        jac[S.X_RAM, :] = 0.0
        jac[S.V_RAM, :] = 0.0
    if open_v == 0.0:
        jac[S.XB_IN:S.VB_OUT + 1, :] = 0.0


@kernel
def outputs_into(x, u, prm, y):
    """Fill the derived outputs ``y`` (see states.Y) for state x and input u."""
    theta = x[S.THETA_M]
    omega = x[S.OMEGA_M]
    p_p = x[S.P_PUMP]
    p_c = x[S.P_CYL]
    on = u[U.MOTOR_ON]
    p_or = prm[P.P_OR]
    cam = 1.0 - prm[P.B_CAM_OFF]
    x_p, xpd, _, _, s, c, om_s = pump.piston(theta, omega, prm)
    xpd *= cam
    ts, _, _, _ = pump.cam_torque(s, c, om_s, p_p, prm)
    ts *= cam
    tl, _ = gear.load_torque(ts, prm)
    tl += motor.brake_torque(omega, prm)[0]
    volt = u[U.VOLTAGE]
    if prm[P.PHYS_I] > 0.5:
        cur, _ = motor.pack_current(x[S.I_F], on, prm)
        v_t = volt - prm[P.R_SRC] * cur
        no_load = v_t * prm[P.I_DRIVE] if on > 0.5 else 0.0
    else:
        cur, _ = motor.linear_current(tl, on, prm)
        v_t = volt
        no_load = volt * prm[P.I_O] if on > 0.5 else 0.0
    r_in, r_out = valve_regions(x, prm)
    a_in, _, _, _ = check_valve.geometry(x[S.XB_IN], prm, P.VALVE_IN, r_in)
    a_out, _, _, _ = check_valve.geometry(x[S.XB_OUT], prm, P.VALVE_OUT, r_out)
    open_v = 1.0 - prm[P.B_NO_VALVES]
    q_in = fluid.orifice(a_in, p_or - p_p, prm)[0] * open_v
    q_out = fluid.orifice(a_out, p_p - p_c, prm)[0] * open_v
    q_ret, _, _ = fluid.orifice(cylinder.return_valve_area(u[U.RETURN], prm), p_c - p_or,
                                prm)
    q_rel, _, _ = fluid.orifice(cylinder.relief_valve_area(p_c, prm)[0], p_c - p_or, prm)
    fa, _ = load.application_force(x[S.X_RAM], prm)
    beta_p, _ = fluid.bulk_modulus(p_p, prm)
    beta_c, _ = fluid.bulk_modulus(p_c, prm)
    v_r = x[S.V_RAM]
    y[Y.CURRENT] = cur
    y[Y.POWER] = v_t * cur
    y[Y.RAM_FORCE] = fa
    y[Y.MOTOR_TORQUE] = prm[P.K_T] * x[S.I_F]
    y[Y.LOAD_TORQUE] = tl
    y[Y.CAM_TORQUE] = ts
    y[Y.Q_INLET] = q_in
    y[Y.Q_OUTLET] = q_out
    y[Y.Q_RETURN] = q_ret
    y[Y.PISTON_POS] = x_p
    y[Y.BETA_PUMP] = beta_p
    y[Y.BETA_CYL] = beta_c
    y[Y.P_GEAR_LOSS] = gear.gear_loss_power(ts, omega, prm)
    y[Y.P_PISTON_LOSS] = pump.piston_loss_power(xpd, prm)
    y[Y.P_RAM_LOSS] = prm[P.C_R] * v_r * v_r
    y[Y.P_LOAD] = fa * v_r
    y[Y.P_SHAFT] = tl * omega
    y[Y.P_MOTOR_LOSS] = prm[P.C_M] * omega * omega
    y[Y.P_SEAL_LOSS] = pump.seal_loss_power(xpd, p_p, prm)
    q_leak, _ = pump.leakage(p_p, prm)
    y[Y.P_LEAK_LOSS] = q_leak * (p_p - p_or)
    y[Y.Q_LEAK] = q_leak
    # Energy budget: the pump continuity (row 4) times p_p, the cylinder's (row 9) times
    # p_c and the ram's Eq. 16 times v_r split the piston's hydraulic power into these.
    ap = prm[P.A_P]
    y[Y.P_THROTTLE] = (q_in * (p_or - p_p) + q_out * (p_p - p_c)
                       + (q_ret + q_rel) * (p_c - p_or))
    y[Y.P_COMP_PUMP] = p_p * (q_in - q_out - q_leak + ap * xpd)
    y[Y.P_COMP_CYL] = p_c * (q_out - prm[P.A_R] * v_r - q_ret - q_rel)
    om_s2 = om_s * om_s
    y[Y.P_PISTON_INERTIA] = prm[P.M_P] * prm[P.ECC] * om_s2 * c * xpd
    y[Y.P_SLIP] = p_p * (ap - pump.torque_area(prm)) * xpd
    y[Y.P_STOP] = cylinder.stop_force(x[S.X_RAM], v_r, prm) * v_r
    y[Y.P_RESERVOIR] = p_or * (q_leak + q_ret + q_rel - q_in)
    y[Y.P_NO_LOAD] = no_load
    y[Y.TERMINAL_V] = v_t
    y[Y.Q_RELIEF] = q_rel


def rhs(t, x, u, p):
    """
    Evaluate Eq. 17: dx/dt for state x, input u and packed parameters p.

    Parameters
    ----------
    t : float
        Time [s]; unused (the model is autonomous for fixed inputs), kept for the
        ``rhs(t, x, u, p)`` convention.
    x : array_like, shape (14,)
        State (see ``states.S``).
    u : array_like, shape (3,) or (5,)
        Input (see ``states.U``); with five entries the last two are the valve regions
        to hold (U.REGION_IN, U.REGION_OUT), else the regions of x apply.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters from ``params.pack``.

    Returns
    -------
    ndarray, shape (14,)
        Time derivative of the state.

    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    if x.shape != (N_STATES,):
        raise ValueError('state must have shape (%d,), got %s' % (N_STATES, x.shape))
    if u.shape not in ((N_INPUTS,), (N_INPUTS + 2,)):
        raise ValueError('input must have shape (%d,) or (%d,), got %s'
                         % (N_INPUTS, N_INPUTS + 2, u.shape))
    f = np.empty(N_STATES)
    jac = np.empty((N_STATES, N_STATES))
    rhs_jac(x, u, p, f, jac, False)
    return f


def jacobian(t, x, u, p):
    """Analytic Jacobian d(dx/dt)/dx, shape (14, 14); arguments as for ``rhs``."""
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    f = np.empty(N_STATES)
    jac = np.empty((N_STATES, N_STATES))
    rhs_jac(x, u, p, f, jac, True)
    return jac
