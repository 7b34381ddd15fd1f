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
The paper's subsystem experiments (section "Model validation", Figs. 7-11) as rigs.

Each rig is the crimper model itself (``simulate`` on the compiled kernels) under a
test-bench configuration (``bench.Bench``) and an initial state, with the figure the
paper reports computed from the time series:

* ``motor_dynamic``: no-load start, run, stop (Fig. 7), gear train disengaged;
* ``motor_static``: steady speed and current against brake torques (Fig. 8);
* ``pump_closed``: the pump into a closed volume pre-charged to a pressure (Fig. 9);
* ``pump_open``: delivered flow against load pressures held by a relief valve (Fig. 10);
* ``cylinder``: the ram from fully retracted to full pressure with no load (Fig. 11).

Nothing here is fitted; the figures follow from the parameter file.
"""

import dataclasses
import math
from typing import Dict, List

import numpy as np

from .bench import Bench
from .crimp import run_crimp
from .fluid import bulk_modulus
from .params import pack, ParamError, ToolParams
from .simulate import initial_state, InputSchedule, simulate
from .states import S, Y

# Fraction of the no-load speed below which a stopping motor counts as stopped.
STOP_FRACTION = 0.01
# Longest stop the motor rig waits for [s].
MAX_STOP_S = 120.0
# Sample (recording) period of the pump rigs: some 40 samples per pump stroke [s].
RIG_SAMPLE_S = 1.0e-4
# The revolution means need the cam angle sampled at least this often per revolution, which
# bounds a held cam speed: 2 pi / (20 * RIG_SAMPLE_S), about 3100 rad/s (500 rev/s).
MIN_SAMPLES_PER_REV = 20
MAX_CAM_SPEED_RAD_S = 2.0 * math.pi / (MIN_SAMPLES_PER_REV * RIG_SAMPLE_S)
# Closed-volume test (Fig. 9): the test volume joined to the pump chamber [m^3].  The paper
# does not give it; 0.2 L (a test block with its hose and gauge) is assumed.  The pressure
# ripple scales as 1 / (V_po + V_test); the cam torque does not depend on it.
DEFAULT_TEST_VOLUME_M3 = 2.0e-4


@dataclasses.dataclass
class RigResult:
    """Figures of one rig run (``summary``), optional table (``rows``), time series."""

    rig: str
    summary: Dict[str, float]
    rows: List[Dict[str, float]]
    series: Dict[str, np.ndarray]

    def as_dict(self):
        data = {'rig': self.rig}
        data.update(self.summary)
        if self.rows:
            data['rows'] = self.rows
        return data


def _no_connector(tool: ToolParams):
    """Name of a connector with no load (the rigs never touch a connector)."""
    for name, load in tool.connectors.items():
        if load.model == 'none':
            return name
    raise ParamError('connectors: the rigs need a connector with model "none" (no load)')


def _check_voltage(tool, voltage_v):
    v = tool.battery.nominal_voltage_v if voltage_v is None else float(voltage_v)
    if not (math.isfinite(v) and 0.0 < v <= tool.battery.max_voltage_v):
        raise ParamError('rig voltage: must be in (0, %g] V, got %r'
                         % (tool.battery.max_voltage_v, voltage_v))
    return v


def _on_schedule(voltage_v, t_off=None):
    if t_off is None:
        return InputSchedule.constant(trigger=True, voltage_v=voltage_v)
    return InputSchedule(np.array([0.0, t_off]), np.array([1.0, 0.0]),
                         np.array([voltage_v, voltage_v]), np.array([0.0, 0.0]))


def _first_crossing(t, values, level, start=0):
    """Time values first reaches ``level`` at or after index ``start`` (linear interp)."""
    idx = np.nonzero(values[start:] >= level)[0]
    if not idx.size:
        return float('nan')
    k = start + int(idx[0])
    if k == 0:
        return float(t[0])
    v0, v1 = values[k - 1], values[k]
    return float(t[k - 1] + (t[k] - t[k - 1]) * (level - v0) / (v1 - v0))


def motor_dynamic(tool: ToolParams, *, voltage_v=None, run_s=0.5, stop_s=None,
                  coast=False) -> RigResult:
    """
    No-load start at ``voltage_v``, ``run_s`` of running, then switch-off (Fig. 7).

    The gear train is disengaged (the paper's dynamic test had no load).  The stop is the
    tool's braking (winding shorted), or coasting (winding open) with ``coast``.
    ``stop_time_s`` is the time from switch-off until the speed is below 1 % of the
    no-load speed.
    """
    v = _check_voltage(tool, voltage_v)
    if stop_s is None:
        # long enough to fall to 1 %: the braking (K_T K_b / R_f) or drag (c_m) time constant
        m = tool.motor
        drag = m.damping_n_m_s_per_rad + (
            0.0 if coast else m.torque_constant_n_m_per_a * m.back_emf_v_s_per_rad
            / m.resistance_ohm)
        stop_s = min(MAX_STOP_S, 1.3 * math.log(1.0 / STOP_FRACTION) * m.inertia_kg_m2 / drag)
    res = simulate(tool, _no_connector(tool), _on_schedule(v, run_s), run_s + stop_s,
                   bench=Bench(cam_engaged=False, coast_when_off=coast,
                               cutoff_enabled=False))
    t, om = res.t, res.x[:, S.OMEGA_M]
    on = res.motor_on > 0.5
    k_off = int(np.searchsorted(t, run_s - 1e-9))
    w0 = float(om[k_off - 1])
    cur = float(res.y[k_off - 1, Y.CURRENT])
    t90 = _first_crossing(t, om, 0.9 * w0)
    below = np.nonzero((t >= run_s) & (om <= STOP_FRACTION * w0))[0]
    stop = float(t[below[0]] - run_s) if below.size else float('nan')
    return RigResult('motor-dynamic', {
        'voltage_v': v, 'no_load_speed_rad_s': w0, 'no_load_current_a': cur,
        'no_load_field_current_a': float(res.x[k_off - 1, S.I_F]),
        'time_to_90pct_speed_s': t90, 'stop_time_s': stop,
        'stop_mode': 'coasting (winding open)' if coast else 'braking (winding shorted)'},
        [], {'t_s': t, 'speed_rad_s': om, 'current_a': res.y[:, Y.CURRENT],
             'field_current_a': res.x[:, S.I_F], 'motor_on': on.astype(float)})


def motor_static(tool: ToolParams, torques_nm, *, voltage_v=None, settle_s=0.6) -> RigResult:
    """
    Steady speed and current against each brake torque (Fig. 8).

    Each row is one run from rest with a constant brake on the motor shaft, gear train
    disengaged, read after ``settle_s`` (the mechanical time constant I_m R_f /
    (K_T K_b) is tens of milliseconds).  ``current_linear_a`` is Eq. 5 (what the twin
    draws from the battery); ``current_dynamic_a`` is the field current of Eqs. 3-4.
    """
    v = _check_voltage(tool, voltage_v)
    torques = [float(q) for q in torques_nm]
    if not torques or any(not math.isfinite(q) or q < 0.0 for q in torques):
        raise ParamError('brake torques: need one or more finite values >= 0 N m, got %r'
                         % (torques_nm,))
    rows = []
    for q in torques:
        res = simulate(tool, _no_connector(tool), _on_schedule(v), settle_s,
                       bench=Bench(brake_torque_n_m=q, cam_engaged=False,
                                   cutoff_enabled=False))
        rows.append({'torque_nm': q, 'speed_rad_s': float(res.final_state[S.OMEGA_M]),
                     'current_linear_a': float(res.y[-1, Y.CURRENT]),
                     'current_dynamic_a': float(res.final_state[S.I_F])})
    series = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    return RigResult('motor-static', {'voltage_v': v}, rows, series)


def _revolution_marks(theta_cam):
    """Return the indices where the cam angle crosses a multiple of 2 pi (revolution starts)."""
    n = np.floor(theta_cam / (2.0 * math.pi))
    return np.nonzero(np.diff(n) > 0)[0] + 1


def _precharged(tool, pressure_pa, omega_m=0.0):
    x0 = initial_state(tool)
    x0[S.P_CYL] = pressure_pa
    x0[S.P_PUMP] = pressure_pa
    x0[S.OMEGA_M] = omega_m
    return x0


def _cam_speed_arg(tool, cam_speed_rad_s):
    if cam_speed_rad_s is None:
        return None
    w = float(cam_speed_rad_s)
    if not (math.isfinite(w) and 0.0 < w <= MAX_CAM_SPEED_RAD_S):
        raise ParamError('cam speed: must be a number in (0, %.0f] rad/s (%d samples of the '
                         '%g kHz rig per revolution), got %r'
                         % (MAX_CAM_SPEED_RAD_S, MIN_SAMPLES_PER_REV, 1e-3 / RIG_SAMPLE_S,
                            cam_speed_rad_s))
    return w * tool.gear.ratio


def _check_pressure(tool, pressure_pa, what):
    p = float(pressure_pa)
    top = tool.electronics.sensor_range_pa
    if not (math.isfinite(p) and 0.0 <= p <= top):
        raise ParamError('%s: must be within 0-%g bar, got %r bar'
                         % (what, top / 1e5, p / 1e5))
    return p


def _run_revolutions(tool, bench, x0, voltage_v, cam_speed, settle_rev, measure_rev,
                     battery=None):
    """Run ``settle_rev + measure_rev`` cam revolutions; return (res, revolution marks)."""
    # the rigs resolve a pump stroke: sample (and record) at 10 kHz; the bench bypasses
    # the electronics, so the sample clock only sets the recording
    tool = tool.replace('electronics', sample_period_s=RIG_SAMPLE_S)
    w_cam = cam_speed / tool.gear.ratio if cam_speed else (
        voltage_v / tool.motor.back_emf_v_s_per_rad / tool.gear.ratio)
    revs = settle_rev + measure_rev
    t_end = revs * 2.0 * math.pi / w_cam
    # driven by the motor the cam turns slower than at no load: run until enough marks
    for _ in range(6):
        res = simulate(tool, _no_connector(tool), _on_schedule(voltage_v), t_end, x0=x0,
                       bench=bench, output_period_s=RIG_SAMPLE_S, battery=battery)
        marks = _revolution_marks(res.x[:, S.THETA_M] / tool.gear.ratio)
        if marks.size >= revs + 1:
            return res, marks[settle_rev:revs + 1]
        rate = max(marks.size - 1, 0) / max(float(res.t[-1]), 1e-9)
        t_end = t_end * 2.0 if rate <= 0.0 else 1.2 * (revs + 1) / rate
    raise ParamError('the cam did not complete %d revolutions (stalled against the '
                     'load?)' % revs)


def pump_closed(tool: ToolParams, pressure_pa, *, cam_speed_rad_s=None, voltage_v=None,
                test_volume_m3=DEFAULT_TEST_VOLUME_M3, settle_rev=2,
                measure_rev=3, battery=None) -> RigResult:
    """
    Cycle the piston in a closed volume pre-charged to ``pressure_pa`` (Fig. 9).

    The paper's closed-volume test validates the pump pressure dynamics (Eq. 8) alone:
    both check valves are blocked and the chamber is joined to a test volume
    (``test_volume_m3``; the paper does not give its size), so the pressure oscillates
    with the piston, beta(p) A_p 2 e / V in amplitude, and the cam torque swings
    +- e A_p p (Eq. 10).  The cam is driven by the motor and gear train, or held at
    ``cam_speed_rad_s`` by a speed-controlled drive.  Per measured revolution: the
    peak-to-peak pressure (``pressure_ripple_bar``) and cam torque, and the torque peak;
    the figures are means over the measured revolutions.  ``battery`` (pack.Pack) drives
    the motor from that pack in the loop instead of the ideal source.
    """
    p = _check_pressure(tool, pressure_pa, 'pre-charge pressure')
    v = _check_voltage(tool, voltage_v)
    vol = float(test_volume_m3)
    if not (math.isfinite(vol) and vol >= 0.0):
        raise ParamError('test volume: must be >= 0 m^3, got %r' % (test_volume_m3,))
    closed = tool.replace('pump', dead_volume_m3=tool.pump.dead_volume_m3 + vol)
    w_m = _cam_speed_arg(tool, cam_speed_rad_s)
    bench = Bench(valves_blocked=True, lock_ram=True, hold_motor_speed=w_m is not None,
                  cutoff_enabled=False)
    res, marks = _run_revolutions(closed, bench, _precharged(closed, p, w_m or 0.0), v, w_m,
                                  settle_rev, measure_rev, battery)
    pp, ts = res.x[:, S.P_PUMP], res.y[:, Y.CAM_TORQUE]
    ripple, t_pp, t_peak, speed = [], [], [], []
    for a, b in zip(marks[:-1], marks[1:]):
        ripple.append(float(pp[a:b + 1].max() - pp[a:b + 1].min()))
        t_pp.append(float(ts[a:b + 1].max() - ts[a:b + 1].min()))
        t_peak.append(float(ts[a:b + 1].max()))
        speed.append(2.0 * math.pi / float(res.t[b] - res.t[a]))
    a, b = marks[0], marks[-1]
    theta = res.x[a:b + 1, S.THETA_M] / tool.gear.ratio
    return RigResult('pump-closed', {
        'precharge_pressure_bar': p / 1e5,
        'mean_pressure_bar': float(pp[a:b + 1].mean()) / 1e5,
        'pressure_ripple_bar': float(np.mean(ripple)) / 1e5,
        'cam_torque_pp_nm': float(np.mean(t_pp)), 'cam_torque_peak_nm': float(np.mean(t_peak)),
        'cam_speed_rad_s': float(np.mean(speed)), 'test_volume_m3': vol,
        'drive': 'fixed cam speed' if w_m else 'motor and gear train at %.1f V' % v},
        [], {'t_s': res.t[a:b + 1], 'cam_angle_rad': theta - theta[0],
             'pump_pressure_bar': pp[a:b + 1] / 1e5, 'cam_torque_nm': ts[a:b + 1]})


def displacement_m3(tool: ToolParams):
    """Geometric displacement per cam revolution, A_p 2 e [m^3]."""
    return tool.pump.piston_area_m2 * 2.0 * tool.pump.eccentric_m


def pump_open(tool: ToolParams, pressures_pa, *, cam_speed_rad_s=None, voltage_v=None,
              settle_rev=3, measure_rev=4) -> RigResult:
    """
    Delivered flow against load pressures held by a relief valve (Fig. 10).

    The outlet line is held at each load pressure (an ideal relief valve; the ram is
    clamped so all of the flow leaves through it).  The cam is driven by the motor and
    gear train, as in the paper, or held at ``cam_speed_rad_s``.  The flow is the
    outlet-valve flow averaged over whole revolutions; ``volumetric_efficiency`` is that
    flow over the geometric displacement A_p 2 e times the revolutions per second.
    """
    v = _check_voltage(tool, voltage_v)
    loads = [_check_pressure(tool, q, 'load pressure') for q in pressures_pa]
    if not loads:
        raise ParamError('load pressures: need at least one')
    w_m = _cam_speed_arg(tool, cam_speed_rad_s)
    bench = Bench(lock_ram=True, hold_cylinder_pressure=True,
                  hold_motor_speed=w_m is not None, cutoff_enabled=False)
    disp = displacement_m3(tool)
    rows = []
    for p in loads:
        res, marks = _run_revolutions(tool, bench, _precharged(tool, p, w_m or 0.0), v, w_m,
                                      settle_rev, measure_rev)
        a, b = marks[0], marks[-1]
        t = res.t[a:b + 1]
        span = float(t[-1] - t[0])
        flow = float(np.trapezoid(res.y[a:b + 1, Y.Q_OUTLET], t)) / span
        speed = 2.0 * math.pi * (marks.size - 1) / span
        rows.append({'load_pressure_bar': p / 1e5, 'flow_m3_s': flow, 'cam_speed_rad_s': speed,
                     'volumetric_efficiency': flow / (disp * speed / (2.0 * math.pi)),
                     'flow_l_min': flow * 6e4})
    series = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    return RigResult('pump-open', {
        'displacement_m3_per_rev': disp,
        'drive': 'fixed cam speed' if w_m else 'motor and gear train at %.1f V' % v},
        rows, series)


def cylinder(tool: ToolParams, *, voltage_v=None, time_limit_s=None,
             battery=None) -> RigResult:
    """
    Extend the ram from fully retracted to full pressure with no load (Fig. 11).

    The tool's own crimp cycle with the no-load connector: it ends at the pressure-sensor
    cutoff once the ram is on its front stop.  ``transition_time_s`` is defined as for a
    crimp (cylinder pressure first above 5 % of the cutoff set point);
    ``free_speed_m_s`` is the mean ram speed between 10 % and 90 % of the travel, and
    ``free_speed_flow_m_s`` the mean outlet flow over the same span divided by A_r;
    ``free_travel_pressure_bar`` the mean cylinder pressure over that span (the paper's
    "no load" pressure).  ``battery`` (pack.Pack): the pack in the loop (run_crimp).
    """
    v = _check_voltage(tool, voltage_v)
    summary, res = run_crimp(tool, _no_connector(tool), voltage_v=v, time_limit_s=time_limit_s,
                             battery=battery)
    t, xr = res.t, res.x[:, S.X_RAM]
    travel = float(xr.max())
    t10 = _first_crossing(t, xr, 0.1 * travel)
    t90 = _first_crossing(t, xr, 0.9 * travel)
    span = (t >= t10) & (t <= t90)
    flow = float(np.trapezoid(res.y[span, Y.Q_OUTLET], t[span]) / (t90 - t10)) \
        if span.sum() > 1 else float('nan')
    return RigResult('cylinder', {
        'voltage_v': v, 'completed': bool(summary.completed),
        'transition_time_s': summary.transition_time_s, 'ram_travel_m': travel,
        'free_speed_m_s': 0.8 * travel / (t90 - t10),
        'free_speed_flow_m_s': flow / tool.cylinder.ram_area_m2,
        'final_pressure_bar': float(res.x[-1, S.P_CYL]) / 1e5,
        'free_travel_pressure_bar': float(res.x[span, S.P_CYL].mean()) / 1e5
        if span.any() else float('nan'),
        'time_to_cutoff_s': summary.crimp_time_s, 'energy_j': summary.energy_j},
        [], {'t_s': t, 'ram_position_mm': xr * 1e3,
             'cylinder_pressure_bar': res.x[:, S.P_CYL] / 1e5,
             'pump_pressure_bar': res.x[:, S.P_PUMP] / 1e5})


def expected_closed_volume_ripple(tool: ToolParams, pressure_pa,
                                  test_volume_m3=DEFAULT_TEST_VOLUME_M3) -> float:
    """
    Small-signal estimate of the closed-volume pressure ripple, peak to peak [Pa].

    A closed volume V = V_po + V_test + A_p (2 e - x_p) swept by A_p 2 e at mean pressure
    p swings by beta(p) A_p 2 e / V_mean (Eq. 1 with Q = 0, Eq. 11 for beta).
    """
    prm = pack(tool, _no_connector(tool))
    swept = displacement_m3(tool)
    v_mean = tool.pump.dead_volume_m3 + test_volume_m3 + 0.5 * swept
    return bulk_modulus(pressure_pa, prm)[0] * swept / v_mean


RIGS = ('motor-dynamic', 'motor-static', 'pump-closed', 'pump-open', 'cylinder')
__all__ = ['RigResult', 'RIGS', 'motor_dynamic', 'motor_static', 'pump_closed', 'pump_open',
           'cylinder', 'displacement_m3', 'expected_closed_volume_ripple']
