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

"""Python-facing simulation API: input schedules, initial state, runs and results."""

import dataclasses
import math
import time
from typing import Optional

import numpy as np

from . import driver
from . import faults as fault_set
from .integrator import (B_IMPACT_J, B_IMPACT_KINETIC_J, make_work, N_STATS, NON_FINITE, OK,
                         ST_EVENT_RETRIES, ST_EVENTS, ST_LANDINGS, STEP_TOO_SMALL)
from .params import pack, ParamError, ToolParams
from .rhs import outputs_into
from .states import E, N_ELECTRONICS, N_OUTPUTS, N_PACK_STATE, N_STATES, P, PS, S, V, Y


# Longest run [s of model time]: a result holds ~0.6 MB per second at the 1 kHz output
# period, so 600 s (fifty crimps of 11 s) stays under 0.4 GB (issue 11: 1e9 s asked for
# terabytes and failed with a MemoryError).
MAX_T_END_S = 600.0


class IntegrationError(RuntimeError):
    """The integrator could not continue (step size underflow or non-finite state)."""


@dataclasses.dataclass(frozen=True)
class InputSchedule:
    """Piecewise-constant inputs: from ``t_s[j]`` on, the j-th values apply."""

    t_s: np.ndarray
    trigger: np.ndarray
    voltage_v: np.ndarray
    retract: np.ndarray

    def __post_init__(self):
        arrays = [np.asarray(a, dtype=float).ravel() for a in
                  (self.t_s, self.trigger, self.voltage_v, self.retract)]
        n = arrays[0].size
        if n == 0 or any(a.size != n for a in arrays):
            raise ValueError('input schedule: all columns need the same, non-zero length')
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise ValueError('input schedule: values must be finite')
        if np.any(np.diff(arrays[0]) < 0.0):
            raise ValueError('input schedule: times must not decrease')
        if np.any(arrays[2] < 0.0):
            raise ValueError('input schedule: voltage must be >= 0 V')
        for name, a in zip(('t_s', 'trigger', 'voltage_v', 'retract'), arrays):
            object.__setattr__(self, name, np.ascontiguousarray(a))

    @classmethod
    def constant(cls, *, trigger=True, voltage_v=18.0, retract=False):
        """Hold the inputs from t = 0 on."""
        return cls(np.array([0.0]), np.array([float(trigger)]), np.array([voltage_v]),
                   np.array([float(retract)]))


@dataclasses.dataclass
class SimResult:
    """Time series of a run, sampled every output period."""

    t: np.ndarray            # (n,) time [s]
    x: np.ndarray            # (n, 14) states, see states.S
    y: np.ndarray            # (n, 18) derived outputs, see states.Y
    sensor_pa: np.ndarray    # (n,) emulated sensor reading, gauge [Pa]
    latched: np.ndarray      # (n,) cutoff latch
    trigger: np.ndarray      # (n,) trigger input
    motor_on: np.ndarray     # (n,) motor drive
    retract: np.ndarray      # (n,) release trigger input
    voltage_v: np.ndarray    # (n,) battery voltage: the input, or a pack's terminal voltage [V]
    final_state: np.ndarray  # (14,) state at the end of the run
    t_end: float             # time at the end of the run [s]
    cutoff_time_s: float     # first cutoff time after the last trigger press, nan if none
    trigger_time_s: float    # time of the last trigger press, nan if none
    stats: dict              # integrator counters
    wall_time_s: float       # wall-clock time of the integration, compilation excluded [s]
    uv_cutoff_time_s: float = float('nan')   # first under-voltage cutoff, nan if none
    pack_state: Optional[np.ndarray] = None  # final pack state (states.PS), None if ideal
    pack_state0: Optional[np.ndarray] = None  # initial pack state
    prm: Optional[np.ndarray] = None         # the packed parameters of the run
    # what the balls' plastic landings took out of them over the run (integrator.land_balls;
    # the count is stats['ball_landings']) [J], and its kinetic part [J]
    ball_impacts_j: float = 0.0
    ball_impacts_kinetic_j: float = 0.0

    def state(self, s):
        """Column of state ``s`` (a states.S member)."""
        return self.x[:, int(s)]

    def output(self, o):
        """Column of derived output ``o`` (a states.Y member)."""
        return self.y[:, int(o)]


def tolerances(tool: ToolParams, rtol=None, atol_scale=None, physical_current=False):
    """Return the relative tolerance and per-state absolute tolerances in state units."""
    sol = tool.solver
    rtol = sol.rtol if rtol is None else float(rtol)
    scale = sol.atol_scale if atol_scale is None else float(atol_scale)
    # typical magnitudes of each state: the absolute tolerance is scale * typical
    typical = np.empty(N_STATES)
    typical[S.I_F] = 10.0                       # A
    typical[S.THETA_M] = 10.0                   # rad
    typical[S.OMEGA_M] = 1000.0                 # rad/s
    typical[S.P_PUMP] = 1.0e6                   # Pa
    typical[S.XB_IN] = tool.inlet_valve.lift_max_m
    typical[S.VB_IN] = 0.1                      # m/s
    typical[S.XB_OUT] = tool.outlet_valve.lift_max_m
    typical[S.VB_OUT] = 0.1                     # m/s
    typical[S.P_CYL] = 1.0e6                    # Pa
    typical[S.X_RAM] = tool.cylinder.stroke_m
    typical[S.V_RAM] = 0.01                     # m/s
    typical[S.ENERGY] = 100.0                   # J
    typical[S.CHARGE] = 10.0                    # A s
    typical[S.CHARGE_SQ] = 1000.0               # A^2 s
    atol = scale * typical
    if not physical_current:
        # the charge integrals stand still with Eq. 5's current: not error-controlled
        atol[S.CHARGE] = atol[S.CHARGE_SQ] = math.inf
    return rtol, atol


def contact_rest(k_contact, d, force):
    """Penetration at which a penalty contact k pos(pen, d) carries ``force``."""
    # k * 0.5 * (pen + sqrt(pen^2 + d^2)) = force  ->  solve for pen in closed form
    a = force / k_contact
    return a - d * d / (4.0 * a) if a > 0.0 else 0.0


def initial_state(tool: ToolParams):
    """Tool at rest: balls held on their seats, ram on its rear stop, no pressure."""
    x = np.zeros(N_STATES)    # a ball on its seat is at x_b = 0 (check_valve)
    cy = tool.cylinder
    pen = contact_rest(cy.end_stop_stiffness_n_per_m, cy.end_stop_smoothing_m,
                       cy.spring_rate_n_per_m * cy.spring_preload_m)
    x[S.X_RAM] = -pen
    return x


def initial_electronics():
    est = np.zeros(N_ELECTRONICS)
    est[E.CUTOFF_T] = -1.0
    est[E.TRIGGER_T] = -1.0
    est[E.UV_SINCE] = -1.0
    est[E.UV_CUTOFF_T] = -1.0
    est[E.RAW_PRESS_T] = -1.0
    return est


def check_status(status, t):
    if status == STEP_TOO_SMALL:
        raise IntegrationError('integrator step size underflow at t = %.6f s' % t)
    if status == NON_FINITE:
        raise IntegrationError('non-finite state at t = %.6f s' % t)


def check_horizon(t_end):
    """Refuse a simulated horizon that is not positive and finite, or beyond MAX_T_END_S."""
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0.0):
        raise ParamError('a run must last a positive finite time, got %r s' % (t_end,))
    if t_end > MAX_T_END_S:
        raise ParamError('a run of %g s is longer than the %g s the simulation allows'
                         % (t_end, MAX_T_END_S))


def simulate(tool: ToolParams, connector: str, schedule: InputSchedule, t_end: float, *,
             stop_after_cutoff: Optional[float] = None, cutoff_pressure_pa=None,
             rtol=None, atol_scale=None, output_period_s=None, x0=None,
             bench=None, slip=None, battery=None, current='paper',
             terminal_of=None, faults=(), fault_t0_s=0.0) -> SimResult:
    """
    Run the model from rest (or ``x0``) to ``t_end`` under ``schedule``.

    Parameters
    ----------
    tool : ToolParams
        Validated parameters.
    connector : str
        Name of the application load in ``tool.connectors``.
    schedule : InputSchedule
        Trigger, voltage and retract inputs.
    t_end : float
        End time [s].
    stop_after_cutoff : float, optional
        Stop this long [s] after the cutoff latches.
    cutoff_pressure_pa : float, optional
        Override of the cutoff set point [Pa, gauge].
    rtol, atol_scale : float, optional
        Override of the solver tolerances.
    output_period_s : float, optional
        Recording period, a multiple of the electronics sample period [s].
    x0 : ndarray, optional
        Initial state.
    bench : bench.Bench, optional
        Test-bench configuration (the paper's subsystem experiments); None: the tool.
    slip : reading.Slip, optional
        The as-computed reading of the design study (reading.py); None: the physics.
    battery : pack.Pack, optional
        The battery pack in the loop (its EMF and resistance replace the schedule's
        voltage; the current is the physical one); None: the ideal source of the schedule.
    current : str
        With the ideal source: 'paper', Eq. 5's static current map (the paper's reading,
        which reproduces its numbers), or 'physical', the motor's own i_f.
    terminal_of : pack.Pack, optional
        The schedule's voltage is the terminal voltage of this pack, as recorded at the
        tool (``packed``); None: an ideal source's voltage.
    faults : sequence of faults.Fault
        Faults injected into the run (faults.py); empty: a healthy tool.
    fault_t0_s : float
        Time of the faults' schedule at the run's t = 0 [s] (faults.install): 0, their
        onsets are in the run's time.

    Returns
    -------
    SimResult

    """
    check_horizon(t_end)
    prm, pst = packed(tool, connector, cutoff_pressure_pa, battery=battery, current=current,
                      terminal_of=terminal_of)
    pst0 = pst.copy()
    if bench is not None:
        bench.apply(prm)
    if slip is not None:
        slip.apply(prm)
    fault_set.install(prm, faults, fault_t0_s)
    ts = prm[P.T_SAMPLE]
    period = tool.solver.output_period_s if output_period_s is None else output_period_s
    out_every = max(1, int(round(period / ts)))
    if abs(out_every * ts - period) > 1e-9 * period:
        raise ParamError('output period %g s is not a multiple of the sample period %g s'
                         % (period, ts))
    n_samples = int(math.ceil(t_end / ts - 1e-9))
    rtol, atol = tolerances(tool, rtol, atol_scale, prm[P.PHYS_I] > 0.5)
    x = initial_state(tool) if x0 is None else np.array(x0, dtype=float)
    est = initial_electronics()
    out = np.empty((n_samples // out_every + 2, driver.N_COLS))
    stats = np.zeros(N_STATS, dtype=np.int64)
    work = make_work(N_STATES)
    u = np.zeros(3)
    stop = -1.0 if stop_after_cutoff is None else float(stop_after_cutoff)
    # a call of zero samples compiles (or loads) the kernels, so wall_time_s and the
    # real-time factor measure the integration alone
    driver.run(x, est, pst, 0, schedule.t_s, schedule.trigger, schedule.voltage_v,
               schedule.retract, prm, rtol, atol, tool.solver.max_step_s, 1e-6, stats, work,
               out, out_every, 0, stop, u)
    start = time.perf_counter()
    status, h, done, rows = driver.run(
        x, est, pst, n_samples, schedule.t_s, schedule.trigger, schedule.voltage_v,
        schedule.retract, prm, rtol, atol, tool.solver.max_step_s, 1e-6, stats, work, out,
        out_every, 0, stop, u)
    wall = time.perf_counter() - start
    t_final = est[E.SAMPLE] * ts
    check_status(status, t_final)
    # final row, so the result always ends at the final state
    if rows < out.shape[0]:
        y = np.empty(N_OUTPUTS)
        outputs_into(x, u, prm, y)
        row = out[rows]
        row[driver.COL_T] = t_final
        row[driver.COL_X:driver.COL_Y] = x
        row[driver.COL_Y:driver.COL_SENSOR] = y
        row[driver.COL_SENSOR] = est[E.SENSOR]
        row[driver.COL_LATCHED] = est[E.LATCHED]
        row[driver.COL_TRIGGER] = out[rows - 1, driver.COL_TRIGGER] if rows else 0.0
        row[driver.COL_MOTOR_ON] = u[0]
        row[driver.COL_RETURN] = u[2]
        row[driver.COL_VOLTAGE] = u[1]
        rows += 1
    out = out[:rows]
    return SimResult(
        t=out[:, driver.COL_T].copy(), x=out[:, driver.COL_X:driver.COL_Y].copy(),
        y=out[:, driver.COL_Y:driver.COL_SENSOR].copy(),
        sensor_pa=out[:, driver.COL_SENSOR].copy(), latched=out[:, driver.COL_LATCHED].copy(),
        trigger=out[:, driver.COL_TRIGGER].copy(), motor_on=out[:, driver.COL_MOTOR_ON].copy(),
        retract=out[:, driver.COL_RETURN].copy(),
        # the battery voltage: the input of the ideal source; with the pack in the loop the
        # terminal voltage at the tool (what a tool logs, issue 30), not the pack's EMF
        voltage_v=(out[:, driver.COL_VOLTAGE].copy() if battery is None
                   else out[:, driver.COL_Y + Y.TERMINAL_V].copy()),
        final_state=x.copy(), t_end=t_final,
        cutoff_time_s=est[E.CUTOFF_T] if est[E.CUTOFF_T] >= 0 else float('nan'),
        trigger_time_s=est[E.TRIGGER_T] if est[E.TRIGGER_T] >= 0 else float('nan'),
        stats={'steps': int(stats[0]), 'rejected': int(stats[1]), 'rhs': int(stats[2]),
               'jacobians': int(stats[3]), 'dense_lu': int(stats[4]),
               'valve_events': int(stats[ST_EVENTS]),
               'event_retries': int(stats[ST_EVENT_RETRIES]),
               'ball_landings': int(stats[ST_LANDINGS]), 'status': int(status)},
        wall_time_s=wall,
        uv_cutoff_time_s=est[E.UV_CUTOFF_T] if est[E.UV_CUTOFF_T] >= 0 else float('nan'),
        pack_state=pst.copy() if battery is not None else None,
        pack_state0=pst0 if battery is not None else None, prm=prm.copy(),
        ball_impacts_j=float(work.books[B_IMPACT_J]),
        ball_impacts_kinetic_j=float(work.books[B_IMPACT_KINETIC_J]))


CURRENTS = ('paper', 'physical')


def packed(tool: ToolParams, connector, cutoff_pressure_pa=None, *, battery=None,
           current='paper', terminal_of=None):
    """
    Packed parameters and the initial pack state of a run.

    ``battery`` (pack.Pack) puts the pack in the loop: the physical current, the pack's
    resistance behind its EMF, and the motor's own resistance (motor.resistance_ohm less
    the pack's share of the lumped fit, pack.Pack.lumped_share_ohm).  Without it the
    source is ideal and ``current`` chooses Eq. 5 ('paper') or i_f ('physical').
    ``terminal_of`` (pack.Pack) reads the schedule's voltage as the terminal voltage of
    that pack recorded at the tool: the physical current with that pack's drive draw, and
    the motor with its own resistance only (the pack's share is in the recorded voltage
    already, so it is not applied a second time).
    """
    if current not in CURRENTS:
        raise ParamError('current: must be one of %s, got %r' % (', '.join(CURRENTS), current))
    prm = pack(tool, connector, cutoff_pressure_pa)
    pst = np.zeros(N_PACK_STATE)
    if battery is not None:
        battery.pack_into(prm)
        pst = battery.initial_state(prm)
        prm[P.R_SRC] = pst[PS.R_EFF]
    elif terminal_of is not None:
        prm[P.PHYS_I] = 1.0
        prm[P.I_DRIVE] = terminal_of.pack.drive_draw_a
        prm[P.R_F] -= terminal_of.lumped_share_ohm()
        if not prm[P.R_F] > 0.0:
            raise ParamError('terminal_of: the pack takes all of motor.resistance_ohm')
    elif current == 'physical':
        prm[P.PHYS_I] = 1.0
    return prm, pst


__all__ = ['InputSchedule', 'IntegrationError', 'SimResult', 'initial_state', 'simulate',
           'tolerances', 'V', 'Y', 'OK']
