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
The crimper twin without ROS: the model, its inputs, faults, heat and the crimp goal.

``Twin`` owns what the node used to keep across its mixins: the stepper (electronics and
pressure cutoff inside), the input queue (changes replayed at their model times), the
battery source and the pack's heat (``battery_source``, ``make_stepper``), the fault
state (a failed integration holds the model until ``reset``), the crimps the cutoff
latched, the latest outputs and state, and the ``~/crimp`` goal's state machine.  It is
stepped by a clock it is handed: ``advance`` takes a clock time in nanoseconds and maps
it through its ``ModelClock``; it never reads a clock itself.  What it has to say goes to
``log`` (info, warning, error) and what it records to ``record(method, model_s, ...)`` (a
bag writer's method name and arguments); both are the caller's.  With ``lock`` (the
node's model lock, ``OwnedLock``) every entry point refuses a caller that does not hold
it: a hole in the locking is an error, not a race.
"""

import dataclasses
import math
import threading

from . import realtime
from .heat import PackHeat
from .realtime import RETRACT, ToolState, TRIGGER, VOLTAGE
from ..config import load_thermal
from ..model import thermal as th
from ..model.crimp import POST_CUTOFF_S, run_crimp, summarise
from ..model.simulate import InputSchedule, IntegrationError, simulate
from ..model.stepper import Stepper

# the ram is home within this distance of its rear stop [m]
HOME_TOLERANCE_M = 0.2e-3
# a cutoff is a crimp when the die reached the connector's contact position, less this [m]
# (the load model's contact smoothing is 0.1 mm)
CLOSED_TOLERANCE_M = 0.2e-3
# no pressure rise of STALL_PRESSURE_PA nor travel of STALL_TRAVEL_M within STALL_WINDOW_S
# of model time, trigger held before the cutoff: a stall [s, Pa, m]
STALL_WINDOW_S = 2.0
STALL_PRESSURE_PA = 1e5
STALL_TRAVEL_M = 0.1e-3
# longest press before the cutoff, and longest retract, in model time [s]
PRESS_LIMIT_S = 60.0
RETRACT_LIMIT_S = 10.0
# feedback at most this often, in model time [s]
FEEDBACK_PERIOD_S = 0.1
# elapsed_s to the microsecond: a difference of two model times carries float noise
# (0.10000000000000142 s) below the 1 ms sample
ELAPSED_DIGITS = 6
# a warning about the heat's held parameters at most this often [s of model time]
HEAT_WARN_PERIOD_S = 5.0

CUTOFF, STALL, FAULT, CANCELLED, ABORTED = 'cutoff', 'stall', 'fault', 'cancelled', 'aborted'
# what drives the motor (docs/node.md): the pack stepped in the loop; the voltage input as
# the terminal voltage of that pack at the tool; the voltage input as an ideal source
PACK, TOPIC, IDEAL = 'pack', 'topic', 'ideal'
BATTERY_SOURCES = (PACK, TOPIC, IDEAL)
# phases of a goal, driven by ``advance``
START, PRESS, RETRACT_PHASE, SETTLE = 'start', 'press', 'retract', 'settle'


class TwinError(ValueError):
    """An input the twin refuses (unknown kind, a value of the wrong type): one line."""


class OwnedLock:
    """
    A reentrant lock that knows whether the calling thread holds it (``held``).

    The node's one model lock: the Twin asks ``held()`` at each entry point, so a path
    that touches the model unlocked fails at once (and in a test) instead of racing.
    """

    def __init__(self):
        self._lock = threading.RLock()
        self._owner = None
        self._depth = 0

    def acquire(self, blocking=True, timeout=-1):
        got = self._lock.acquire(blocking, timeout)
        if got:
            self._owner = threading.get_ident()
            self._depth += 1
        return got

    def release(self):
        self._depth -= 1
        if self._depth == 0:
            self._owner = None
        self._lock.release()

    __enter__ = acquire

    def __exit__(self, *exc):
        self.release()

    def held(self):
        """Return True if the calling thread holds the lock."""
        return self._owner == threading.get_ident()


class _Quiet:
    """The log of a twin nobody listens to."""

    def info(self, text):
        pass

    warning = error = info


def contact_position_m(tool, connector):
    """
    Return the ram position where the die closes on ``connector`` [m].

    The load's contact position (power law), the first position of a tabulated force above
    zero, or (no connector) the ram's stroke end.
    """
    load = tool.connectors[connector]
    if load.model == 'power_law':
        return float(load.contact_position_m)
    if load.model == 'table':
        return float(next((x for x, f in zip(load.position_m, load.force_n) if f > 0.0),
                          load.position_m[-1] if load.position_m else 0.0))
    return float(tool.cylinder.stroke_m)


def make_stepper(tool, connector, *, voltage_v, cutoff_pressure_pa, battery_source=None,
                 battery=None):
    """
    Return the Stepper of ``battery_source`` (one of BATTERY_SOURCES) and ``battery``.

    ``pack``: ``battery`` (pack.Pack) in the loop, its EMF behind its resistance, the
    physical current; the voltage input is not used.  ``topic``: the voltage input is the
    terminal voltage of ``battery`` at the tool, as ``simulate(terminal_of=battery)`` reads
    a recorded one: the motor's own resistance (motor.resistance_ohm less the pack's share
    of the lumped fit, not applied a second time), the drive's draw, the physical current.
    ``ideal``: the voltage input is an ideal source behind the lumped resistance, Eq. 5's
    current (the paper's reading); ``battery`` is not used.  None: ``pack`` with a
    battery, else ``ideal``.
    """
    source = source_of(battery_source, battery)
    return Stepper(tool, connector, voltage_v=voltage_v, cutoff_pressure_pa=cutoff_pressure_pa,
                   battery=battery if source == PACK else None,
                   terminal_of=battery if source == TOPIC else None)


def reference_crimp(tool, connector, *, voltage_v, cutoff_pressure_pa, battery_source=None,
                    battery=None, ambient_c=25.0):
    """
    Return the offline CrimpSummary of a fresh twin's first crimp: the trigger held from rest.

    The whole-crimp integrator (``simulate``), not the stepper's ticks: the reference a
    twin's (or the node's) crimp is compared with.  ``pack``: the pack at its state with
    its cells at ``ambient_c``, the tool at the room's temperature (the heat's first
    press, ``PackHeat``); ``topic``: ``voltage_v`` the pack's terminal voltage
    (``simulate(terminal_of=battery)``); ``ideal``: ``voltage_v`` the ideal source (Eq. 5).
    """
    source = source_of(battery_source, battery)
    cutoff = float(cutoff_pressure_pa)
    if source == PACK:
        share = battery.lumped_share_ohm()
        warm = th.adjusted(tool, load_thermal(), ambient_c, ambient_c, share,
                           tool.motor.resistance_ohm - share)
        return run_crimp(warm, connector, cutoff_pressure_pa=cutoff,
                         battery=battery.with_state(temperature_c=ambient_c))[0]
    if source == TOPIC:
        limit = tool.solver.time_limit_s
        res = simulate(tool, connector, InputSchedule.constant(trigger=True, voltage_v=voltage_v),
                       limit, stop_after_cutoff=POST_CUTOFF_S, cutoff_pressure_pa=cutoff,
                       terminal_of=battery)
        return summarise(tool, connector, float(voltage_v), res, limit, ())
    return run_crimp(tool, connector, voltage_v=voltage_v, cutoff_pressure_pa=cutoff)[0]


def source_of(battery_source, battery):
    """Return the battery source meant (None: pack with a battery, else ideal); checked."""
    if battery_source is None:
        return IDEAL if battery is None else PACK
    if battery_source not in BATTERY_SOURCES:
        raise TwinError('battery_source: expected one of %s, got %r'
                        % (', '.join(BATTERY_SOURCES), battery_source))
    if battery_source != IDEAL and battery is None:
        raise TwinError('battery_source %s: needs the pack (battery)' % battery_source)
    return battery_source


@dataclasses.dataclass
class CrimpResult:
    """The end of a goal: the fields of the Crimp action's result."""

    success: bool
    outcome: str
    reason: str
    energy_j: float
    crimp_time_s: float
    peak_gauge_pressure_pa: float
    final_ram_position_m: float
    final_state: str
    cutoff_ram_position_m: float


class Goal:
    """One accepted goal: its set points, phase and what the ticks have seen of it."""

    def __init__(self, hold_closed, cutoff_pa, voltage_v):
        self.hold_closed = bool(hold_closed)
        self.cutoff_pa = cutoff_pa  # None: the twin's set point
        self.voltage_v = voltage_v  # None: the voltage in force
        self.voltage_after = None  # the voltage in force after the goal (its own given)
        self.claimed = False  # the caller has taken it on (the action's execute callback)
        self.cancel_requested = False
        self.phase = START
        self.t_start = self.t_press = self.t_phase = None
        self.pressed = False
        self.peak_pa = 0.0
        self.ref = None  # (t, sensor_pa, ram_m) of the last progress
        self.record = None  # the CrimpRecord of this goal's cutoff
        self.cutoff_ram_m = None  # ram position where the press ended [m]
        self.outcome = None
        self.reason = ''
        self.next_feedback_t = -1.0
        self.result = None  # the CrimpResult once it ended


@dataclasses.dataclass
class Tick:
    """What one ``advance`` did: the outputs and state, pacing figures, the goal's news."""

    out: dict
    state: ToolState
    backlog_s: float
    skipped_s: float
    reached: bool
    feedback: dict = None  # the goal's feedback fields, when due
    result: CrimpResult = None  # the goal that ended in this tick


class Twin:
    """The crimper twin, ROS-free: inputs in, stepped to the clock it is handed, outputs out."""

    def __init__(self, tool, connector, *, voltage_v, cutoff_pressure_pa, battery=None,
                 battery_source=None, ambient_c=25.0, clock_ns=0, rtf=1.0, stall=None,
                 log=None, record=None, lock=None):
        self.tool = tool
        self.connector = connector
        # the source of the motor's voltage (make_stepper); ``battery`` the pack in the loop
        self.battery_source = source_of(battery_source, battery)
        self.battery = battery if self.battery_source == PACK else None
        self.cutoff_pressure_pa = float(cutoff_pressure_pa)  # the set point between goals
        self.log = log or _Quiet()
        self.record = record  # record(method, model_s, *args, **kwargs), or None
        self.stall = stall or self  # the stall rule (an object with the three attributes)
        self.lock = lock
        self.stepper = make_stepper(tool, connector, voltage_v=voltage_v,
                                    cutoff_pressure_pa=cutoff_pressure_pa,
                                    battery_source=self.battery_source, battery=battery)
        self.heat = None
        if self.battery is not None:
            self.heat = PackHeat(self.stepper, self.battery, ambient_c)
            self.heat.press(self.stepper)  # the tool at the room's temperature
        self.sample_period_s = self.stepper.sample_period_s
        self.clock = realtime.ModelClock(clock_ns, self.stepper.t, rtf)
        self.inputs = realtime.InputQueue(self.sample_period_s, voltage_v=voltage_v)
        self.fault = None
        self.crimps = []
        self.outputs = self.stepper.outputs()
        self.state = realtime.tool_state(self.outputs)
        self.published_t = -math.inf  # model time of the last outputs ``advance`` gave [s]
        self.press_energy_j = 0.0
        self.press_stamp_ns = None  # clock time of the sample the last press applied in
        self._applied_trigger = False
        self._last_cutoff_s = None
        self._heat_warned_t = -math.inf
        self.goal = None

    stall_window_s = STALL_WINDOW_S
    stall_pressure_pa = STALL_PRESSURE_PA
    stall_travel_m = STALL_TRAVEL_M

    def _check_lock(self):
        if self.lock is not None and not self.lock.held():
            raise RuntimeError('the twin was called without its lock (thread %s)'
                               % threading.current_thread().name)

    @property
    def t(self):
        """Model time of the state [s]."""
        return self.stepper.t

    # -- inputs -----------------------------------------------------------------------

    def put(self, kind, value, model_s=None):
        """
        Queue input ``kind`` (TRIGGER, RETRACT, VOLTAGE) at model time ``model_s``.

        ``model_s`` None: from the next sample.  Return None, or why it was refused (a
        trigger or release trigger while a goal holds them); TwinError for an unknown
        kind or a value that is no input.
        """
        self._check_lock()
        if kind not in realtime.INPUTS:
            raise TwinError('input %r: unknown (known: %s)' % (kind, ', '.join(realtime.INPUTS)))
        if kind == VOLTAGE:
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise TwinError('input %r: expected a finite number, got %r' % (kind, value))
        elif not isinstance(value, bool):
            raise TwinError('input %r: expected a boolean, got %r' % (kind, value))
        if kind != VOLTAGE and self.goal is not None:
            return ('%s %s: a ~/crimp goal holds the triggers (cancel it first)'
                    % (kind, str(value).lower()))
        self.inputs.put(kind, value, self.stepper.t if model_s is None else model_s)
        if kind == VOLTAGE and self.goal is not None and self.goal.voltage_after is not None:
            self.goal.voltage_after = float(value)  # the topic's voltage, after the goal
        return None

    def _apply(self, kind, value):
        stepper = self.stepper
        if kind == TRIGGER:
            if value and not self._applied_trigger:
                self.press_energy_j = stepper.outputs()['energy_j']
                self.press_stamp_ns = self.clock.clock_ns(stepper.t)
                if self.heat is not None:
                    self._heat_press()
            self._applied_trigger = value
            stepper.set_input(trigger=value)
        elif kind == RETRACT:
            stepper.set_input(retract=value)
        else:
            stepper.set_input(voltage_v=value)
        # the input kinds are write_inputs' keywords; it applies from the next sample on
        self._record('write_inputs', stepper.t, **{kind: value})

    def _record(self, method, model_s, *args, **kwargs):
        if self.record is not None:
            self.record(method, model_s, *args, **kwargs)

    def _heat_press(self):
        """Set the tool at the temperatures of a crimp starting now."""
        held = self.heat.press(self.stepper)
        if held is not None and self.stepper.t - self._heat_warned_t >= HEAT_WARN_PERIOD_S:
            self._heat_warned_t = self.stepper.t
            self.log.warning('crimp at the last valid temperatures: %s' % held)

    # -- stepping ---------------------------------------------------------------------

    def advance(self, clock_ns, max_lag_s):
        """
        Step the model to the model time of clock time ``clock_ns``; return a Tick.

        The queued inputs act at their model times (never on a sample already given out);
        a backlog above ``max_lag_s`` is jumped, the state held.  A failed integration is
        a FAULT until ``reset``: the inputs still apply, the model time moves on.
        """
        self._check_lock()
        stepper = self.stepper
        ts = self.sample_period_s
        target = self.clock.model_time(clock_ns)
        backlog = target - stepper.t
        skipped = 0.0
        if backlog > max_lag_s:
            skipped = backlog
            stepper.skip_to(target)
        events = self.inputs.pop_all()
        if self.fault is None:
            try:
                budget = int(math.ceil(max_lag_s / ts)) + 1
                # a change never acts on a sample already given out: one that arrived
                # within the sample the last advance gave applies from the next one
                earliest = self.published_t + ts
                for t_event, kind, value in events:
                    budget -= stepper.step_until(max(t_event, earliest) - ts,
                                                 max_samples=max(budget, 0))
                    self._apply(kind, value)
                stepper.step_until(target - ts, max_samples=max(budget, 0))
            except IntegrationError as exc:
                self.fault = str(exc)
                self.log.error('model failed, FAULT until ~/reset: %s' % exc)
        if self.fault is not None:
            for _, kind, value in events:
                self._apply(kind, value)
            stepper.skip_to(target)
        reached = stepper.t > target - ts - 1e-9
        out = stepper.outputs()
        if self.heat is not None:
            self.heat.advance(stepper, out)  # the temperatures to the outputs' time
            out.update(self.heat.fields())
        self.outputs = out
        self.published_t = out['t']
        if self.fault is None:  # the state of a failed integration is no crimp
            self._note_crimp(out)
        self.state = realtime.tool_state(out, self.fault is not None)
        tick = Tick(out, self.state, backlog, skipped, reached)
        if self.goal is not None and self.goal.claimed:
            self._progress(self.goal, out, self.state, tick)
        return tick

    def _note_crimp(self, out):
        cut = out['cutoff_time_s']
        if cut is None or cut == self._last_cutoff_s:
            return
        self._last_cutoff_s = cut
        start = out['trigger_time_s'] if out['trigger_time_s'] is not None else cut
        record = realtime.CrimpRecord(
            trigger_time_s=start, cutoff_time_s=cut, crimp_time_s=cut - start,
            energy_j=out['energy_j'] - self.press_energy_j)
        self.crimps.append(record)
        self.log.info('cutoff: crimp %d took %.3f s, %.1f J'
                      % (len(self.crimps), record.crimp_time_s, record.energy_j))

    def fail(self, reason):
        """Enter FAULT for ``reason`` (a tick that raised); return True if it was new."""
        self._check_lock()
        self.state = ToolState.FAULT
        if self.fault is not None:
            return False
        self.fault = reason
        return True

    def reset(self):
        """Restart the model from rest (inputs that arrived first act first); clear FAULT."""
        self._check_lock()
        # inputs that arrived before the reset act before it: a press queued for the next
        # advance must not run the freshly reset model (it is held, not replayed)
        for _, kind, value in self.inputs.pop_all():
            self._apply(kind, value)
        self.stepper.reset()
        self.fault = None
        self.press_energy_j = 0.0
        self._last_cutoff_s = None
        self.state = realtime.tool_state(self.stepper.outputs())
        return self.abort_goal('~/reset during the goal')

    def set_cutoff(self, pressure_pa):
        """Set the cutoff set point [Pa, gauge] from the next sample on (checked by the caller)."""
        self._check_lock()
        self.cutoff_pressure_pa = float(pressure_pa)
        self.stepper.set_cutoff(pressure_pa)

    # -- faults and the pack ----------------------------------------------------------

    def inject_faults(self, faults):
        """Replace the faults in effect (``model.faults`` objects; empty: healthy again)."""
        self._check_lock()
        self.stepper.inject_faults(faults)
        # the ground truth into the caller's recording, if any
        self._record('write_fault_truth', self.stepper.t, self.stepper.active_faults())

    def injected_faults(self):
        """Return the faults in effect, each as its spec."""
        self._check_lock()
        return [f['spec'] for f in self.stepper.active_faults()['faults']]

    def swap_battery(self, soc, temperature_c):
        """
        Put in a pack at ``soc`` [1] and ``temperature_c`` [degC]; return None or why not.

        Refused while the trigger is held or the motor runs; ParamError for a state
        outside the pack's data.  Only with a pack in the loop (``heat``).
        """
        self._check_lock()
        out = self.stepper.outputs()
        if out['trigger'] or out['motor_on']:
            return 'the trigger is held (swap the pack between crimps)'
        self.heat.swap(self.stepper, soc, temperature_c)
        return None

    def pack_values(self):
        """Return the pack's and the heat's figures (empty without a pack)."""
        self._check_lock()
        if self.heat is None:
            return {}
        f = self.heat.fields()
        charge = self.stepper.pack_outputs()
        return {'battery_soc': charge['battery_charge_ah'] / charge['battery_capacity_ah'],
                'battery_charge_ah': charge['battery_charge_ah'],
                'winding_temperature_c': f['winding_temperature_c'],
                'housing_temperature_c': f['housing_temperature_c'],
                'oil_temperature_c': f['oil_temperature_c'],
                'cell_temperature_max_c': max(f['cell_temperature_c']),
                'ambient_temperature_c': self.heat.ambient_c}

    # -- the crimp goal ---------------------------------------------------------------

    def goal_problem(self):
        """Return why the tool cannot take a goal now, or None."""
        self._check_lock()
        if self.goal is not None:
            return 'a goal is running (one goal at a time)'
        if self.fault is not None:
            return 'the tool is in FAULT (%s): call ~/reset' % self.fault
        if self.state != ToolState.IDLE:
            return 'the tool is %s, not IDLE' % self.state
        held = [k for k in (TRIGGER, RETRACT) if self.inputs.latest[k]]
        if held:
            return 'the %s topic holds the tool (publish false first)' % ' and '.join(held)
        ram = self.stepper.outputs()['ram_position_m']
        if ram > HOME_TOLERANCE_M:
            return ('the ram is not home (%.2f mm forward: the die is closed); retract first '
                    '(retract topic)' % (ram * 1e3))
        return None

    def start_goal(self, *, hold_closed=False, cutoff_pa=None, voltage_v=None):
        """Take a goal (checked: ``goal_problem`` said None); the next advance starts it."""
        self._check_lock()
        problem = self.goal_problem()
        if problem is not None:
            raise TwinError('goal: %s' % problem)
        self.goal = Goal(hold_closed, cutoff_pa, voltage_v)
        return self.goal

    def _press(self, kind, value):
        """Queue an input of the goal to apply from the next sample on."""
        self.inputs.put(kind, value, self.stepper.t)

    def _progress(self, goal, out, state, tick):
        """Advance the goal by what this advance gave (``out``, ``state``)."""
        t = out['t']
        if goal.phase == START:
            goal.t_start = goal.t_phase = t
            if goal.cutoff_pa is not None:
                self.stepper.set_cutoff(goal.cutoff_pa)
            if goal.voltage_v is not None:  # for this goal only: restored at its end
                goal.voltage_after = self.inputs.latest[VOLTAGE]
                self._press(VOLTAGE, goal.voltage_v)
            self._press(TRIGGER, True)
            goal.phase = PRESS
            return
        goal.peak_pa = max(goal.peak_pa, out['sensor_pa'])
        if state == ToolState.FAULT:
            self._press(TRIGGER, False)
            self._press(RETRACT, False)
            tick.result = self._finish(goal, out, state, FAULT,
                                       'the model failed: %s' % self.fault)
            return
        cancel = goal.cancel_requested
        ram = out['ram_position_m']
        if goal.phase == PRESS:
            self._progress_press(goal, out, state, t, cancel)
        elif goal.phase == SETTLE and cancel and ram > HOME_TOLERANCE_M:
            self._retract(goal, t)  # cancelled after the cutoff: open the die
        elif goal.phase == RETRACT_PHASE and (ram <= HOME_TOLERANCE_M
                                              or t - goal.t_phase > RETRACT_LIMIT_S):
            if ram > HOME_TOLERANCE_M:
                goal.reason = ('%s; ' % goal.reason if goal.reason else '') + (
                    'the ram is not home after %g s of retract' % RETRACT_LIMIT_S)
            self._press(RETRACT, False)
            goal.phase, goal.t_phase = SETTLE, t
        elif goal.phase == SETTLE and state == ToolState.IDLE and not out['retract']:
            tick.result = self._finish(goal, out, state)
            return
        tick.feedback = self._feedback(goal, out, state)

    def _progress_press(self, goal, out, state, t, cancel):
        if not goal.pressed:
            if not out['trigger']:
                return  # the press applies from the next sample
            goal.pressed = True
            goal.t_press = out['trigger_time_s'] if out['trigger_time_s'] is not None else t
            goal.ref = (t, out['sensor_pa'], out['ram_position_m'])
        rule = self.stall
        if state == ToolState.CUTOFF:  # (also if a cancel came with it: the crimp is made)
            last = self.crimps[-1] if self.crimps else None
            if last is not None and last.cutoff_time_s >= goal.t_press - 1e-9:
                goal.record = last
            goal.outcome = CUTOFF
            self._release(goal, t, retract=cancel or not goal.hold_closed)
        elif state == ToolState.UNDERVOLTAGE:   # the pack ended the drive (docs/pack.md)
            goal.outcome, goal.reason = ABORTED, (
                'under-voltage cutoff: a cell below %.2f V under load, at %.1f bar'
                % (self.battery.pack.cutoff_cell_voltage_v, out['sensor_pa'] / 1e5))
            self._release(goal, t, retract=True)
        elif cancel:
            goal.outcome, goal.reason = CANCELLED, 'cancelled before the cutoff'
            self._release(goal, t, retract=True)
        else:
            t_ref, p_ref, x_ref = goal.ref
            if (out['sensor_pa'] > p_ref + rule.stall_pressure_pa
                    or out['ram_position_m'] > x_ref + rule.stall_travel_m):
                goal.ref = (t, out['sensor_pa'], out['ram_position_m'])
            elif t - t_ref > rule.stall_window_s or t - goal.t_press > PRESS_LIMIT_S:
                goal.outcome = STALL
                goal.reason = (
                    'stall: no cutoff within %g s' % PRESS_LIMIT_S
                    if t - goal.t_press > PRESS_LIMIT_S else
                    'stall: no pressure rise (%.1f bar) nor ram travel (%.2f mm) in %g s, at '
                    '%.1f bar and %.2f mm' % (rule.stall_pressure_pa / 1e5,
                                              rule.stall_travel_m * 1e3, rule.stall_window_s,
                                              out['sensor_pa'] / 1e5,
                                              out['ram_position_m'] * 1e3))
                self._release(goal, t, retract=True)

    def _release(self, goal, t, retract):
        """Release the trigger; then retract to home, or wait for IDLE."""
        goal.cutoff_ram_m = self.stepper.outputs()['ram_position_m']
        self._press(TRIGGER, False)
        if retract:
            self._retract(goal, t)
        else:
            goal.phase, goal.t_phase = SETTLE, t

    def _retract(self, goal, t):
        self._press(RETRACT, True)
        goal.phase, goal.t_phase = RETRACT_PHASE, t

    def _feedback(self, goal, out, state):
        # from the press on (before it, the tool still says IDLE)
        if not goal.pressed or out['t'] < goal.next_feedback_t:
            return None
        goal.next_feedback_t = out['t'] + FEEDBACK_PERIOD_S
        return {'state': str(state), 'gauge_pressure_pa': out['sensor_pa'],
                'ram_position_m': out['ram_position_m'],
                'elapsed_s': round(out['t'] - goal.t_start, ELAPSED_DIGITS),
                'energy_j': out['energy_j'] - self.press_energy_j}

    def _finish(self, goal, out, state, outcome=None, reason=None):
        """End the goal: restore the cutoff set point and the voltage, free the tool."""
        if outcome is not None:
            goal.outcome, goal.reason = outcome, reason
        if goal.cutoff_pa is not None:
            self.stepper.set_cutoff(self.cutoff_pressure_pa)
        if goal.voltage_after is not None:
            self._press(VOLTAGE, goal.voltage_after)
        success = goal.outcome == CUTOFF
        closed_m = contact_position_m(self.tool, self.connector) - CLOSED_TOLERANCE_M
        if success and (goal.cutoff_ram_m is None or goal.cutoff_ram_m < closed_m):
            success = False  # the motor stopped, but the die never reached the connector
            goal.reason = ('the cutoff came with the die %.2f mm short of the connector '
                           '(ram at %.2f mm, contact at %.2f mm): no crimp'
                           % (1e3 * (closed_m + CLOSED_TOLERANCE_M - (goal.cutoff_ram_m or 0.0)),
                              1e3 * (goal.cutoff_ram_m or 0.0),
                              1e3 * (closed_m + CLOSED_TOLERANCE_M)))
        record = goal.record
        if record is not None:
            energy, crimp_time = record.energy_j, record.crimp_time_s
        elif goal.pressed:
            energy = out['energy_j'] - self.press_energy_j
            crimp_time = out['t'] - goal.t_press
        else:
            energy = crimp_time = 0.0
        if success and goal.reason:
            goal.reason = 'cutoff reached; ' + goal.reason
        goal.result = CrimpResult(
            success=success, outcome=goal.outcome or ABORTED, reason=goal.reason or '',
            energy_j=float(energy), crimp_time_s=float(crimp_time),
            peak_gauge_pressure_pa=float(goal.peak_pa),
            final_ram_position_m=float(out['ram_position_m']), final_state=str(state),
            cutoff_ram_position_m=float(out['ram_position_m'] if goal.cutoff_ram_m is None
                                        else goal.cutoff_ram_m))
        self.goal = None
        self.log.info('~/crimp goal: %s%s, %.3f s, %.1f J' % (
            goal.result.outcome, ' (%s)' % goal.result.reason if goal.result.reason else '',
            goal.result.crimp_time_s, goal.result.energy_j))
        return goal.result

    def abort_goal(self, why, state=None):
        """End the goal, if one runs, the triggers released; return its result or None."""
        self._check_lock()
        goal = self.goal
        if goal is None:
            return None
        self._press(TRIGGER, False)
        self._press(RETRACT, False)
        return self._finish(goal, self.stepper.outputs(), self.state if state is None
                            else state, ABORTED, why)


__all__ = ['BATTERY_SOURCES', 'contact_position_m', 'CrimpResult', 'Goal', 'IDEAL',
           'make_stepper', 'OwnedLock', 'PACK', 'reference_crimp', 'source_of', 'Tick',
           'TOPIC', 'Twin',
           'TwinError']
