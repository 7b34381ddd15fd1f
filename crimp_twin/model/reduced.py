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
Reduced-order model of a crimp: the pump averaged over each revolution.

The full model (rhs.py, Eq. 17) resolves every pump stroke: the cam angle, the pump
chamber pressure, both check-valve balls and the oil column under the ram, several
hundred thousand integrator steps per crimp.  Here the fast motions are averaged out:

* **motor** (Eqs. 3-4): the field current is quasi-static, i_f = (V - K_b omega) / R_f
  (L_f / R_f = 0.3 ms against a mechanical time constant of about 50 ms), and
  I_m omega' = K_T i_f - c_m omega - <T_L>, with <T_L> the load torque averaged over one
  cam revolution;
* **pump**: over one revolution at cam speed omega_s and cylinder pressure p_c the chamber
  follows four phases of its kinematics (Eqs. 8-9): compression of the oil in the chamber
  from the suction to the delivery pressure, by the Eq. 11 bulk modulus
  (d ln V = -dp / beta); delivery at p_c plus the outlet valve's cracking pressure;
  re-expansion of the dead volume; suction at the reservoir pressure less the inlet
  valve's cracking pressure.  That pressure profile p(theta_s) feeds the full model's own
  kernels: the cam torque of Eq. 10 (piston inertia, viscous c_p, seal friction Coulomb
  plus pressure-proportional), the gear train of Eq. 7 (its efficiency on |T_s|), the
  Eq. 5 battery current with its positive part (no regeneration), and the leakage past
  the piston and the valve seats.  The mean delivered flow is the compressed chamber
  volume V_max exp(-(I(p_d) - I(p_s))) less the dead volume, per revolution, less the
  leakage while the chamber is pressurised.  Nothing here is fitted to a crimp result;
  the averages are tabulated once per design on a (p_c, omega_s) grid;
* **ram** (Eqs. 15-16): quasi-static.  The oil column under the ram is a 1-2 kHz spring
  that the full model resolves and that averages out over a pump stroke; here the ram
  force balance p_c A_r = k_r (x + x_ro) + F_A(x) + F_stops(x) + c_r v sets the cylinder
  pressure from the ram position, and the cylinder's continuity (Eq. 15) gives the ram
  velocity v = <Q> / (A_r + V_c / beta dp_c/dx).  So the states are the motor speed, the
  ram position and the energy (with the loss quadratures); cylinder pressure and ram
  velocity are functions of them.

The electronics are the full model's: the sensor reads p_c at each sample (quantised,
``electronics.sensor_reading``) and the first reading at the set point cuts the motor off.
The integration is classical Runge-Kutta, 10 ms steps, with the sensor sampled on the cubic
Hermite interpolant of each step.

Validity (docs/reduced.md): the averaging needs many pump revolutions per motor time
constant and a chamber that fills and empties each revolution.  It fails at low gear
ratios (Table 2 simulation 1, R_GT = 0.5: the cam turns at 4000 rad/s, the valves cannot
follow and the piston inertia dominates) and when the pump stalls (no cutoff).
"""

import dataclasses
import math
import time

import numpy as np

from . import check_valve, cylinder, electronics, fluid, gear, load, motor, pump
from ._jit import kernel
from .crimp import CrimpSummary
from .params import pack, ToolParams
from .simulate import check_horizon, contact_rest
from .smooth import contact
from .states import P, V

N_THETA = 64        # cam angles per revolution in the averages
N_PRESSURE = 40     # cylinder pressures of the table, quadratic spacing from 0
N_HARMONICS = 6    # harmonics of the load torque in the motor speed ripple
N_SPEED = 12        # cam speeds of the table, uniform from 0
SAMPLES_PER_STEP = 10  # sensor samples per Runge-Kutta step (10 ms against tau_m ~ 50 ms)
# The validity of the averages (``Validity``; docs/reduced.md, "Where it stops being
# valid"), each limit held against the full model on random designs inside the parameter
# bounds (scripts/reduced_validity.py):
# above this mean cam speed the check-valve balls lag the piston: the full model then
# delivers less per revolution than the averages, and the reduced crimp time is short;
MAX_CAM_SPEED_RAD_S = 300.0
# the averages take the motor speed ripple as linear about the mean speed; at the cutoff
# pressure the lowest speed of that ripple must stay above this fraction of the mean
# (at or below zero the motor stalls on the peak torque of every stroke, and the time
# it then spends there is no longer a small correction);
MIN_SPEED_DIP = 0.0
# the chamber must fill on each suction stroke: the peak suction flow A_p e omega_s at
# the no-load cam speed must pass the inlet ball at its stop (the full model's seat
# geometry, Eq. 2) with at most the pressure the reservoir has to push it (reservoir
# absolute pressure less the oil's floor and the inlet's cracking pressure); above it
# the chamber fills partly and the full model delivers less than the averages.
MAX_SUCTION_RATIO = 1.0
N_INT = 600         # pressure grid of the compression integral I(p) = int dp / beta

# columns of the per-revolution table
T_FLOW = 0      # <Q> delivered into the cylinder [m^3/s]
T_LOAD = 1      # <T_L> load torque on the motor [N m]
T_CURRENT = 2   # <i> battery current, Eq. 5 with its positive part [A]
T_GEAR = 3      # gear-train loss power [W]
T_PISTON = 4    # viscous piston damping power [W]
T_SEAL = 5      # seal friction power [W]
T_LEAK = 6      # leakage power past the piston [W]
N_TABLE = 7

# accumulated quantities (the integrated state after motor speed and ram position)
Q_ENERGY = 0
Q_GEAR = 1
Q_PISTON = 2
Q_SEAL = 3
Q_LEAK = 4
Q_RAM = 5
Q_MOTOR = 6
Q_APP = 7
Q_SHAFT = 8
Q_TORQUE = 9    # integral of <T_L> dt (for the mean motor torque)
Q_SPEED = 10    # integral of omega dt
Q_IF = 11       # integral of the quasi-static field current i_f dt [A s]
Q_IF_SQ = 12    # integral of i_f^2 dt [A^2 s]
N_QUAD = 13

# result vector of the kernel
R_COMPLETED = 0
R_CUT_T = 1
R_CUT_PC = 2
R_PEAK_PC = 3
R_PEAK_PP = 4
R_X = 5
R_FORCE = 6
R_TRANS_T = 7
R_STEPS = 8
R_T_END = 9
R_OMEGA = 10    # motor speed at the end [rad/s]
N_RESULT = 11


@kernel
def cracking_pressure(prm, b):
    """Pressure difference that lifts a seated ball off its spring preload [Pa]."""
    return prm[b + V.K_CV] * prm[b + V.X_CV] / prm[b + V.APB_SEAT]


@kernel
def compression_table(prm, p_lo, p_hi, pg, ig):
    """
    Tabulate the compression integral I(p) = int_{p_lo}^{p} dp / beta(p).

    Fills ``pg`` with pressures from p_lo to p_hi (cubic spacing) and ``ig`` with I at
    them, beta the Eq. 11 bulk modulus (Simpson's rule on each interval).
    """
    n = pg.shape[0]
    for k in range(n):
        r = k / (n - 1.0)
        pg[k] = p_lo + (p_hi - p_lo) * r * r * r
    ig[0] = 0.0
    for k in range(1, n):
        a = pg[k - 1]
        b = pg[k]
        m = 0.5 * (a + b)
        fa = 1.0 / fluid.bulk_modulus(a, prm)[0]
        fm = 1.0 / fluid.bulk_modulus(m, prm)[0]
        fb = 1.0 / fluid.bulk_modulus(b, prm)[0]
        ig[k] = ig[k - 1] + (b - a) * (fa + 4.0 * fm + fb) / 6.0


@kernel
def _interp(xs, ys, x):
    """Piecewise-linear y(x) on increasing xs (clamped at the ends)."""
    n = xs.shape[0]
    if x <= xs[0]:
        return ys[0]
    if x >= xs[n - 1]:
        return ys[n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xs[mid] <= x:
            lo = mid
        else:
            hi = mid
    w = (x - xs[lo]) / (xs[hi] - xs[lo])
    return ys[lo] + w * (ys[hi] - ys[lo])


@kernel
def pressure_profile(p_c, prm, pg, ig, prof):
    """
    Pump chamber pressure over one cam revolution at cylinder pressure p_c [Pa].

    Fills ``prof`` at the N_THETA cam angles (k + 1/2) 2 pi / N_THETA, theta_s = 0 at the
    largest chamber volume (Eq. 8, erratum 4), and returns (p_s, p_d, compression of
    the chamber volume V_max exp(-(I(p_d) - I(p_s)))).
    """
    e = prm[P.ECC]
    ap = prm[P.A_P]
    v0 = prm[P.V_PO]
    vmax = v0 + 2.0 * ap * e
    p_s = prm[P.P_OR] - cracking_pressure(prm, P.VALVE_IN)
    p_d = p_c + cracking_pressure(prm, P.VALVE_OUT)
    i_s = _interp(pg, ig, p_s)
    i_d = _interp(pg, ig, p_d)
    dth = 2.0 * math.pi / N_THETA
    for k in range(N_THETA):
        th = (k + 0.5) * dth
        vol = v0 + ap * e * (1.0 + math.cos(th))
        if th < math.pi:                          # compression, then delivery
            target = i_s + math.log(vmax / vol)
            prof[k] = p_d if target >= i_d else _interp(ig, pg, target)
        else:                                     # re-expansion, then suction
            target = i_d - math.log(vol / v0)
            prof[k] = p_s if target <= i_s else _interp(ig, pg, target)
    return p_s, p_d, vmax * math.exp(-(i_d - i_s))


@kernel
def load_torques(omega_s, prm, prof, ts, tl):
    """
    Fill the cam torque ``ts`` (Eq. 10) and the motor load torque ``tl`` (Eq. 7) [N m].

    At the N_THETA cam angles of ``prof`` (the chamber pressure, ``pressure_profile``),
    mean cam speed ``omega_s`` [rad/s]; returns the mean of ``tl`` over the angles.
    """
    n = N_THETA
    dth = 2.0 * math.pi / n
    mean_tl = 0.0
    for k in range(n):
        th = (k + 0.5) * dth
        ts[k] = pump.cam_torque(math.sin(th), math.cos(th), omega_s, prof[k], prm)[0]
        tl[k] = gear.load_torque(ts[k], prm)[0]                     # Eq. 7
        mean_tl += tl[k] / n
    return mean_tl


@kernel
def speed_ripple(tl, mean_tl, omega_s, prm, trig, dw):
    """
    Add the motor speed ripple [rad/s] at the N_THETA cam angles to ``dw``.

    The steady response of the motor with a quasi-static field current (Eqs. 3-4:
    I_m dw/dt + D w = -dT_L, D = K_T K_b / R_f + c_m) to the first N_HARMONICS harmonics
    of the load torque ``tl`` [N m] about its mean ``mean_tl``, at mean cam speed
    ``omega_s`` [rad/s].  ``trig`` as in ``revolution``.
    """
    n = N_THETA
    damp = prm[P.K_T] * prm[P.K_B] / prm[P.R_F] + prm[P.C_M]
    for h in range(1, N_HARMONICS + 1):
        a = 0.0
        b = 0.0
        for k in range(n):
            a += (tl[k] - mean_tl) * trig[2 * h, k]
            b += (tl[k] - mean_tl) * trig[2 * h + 1, k]
        a *= 2.0 / n
        b *= 2.0 / n
        # harmonic T = a cos + b sin at angular frequency h omega_s in time
        x = prm[P.I_M] * h * omega_s
        den = damp * damp + x * x
        # steady response of I_m w' + D w = -(a cos + b sin)(h omega_s t)
        ca = -(damp * a - x * b) / den
        cb = -(damp * b + x * a) / den
        for k in range(n):
            dw[k] += ca * trig[2 * h, k] + cb * trig[2 * h + 1, k]


@kernel
def revolution(p_c, omega_s, prm, prof, v_comp, trig, out):
    """
    Average the pump over one cam revolution; fill ``out`` (columns T_*).

    At cylinder pressure p_c [Pa] and mean cam speed omega_s [rad/s] (revolutions per
    second times 2 pi), the chamber pressure following ``prof`` (``pressure_profile``).

    The averages are over time, not cam angle: the load torque ripple makes the motor
    slow down while the piston delivers and speed up while it sucks, so more time is
    spent at high torque.  The speed ripple is the motor's linear response to the ripple
    of T_L (Eqs. 3-4 with a quasi-static field current: I_m dw/dt + D w = -dT_L,
    D = K_T K_b / R_f + c_m), over the first N_HARMONICS harmonics of the revolution.
    ``trig`` holds cos(h theta_k) in row 2 h and sin(h theta_k) in row 2 h + 1.
    """
    e = prm[P.ECC]
    r = prm[P.R_GT]
    p_or = prm[P.P_OR]
    n = N_THETA
    dth = 2.0 * math.pi / n
    tl = np.empty(n)
    ts = np.empty(n)
    mean_tl = load_torques(omega_s, prm, prof, ts, tl)
    # time weights dt/dtheta of each cam angle, from the motor speed ripple
    wt = np.ones(n)
    om_m = omega_s * r
    if om_m > 0.0:
        dw = np.zeros(n)
        speed_ripple(tl, mean_tl, omega_s, prm, trig, dw)
        tot = 0.0
        for k in range(n):
            wt[k] = 1.0 / max(om_m + dw[k], 0.5 * om_m)
            tot += wt[k]
        for k in range(n):
            wt[k] *= n / tot
    for j in range(N_TABLE):
        out[j] = 0.0
    leak_vol = 0.0      # leakage while the chamber is pressurised (theta_s in (0, pi))
    seat_back = 0.0     # flow back through the seated outlet valve
    a_in = prm[P.VALVE_IN + V.A_LEAK]
    a_out = prm[P.VALVE_OUT + V.A_LEAK]
    for k in range(n):
        th = (k + 0.5) * dth
        s = math.sin(th)
        p = prof[k]
        w = wt[k]
        xpd = e * omega_s * s
        q_leak = pump.leakage(p, prm)[0]
        out[T_LOAD] += w * tl[k]
        out[T_CURRENT] += w * motor.linear_current(tl[k], 1.0, prm)[0]   # Eq. 5, pos. part
        out[T_GEAR] += w * gear.gear_loss_power(ts[k], om_m, prm)
        out[T_PISTON] += w * pump.piston_loss_power(xpd, prm)
        out[T_SEAL] += w * pump.seal_loss_power(xpd, p, prm)
        out[T_LEAK] += w * q_leak * (p - p_or)
        if th < math.pi:
            # out of the pressurised chamber: past the piston and the inlet seat
            leak_vol += w * (q_leak + fluid.orifice(a_in, p - p_or, prm)[0]) * dth
        if p < p_c:
            seat_back += w * fluid.orifice(a_out, p - p_c, prm)[0]
    for j in range(N_TABLE):
        out[j] /= n
    # delivered volume per revolution: the chamber compressed from V_max, less V_po
    v_del = v_comp - prm[P.V_PO]
    q = max(v_del * omega_s / (2.0 * math.pi) - leak_vol / (2.0 * math.pi), 0.0)
    out[T_FLOW] = q + seat_back / n


@kernel
def harmonics():
    """Return cos(h theta_k) in row 2 h and sin(h theta_k) in row 2 h + 1 (h to N_HARMONICS)."""
    trig = np.empty((2 * N_HARMONICS + 2, N_THETA))
    for h in range(N_HARMONICS + 1):
        for k in range(N_THETA):
            th = (k + 0.5) * 2.0 * math.pi / N_THETA
            trig[2 * h, k] = math.cos(h * th)
            trig[2 * h + 1, k] = math.sin(h * th)
    return trig


@kernel
def build_table(prm, p_hi, w_hi, pg, ig, table):
    """Tabulate ``revolution`` on the (p_c, omega_s) grid; table shape (NP, NW, N_TABLE)."""
    npr = table.shape[0]
    nw = table.shape[1]
    prof = np.empty(N_THETA)
    trig = harmonics()
    for i in range(npr):
        rp = i / (npr - 1.0)
        p_c = p_hi * rp * rp
        _, _, v_comp = pressure_profile(p_c, prm, pg, ig, prof)
        for j in range(nw):
            revolution(p_c, w_hi * j / (nw - 1.0), prm, prof, v_comp, trig, table[i, j])


@kernel
def lookup(table, p_hi, w_hi, p_c, omega_s, out, ncol):
    """Bilinear interpolation of the first ``ncol`` table columns at (p_c, omega_s)."""
    npr = table.shape[0]
    nw = table.shape[1]
    fp = math.sqrt(min(max(p_c, 0.0), p_hi) / p_hi) * (npr - 1.0)
    fw = min(max(omega_s, 0.0), w_hi) / w_hi * (nw - 1.0)
    i = min(int(fp), npr - 2)
    j = min(int(fw), nw - 2)
    a = fp - i
    b = fw - j
    w00 = (1.0 - a) * (1.0 - b)
    w10 = a * (1.0 - b)
    w01 = (1.0 - a) * b
    w11 = a * b
    for c in range(ncol):
        out[c] = (w00 * table[i, j, c] + w10 * table[i + 1, j, c]
                  + w01 * table[i, j + 1, c] + w11 * table[i + 1, j + 1, c])


@kernel
def ram_balance(x_r, prm):
    """
    Return the static force on the ram at x_r, its slope and the load: (G, dG/dx, F_A).

    Spring, application load and end stops: Eq. 16 without inertia and damping.
    """
    ks = prm[P.K_STOP]
    ds = prm[P.D_STOP]
    f_rear, dfr, _ = contact(-x_r, 0.0, ks, 0.0, ds)
    f_front, dff, _ = contact(x_r - prm[P.STROKE], 0.0, ks, 0.0, ds)
    fa, dfa = load.application_force(x_r, prm)
    kr = prm[P.K_R]
    g = kr * (x_r + prm[P.X_RO]) + fa - f_rear + f_front
    return g, kr + dfa + dfr + dff, fa


@kernel
def derivatives(y, volt, prm, table, p_hi, w_hi, avg, dy):
    """
    Evaluate the reduced model's right-hand side, motor on, into ``dy``.

    y = (omega_m, x_r, quadratures...).
    ``avg`` is scratch for the table columns.  Returns (p_c, v_r).
    """
    omega = y[0]
    x_r = y[1]
    om_s = omega / prm[P.R_GT]
    g, dg, fa = ram_balance(x_r, prm)
    ar = prm[P.A_R]
    # cylinder pressure from the ram balance; a second pass adds the ram damping c_r v
    p_c = g / ar
    v = 0.0
    for _ in range(2):
        lookup(table, p_hi, w_hi, p_c, om_s, avg, 1)
        beta = fluid.bulk_modulus(p_c, prm)[0]
        v = avg[T_FLOW] / (ar + cylinder.volume(x_r, prm) / beta * dg / ar)    # Eq. 15
        p_c = (g + prm[P.C_R] * v) / ar
    lookup(table, p_hi, w_hi, p_c, om_s, avg, N_TABLE)
    tl = avg[T_LOAD]
    i_f = (volt - prm[P.K_B] * omega) / prm[P.R_F]                # Eq. 3, quasi-static
    dy[0] = motor.speed_rate(i_f, omega, tl, prm)[0]              # Eq. 4
    dy[1] = v
    q0 = 2
    dy[q0 + Q_ENERGY] = volt * avg[T_CURRENT]
    dy[q0 + Q_GEAR] = avg[T_GEAR]
    dy[q0 + Q_PISTON] = avg[T_PISTON]
    dy[q0 + Q_SEAL] = avg[T_SEAL]
    dy[q0 + Q_LEAK] = avg[T_LEAK]
    dy[q0 + Q_RAM] = prm[P.C_R] * v * v
    dy[q0 + Q_MOTOR] = prm[P.C_M] * omega * omega
    dy[q0 + Q_APP] = fa * v
    dy[q0 + Q_SHAFT] = tl * omega
    dy[q0 + Q_TORQUE] = tl
    dy[q0 + Q_SPEED] = omega
    dy[q0 + Q_IF] = i_f
    dy[q0 + Q_IF_SQ] = i_f * i_f
    return p_c, v


@kernel
def _hermite(y0, f0, y1, f1, h, w):
    """Cubic Hermite interpolation at fraction w of a step of length h."""
    w2 = w * w
    w3 = w2 * w
    return ((2.0 * w3 - 3.0 * w2 + 1.0) * y0 + (w3 - 2.0 * w2 + w) * h * f0
            + (-2.0 * w3 + 3.0 * w2) * y1 + (w3 - w2) * h * f1)


@kernel
def crimp(prm, table, p_hi, w_hi, volt, x0, t_limit, res, quad):
    """
    Integrate a whole crimp, trigger held from t = 0, to the cutoff or ``t_limit``.

    Classical RK4, SAMPLES_PER_STEP sensor samples per step; between the step ends the
    state is the cubic Hermite interpolant (it uses the derivatives RK4 computes anyway),
    and at every sample the sensor reads p_c of the interpolated ram position.  The first
    reading at the set point ends the crimp: the motor is on until then and off after,
    when no battery current flows, so the energy and the losses are taken there.
    Fills ``res`` (R_*) and ``quad``.
    """
    n = 2 + N_QUAD
    y = np.zeros(n)
    y[1] = x0
    k1 = np.zeros(n)
    k2 = np.zeros(n)
    k3 = np.zeros(n)
    k4 = np.zeros(n)
    tmp = np.zeros(n)
    y_new = np.zeros(n)
    f_new = np.zeros(n)
    avg = np.zeros(N_TABLE)
    ts = prm[P.T_SAMPLE]
    m_s = SAMPLES_PER_STEP
    dt = m_s * ts
    n_max = int(math.ceil(t_limit / ts - 1e-9))
    p_trans = 0.05 * prm[P.P_CUT]
    ar = prm[P.A_R]
    res[R_COMPLETED] = 0.0
    res[R_TRANS_T] = math.nan
    res[R_PEAK_PC] = 0.0
    p_c, _ = derivatives(y, volt, prm, table, p_hi, w_hi, avg, k1)
    steps = 0
    k_done = 0
    cut = -1
    w_cut = 0.0
    while k_done < n_max and cut < 0:
        for m in range(n):
            tmp[m] = y[m] + 0.5 * dt * k1[m]
        derivatives(tmp, volt, prm, table, p_hi, w_hi, avg, k2)
        for m in range(n):
            tmp[m] = y[m] + 0.5 * dt * k2[m]
        derivatives(tmp, volt, prm, table, p_hi, w_hi, avg, k3)
        for m in range(n):
            tmp[m] = y[m] + dt * k3[m]
        derivatives(tmp, volt, prm, table, p_hi, w_hi, avg, k4)
        for m in range(n):
            y_new[m] = y[m] + dt * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m]) / 6.0
        derivatives(y_new, volt, prm, table, p_hi, w_hi, avg, f_new)
        steps += 1
        # the sensor samples inside this step
        for q in range(1, m_s + 1):
            k = k_done + q
            if k > n_max:
                break
            w = q / m_s
            x_r = _hermite(y[1], k1[1], y_new[1], f_new[1], dt, w)
            v_r = ((6.0 * w * w - 6.0 * w) * (y[1] - y_new[1]) / dt
                   + (3.0 * w * w - 4.0 * w + 1.0) * k1[1] + (3.0 * w * w - 2.0 * w) * f_new[1])
            p_c = (ram_balance(x_r, prm)[0] + prm[P.C_R] * v_r) / ar
            res[R_PEAK_PC] = max(res[R_PEAK_PC], p_c)
            if p_c >= p_trans and math.isnan(res[R_TRANS_T]):
                res[R_TRANS_T] = k * ts
            if electronics.sensor_reading(p_c, k, prm) >= prm[P.P_CUT]:
                cut = k
                w_cut = w
                res[R_CUT_PC] = p_c
                break
        if cut >= 0:
            for m in range(n):
                tmp[m] = _hermite(y[m], k1[m], y_new[m], f_new[m], dt, w_cut)
            res[R_COMPLETED] = 1.0
            k_done = cut
        else:
            k_done += m_s
            for m in range(n):
                tmp[m] = y_new[m]
            res[R_CUT_PC] = p_c
        for m in range(n):
            y[m] = y_new[m]
            k1[m] = f_new[m]
    k_done = min(k_done, n_max)
    res[R_CUT_T] = k_done * ts
    res[R_X] = tmp[1]
    res[R_FORCE] = ram_balance(tmp[1], prm)[2]
    res[R_STEPS] = steps
    res[R_T_END] = k_done * ts
    res[R_OMEGA] = tmp[0]
    for m in range(N_QUAD):
        quad[m] = tmp[2 + m]


def tables(tool: ToolParams, prm):
    """Return (p_hi, w_hi, pg, ig, table) of the per-revolution averages of ``tool``."""
    p_hi = 1.05 * tool.electronics.sensor_range_pa
    # the fastest the cam can turn: the motor unloaded at the highest battery voltage
    w_hi = 1.05 * tool.battery.max_voltage_v / tool.motor.back_emf_v_s_per_rad / tool.gear.ratio
    pg = np.empty(N_INT)
    ig = np.empty(N_INT)
    p_lo = prm[P.P_OR] - 2.0 * cracking_pressure(prm, int(P.VALVE_IN)) - 1.0
    compression_table(prm, p_lo, 1.1 * p_hi, pg, ig)
    table = np.empty((N_PRESSURE, N_SPEED, N_TABLE))
    build_table(prm, p_hi, w_hi, pg, ig, table)
    return p_hi, w_hi, pg, ig, table


@kernel
def steady_motor_speed(table, p_hi, w_hi, p_c, volt, prm):
    """
    Motor speed [rad/s] at which the motor holds cylinder pressure p_c [Pa] at ``volt``.

    The root of K_T (V - K_b omega) / R_f - c_m omega = <T_L>(p_c, omega / R_GT) (Eqs. 3-4,
    the averaged load torque of the table) by bisection; 0 where the mean load torque
    at rest already exceeds the stall torque K_T V / R_f.
    """
    avg = np.zeros(N_TABLE)
    lo = 0.0
    hi = volt / prm[P.K_B]
    for it in range(61):
        om = lo if it == 0 else 0.5 * (lo + hi)
        lookup(table, p_hi, w_hi, p_c, om / prm[P.R_GT], avg, 2)
        f = (prm[P.K_T] * (volt - prm[P.K_B] * om) / prm[P.R_F] - prm[P.C_M] * om
             - avg[T_LOAD])
        if it == 0:
            if f <= 0.0:
                return 0.0
        elif f > 0.0:
            lo = om
        else:
            hi = om
    return lo


@dataclasses.dataclass(frozen=True)
class Validity:
    """
    Where a design stands against the reduced model's limits (docs/reduced.md).

    ``speed_dip``: the lowest motor speed over the mean in the linear speed ripple at
    the cutoff pressure (1: no ripple; at or below 0 the motor stalls each stroke; -1
    where the mean load torque there exceeds the stall torque).  ``peak_torque_ratio``:
    the peak load torque of that revolution (Eq. 7 of the Eq. 10 cam torque) over the
    stall torque K_T V / R_f; ``eq22_torque_ratio``: the same with the peak torque of
    Eq. 22 over the gear efficiency (for the reader: the limit is ``speed_dip``).
    ``suction_ratio``: the pressure the peak suction flow at the no-load cam speed needs
    through the open inlet seat over the pressure available.  ``mean_cam_speed_rad_s``:
    of the reduced crimp (nan before it ran).  ``reasons``: one clause per limit broken.
    """

    speed_dip: float
    peak_torque_ratio: float
    eq22_torque_ratio: float
    suction_ratio: float
    cutoff_cam_speed_rad_s: float
    no_load_cam_speed_rad_s: float
    mean_cam_speed_rad_s: float
    reasons: tuple

    @property
    def valid(self):
        return not self.reasons

    @property
    def reason(self):
        """Return the broken limits in one line ('' when valid)."""
        return '; '.join(self.reasons)

    def as_dict(self):
        d = dataclasses.asdict(self)
        d['reasons'] = list(self.reasons)
        d['valid'] = self.valid
        return d


def validity(tool: ToolParams, prm, tabs, volt, mean_cam_speed_rad_s=math.nan):
    """
    Return the ``Validity`` of the reduced model for one design at ``volt`` [V].

    ``prm`` is the packed design (with the reading's slip, if any), ``tabs`` its
    ``tables``; ``mean_cam_speed_rad_s`` that of its reduced crimp, if it ran.
    """
    p_hi, w_hi, pg, ig, table = tabs
    p_cut = prm[P.P_CUT]
    ratio = prm[P.R_GT]
    stall = prm[P.K_T] * volt / prm[P.R_F]
    om_cut = steady_motor_speed(table, p_hi, w_hi, p_cut, volt, prm)
    om_0 = steady_motor_speed(table, p_hi, w_hi, 0.0, volt, prm)
    prof = np.empty(N_THETA)
    pressure_profile(p_cut, prm, pg, ig, prof)
    ts = np.empty(N_THETA)
    tl = np.empty(N_THETA)
    mean_tl = load_torques(om_cut / ratio, prm, prof, ts, tl)
    if om_cut > 0.0:
        dw = np.zeros(N_THETA)
        speed_ripple(tl, mean_tl, om_cut / ratio, prm, harmonics(), dw)
        dip = float((om_cut + dw.min()) / om_cut)
    else:
        dip = -1.0
    eq22 = (prm[P.A_P] * p_cut * prm[P.ECC] / ratio) / tool.gear.efficiency
    # the peak suction flow A_p e omega_s through the inlet at its stop (Eq. 2)
    a_in = check_valve.geometry(0.0, prm, int(P.VALVE_IN), check_valve.AT_STOP)[0]
    q = prm[P.A_P] * prm[P.ECC] * om_0 / ratio
    need = 0.5 * prm[P.RHO] * (q / (prm[P.C_D] * a_in)) ** 2
    avail = (prm[P.P_OR] + prm[P.P_ATM] - prm[P.P_MIN]
             - cracking_pressure(prm, int(P.VALVE_IN)))
    suction = need / avail
    reasons = []
    if dip <= MIN_SPEED_DIP:
        reasons.append(
            'near stall: at %.0f bar the peak load torque is %.2f x the stall torque at %.1f V'
            ' and the motor stops on every stroke' % (p_cut / 1e5, float(tl.max()) / stall,
                                                      volt))
    if suction > MAX_SUCTION_RATIO:
        reasons.append('the chamber does not fill: the suction flow at %.0f rad/s cam speed '
                       'needs %.0f %% of the inlet pressure available (limit %.0f %%)'
                       % (om_0 / ratio, 100.0 * suction, 100.0 * MAX_SUCTION_RATIO))
    if mean_cam_speed_rad_s > MAX_CAM_SPEED_RAD_S:
        reasons.append('the valves lag the piston: mean cam speed %.0f rad/s > %.0f'
                       % (mean_cam_speed_rad_s, MAX_CAM_SPEED_RAD_S))
    return Validity(speed_dip=dip, peak_torque_ratio=float(tl.max()) / stall,
                    eq22_torque_ratio=eq22 / stall, suction_ratio=suction,
                    cutoff_cam_speed_rad_s=om_cut / ratio, no_load_cam_speed_rad_s=om_0 / ratio,
                    mean_cam_speed_rad_s=float(mean_cam_speed_rad_s), reasons=tuple(reasons))


def run_crimp_reduced(tool: ToolParams, connector: str, *, voltage_v=None, time_limit_s=None,
                      cutoff_pressure_pa=None, slip=None):
    """
    One crimp with the reduced model; returns a CrimpSummary with the full model's keys.

    ``slip`` (reading.Slip) runs the as-computed reading: the cam torque of the
    averages is the full model's kernel, which reads the flag.  Outside the model's
    validity the summary's ``reason`` says so (``reduced_crimp`` returns the figures).

    The wall time (and so the real-time factor) includes building the per-revolution
    table of the design, not the one-off compilation.
    """
    return reduced_crimp(tool, connector, voltage_v=voltage_v, time_limit_s=time_limit_s,
                         cutoff_pressure_pa=cutoff_pressure_pa, slip=slip)[0]


def reduced_crimp(tool: ToolParams, connector: str, *, voltage_v=None, time_limit_s=None,
                  cutoff_pressure_pa=None, slip=None, table=None, currents=False):
    """
    Return (CrimpSummary, Validity) of one reduced crimp (``run_crimp_reduced``).

    With ``currents`` true, (CrimpSummary, Validity, currents): what a pack needs of the
    crimp besides its summary, a dict of the quasi-static field current's integrals over
    the crimp, ``charge_as`` (int i_f dt) and ``charge_sq_a2s`` (int i_f^2 dt), its value
    at the end ``current_end_a`` and ``resistance_ohm``, the field circuit's R_F the crimp
    ran with (crimp_twin.charge puts a pack behind it), and ``table``, the per-revolution
    averages of the design: they do not depend on the voltage or R_F, so a crimp of the
    same design at another voltage can take them (``table=``) instead of building them
    again.
    """
    volt = tool.battery.nominal_voltage_v if voltage_v is None else float(voltage_v)
    limit = tool.solver.time_limit_s if time_limit_s is None else float(time_limit_s)
    check_horizon(limit)
    prm = pack(tool, connector, cutoff_pressure_pa)
    if slip is not None:
        slip.apply(prm)
    compile_kernels(prm)
    start = time.perf_counter()
    tabs = tables(tool, prm) if table is None else table
    p_hi, w_hi, _, _, avg = tabs
    res = np.zeros(N_RESULT)
    quad = np.zeros(N_QUAD)
    cy = tool.cylinder
    x0 = -_rest_penetration(cy)
    crimp(prm, avg, p_hi, w_hi, volt, x0, limit, res, quad)
    completed = bool(res[R_COMPLETED] > 0.5)
    t_cut = float(res[R_CUT_T])
    energy = float(quad[Q_ENERGY])
    span = t_cut if t_cut > 0 else 1.0
    check = validity(tool, prm, tabs, volt, float(quad[Q_SPEED]) / span / tool.gear.ratio)
    wall = time.perf_counter() - start
    if completed:
        step = tool.electronics.sensor_resolution_pa
        reading = round(res[R_CUT_PC] / step) * step if step > 0 else res[R_CUT_PC]
        reason = 'cutoff at %.1f bar (sensed)' % (reading / 1e5)
    else:
        reason = ('no cutoff within the %.1f s time limit (stall, flat battery or load '
                  'above the rated force)' % limit)
    if not check.valid:
        reason += "; outside the reduced model's validity (%s)" % check.reason
    # the pump's delivery pressure at the peak cylinder pressure
    peak = float(res[R_PEAK_PC] + cracking_pressure(prm, int(P.VALVE_OUT)))
    losses = {
        'gear_j': float(quad[Q_GEAR]), 'piston_damping_j': float(quad[Q_PISTON]),
        'seal_friction_j': float(quad[Q_SEAL]), 'leakage_j': float(quad[Q_LEAK]),
        'ram_damping_j': float(quad[Q_RAM]), 'motor_damping_j': float(quad[Q_MOTOR]),
        'application_work_j': float(quad[Q_APP]), 'shaft_work_j': float(quad[Q_SHAFT]),
    }
    summary = CrimpSummary(
        connector=connector, voltage_v=volt, completed=completed, reason=reason,
        crimp_time_s=t_cut, energy_j=energy, cutoff_cylinder_pressure_pa=float(res[R_CUT_PC]),
        peak_pump_pressure_pa=peak, peak_cylinder_pressure_pa=float(res[R_PEAK_PC]),
        ram_travel_m=float(res[R_X]), ram_force_at_cutoff_n=float(res[R_FORCE]),
        mean_motor_torque_nm=float(quad[Q_TORQUE]) / span,
        mean_motor_speed_rad_s=float(quad[Q_SPEED]) / span,
        transition_time_s=float(res[R_TRANS_T]),
        crimps_per_charge=tool.battery.pack_energy_j / energy if energy > 0 else float('inf'),
        losses_j=losses, simulated_time_s=t_cut, wall_time_s=wall,
        real_time_factor=t_cut / wall if wall > 0 else float('inf'),
        steps=int(res[R_STEPS]))
    if not currents:
        return summary, check
    books = {'charge_as': float(quad[Q_IF]), 'charge_sq_a2s': float(quad[Q_IF_SQ]),
             'current_end_a': float((volt - prm[P.K_B] * res[R_OMEGA]) / prm[P.R_F]),
             'resistance_ohm': float(prm[P.R_F]), 'table': tabs}
    return summary, check, books


def _rest_penetration(cy):
    """Ram at rest on its rear stop under the spring preload (as simulate.initial_state)."""
    return contact_rest(cy.end_stop_stiffness_n_per_m, cy.end_stop_smoothing_m,
                        cy.spring_rate_n_per_m * cy.spring_preload_m)


def compile_kernels(prm):
    """Compile (or load from the cache) every kernel before the timed section."""
    cracking_pressure(prm, int(P.VALVE_IN))
    pg = np.empty(N_INT)
    ig = np.empty(N_INT)
    compression_table(prm, -1e4, 1e6, pg, ig)
    table = np.zeros((2, 2, N_TABLE))
    build_table(prm, 1e6, 1.0, pg, ig, table)
    crimp(prm, table, 1e6, 1.0, 0.0, 0.0, prm[P.T_SAMPLE], np.zeros(N_RESULT),
          np.zeros(N_QUAD))
    steady_motor_speed(table, 1e6, 1.0, 0.0, 1.0, prm)
    prof = np.zeros(N_THETA)
    load_torques(0.0, prm, prof, np.empty(N_THETA), np.empty(N_THETA))
    speed_ripple(prof, 0.0, 1.0, prm, harmonics(), np.zeros(N_THETA))
    check_valve.geometry(0.0, prm, int(P.VALVE_IN), check_valve.AT_STOP)
