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
The node's ``~/crimp`` action: one crimp as a robot cell asks the tool for it.

A goal presses the advance trigger and ends at the cutoff (success), at a stall or a fault
(no success), or on a cancel: then the trigger is released and the release trigger held
until the ram is home, and the result says ``cancelled``.  One goal at a time: a second one
is rejected, and so is a goal while the topic interface holds the tool (not IDLE, or a
trigger or release trigger held).  While a goal runs the action holds the triggers: a
``trigger`` or ``retract`` message is refused with a reason (counted and reported like any
rejected input), while ``battery_voltage`` keeps working.  The reason for a rejected goal
goes to the log and to the diagnostics (``last_rejection``): the action protocol has no
field for it.

A mixin of ``SimNode``.  The goal, cancel and execute callbacks run in a callback group of
their own and only hand the goal over (the goal callback under the node's model lock, as it
reads the tool's state); the model is driven from the tick (``_crimp_progress``, called at
the end of every tick, in the tick thread or the executor's timer), so the action never
steps the model itself.
"""

import ctypes
import glob
import importlib.util
import os
import threading

from . import settings
from ..model.params import ParamError
from ..twin import realtime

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

CUTOFF, STALL, FAULT, CANCELLED, ABORTED = 'cutoff', 'stall', 'fault', 'cancelled', 'aborted'
# phases of a goal, driven by the tick
START, PRESS, RETRACT, SETTLE = 'start', 'press', 'retract', 'settle'


def load_interfaces():
    """
    Return (Crimp action, Float64Stamped message) of crimp_twin_interfaces, or None.

    Its type support libraries are loaded first from the install tree the Python package
    lies in (``<prefix>/lib``): the rmw layer opens them by name, which needs
    LD_LIBRARY_PATH (``source install/setup.bash``) unless they are loaded already.
    """
    try:
        spec = importlib.util.find_spec('crimp_twin_interfaces')
    except (ImportError, ValueError):
        spec = None
    # (a source checkout's crimp_twin_interfaces/ folder is a namespace package, no more)
    if spec is None or spec.origin is None or not spec.submodule_search_locations:
        return None
    package = list(spec.submodule_search_locations)[0]
    lib = os.path.normpath(os.path.join(package, '..', '..', '..'))
    for path in sorted(glob.glob(os.path.join(lib, 'libcrimp_twin_interfaces__*.so'))):
        try:
            ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
        except OSError:
            pass  # the rmw layer reports what it cannot load
    try:
        from crimp_twin_interfaces.action import Crimp
        from crimp_twin_interfaces.msg import Float64Stamped
    except ImportError:
        return None
    return Crimp, Float64Stamped


class Goal:
    """One accepted goal: its request, phase and what the tick has seen of it."""

    def __init__(self, request, cutoff_pa, voltage_v, future):
        self.request = request
        self.cutoff_pa = cutoff_pa  # None: the node's set point
        self.voltage_v = voltage_v  # None: the voltage in force
        self.voltage_after = None  # the voltage in force after the goal (its own given)
        self.future = future
        self.handle = None  # set by the execute callback; the tick waits for it
        self.phase = START
        self.t_start = self.t_press = self.t_phase = None
        self.pressed = False
        self.peak_pa = 0.0
        self.ref = None  # (t, sensor_pa, ram_m) of the last progress
        self.record = None  # the node's CrimpRecord of this goal's cutoff
        self.cutoff_ram_m = None  # ram position where the press ended [m]
        self.outcome = None
        self.reason = ''
        self.next_feedback_t = -1.0


class CrimpActionMixin:
    """Serve ``~/crimp`` (crimp_twin_interfaces/action/Crimp) beside the topics."""

    # the stall rule (instance attributes may differ, e.g. in a test)
    stall_window_s = STALL_WINDOW_S
    stall_pressure_pa = STALL_PRESSURE_PA
    stall_travel_m = STALL_TRAVEL_M

    def _make_action(self):
        """Create the action server and the stamped-stream types, where they are installed."""
        from rclpy.action import ActionServer
        from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
        self._goal = self._unclaimed = None
        self._goal_lock = threading.Lock()
        self._action_server = None
        self.interfaces = load_interfaces()
        if self.interfaces is None:
            self.get_logger().warning(
                'crimp_twin_interfaces is not installed: no ~/crimp action and no stamped '
                'current and energy (build it: make build, or colcon build --base-paths '
                '. crimp_twin_interfaces, and source install/setup.bash)')
            return
        self._action_server = ActionServer(
            self, self.interfaces[0], '~/crimp', execute_callback=self._execute_crimp,
            goal_callback=self._locked(self._on_crimp_goal),
            cancel_callback=self._on_crimp_cancel,
            callback_group=MutuallyExclusiveCallbackGroup())

    def _destroy_action(self):
        self._crimp_abort('the node is shutting down')
        server, self._action_server = getattr(self, '_action_server', None), None
        if server is not None:
            server.destroy()

    def goal_running(self):
        """Return True while a ``~/crimp`` goal holds the tool."""
        return getattr(self, '_goal', None) is not None

    # -- the action server's callbacks (their own callback group) ------------------------

    def _goal_problem(self, request):
        """Return why a goal cannot run now, or None; and the set points it asks for."""
        if not self._active:
            return 'the node is not active', None, None
        if self._goal is not None:
            return 'a goal is running (one goal at a time)', None, None
        if self._check_duplicate_name():
            return ('another node is named %s on this ROS graph: both would execute this '
                    'goal, so neither does while the name is shared (give each its own '
                    'namespace)' % self.get_fully_qualified_name(), None, None)
        if self.fault is not None:
            return 'the tool is in FAULT (%s): call ~/reset' % self.fault, None, None
        if self.state != realtime.IDLE:
            return 'the tool is %s, not IDLE' % self.state, None, None
        held = [k for k in (realtime.TRIGGER, realtime.RETRACT) if self.inputs.latest[k]]
        if held:
            return ('the %s topic holds the tool (publish false first)'
                    % ' and '.join(held), None, None)
        ram = self.stepper.outputs()['ram_position_m']
        if ram > HOME_TOLERANCE_M:
            return ('the ram is not home (%.2f mm forward: the die is closed); retract first '
                    '(retract topic)' % (ram * 1e3), None, None)
        connector = request.connector
        if connector and connector != self.connector:
            if connector not in self.tool.connectors:
                return ('unknown connector %r (known: %s)'
                        % (connector, ', '.join(sorted(self.tool.connectors))), None, None)
            return ('this twin crimps %r (parameter connector, its die set); %r needs a '
                    'twin started with connector:=%s' % (self.connector, connector, connector),
                    None, None)
        voltage = None
        if request.voltage_v != 0.0:
            problem = settings.goal_voltage_problem(self.tool, request.voltage_v)
            if problem is not None:
                return 'voltage_v %s' % problem, None, None
            voltage = float(request.voltage_v)
        cutoff = None
        if request.cutoff_pressure_pa != 0.0:
            try:
                cutoff = settings.check_cutoff_pa(self.tool, request.cutoff_pressure_pa,
                                                  self.connector)
            except ParamError as exc:
                return str(exc), None, None
            if self.recorder is not None:
                return ('cutoff_pressure_pa: not while recording to %s (its metadata holds '
                        'the set point)' % self.recorder.path, None, None)
        return None, cutoff, voltage

    def _on_crimp_goal(self, request):
        from rclpy.action import GoalResponse
        from rclpy.task import Future
        with self._goal_lock:
            problem, cutoff, voltage = self._goal_problem(request)
            if problem is None:
                self._goal = Goal(request, cutoff, voltage, Future())
        if problem is not None:
            self._reject('~/crimp goal: %s' % problem)
            return GoalResponse.REJECT
        self.get_logger().info('~/crimp goal accepted (%s%s%s)' % (
            self.connector, '' if voltage is None else ', %g V' % voltage,
            '' if cutoff is None else ', cutoff %g bar' % (cutoff / 1e5)))
        return GoalResponse.ACCEPT

    def _on_crimp_cancel(self, goal_handle):
        from rclpy.action import CancelResponse
        goal = self._goal
        if goal is None or goal.handle is not goal_handle:
            return CancelResponse.REJECT
        return CancelResponse.ACCEPT  # the tick releases the trigger and retracts

    async def _execute_crimp(self, goal_handle):
        with self._goal_lock:
            goal = self._goal
            if goal is None or goal.handle is not None:
                # ended between acceptance and execution (reset, deactivate)
                goal, self._unclaimed = self._unclaimed, None
            else:
                goal.handle = goal_handle
        if goal is None:
            goal_handle.abort()
            return self.interfaces[0].Result(success=False, outcome=ABORTED,
                                             reason='ended before it started')
        outcome, result = await goal.future
        if outcome == CANCELLED and goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif result.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result

    # -- driven by the tick (under the model lock) ------------------------------------

    def _press(self, kind, value):
        """Queue an input of the goal to apply from the next sample on."""
        self.inputs.put(kind, value, self.stepper.t)

    def _crimp_progress(self, out, state):
        """Advance the goal, if any, by what this tick published (``out``, ``state``)."""
        goal = self._goal
        if goal is None or goal.handle is None:
            return
        t = out['t']
        if goal.phase == START:
            goal.t_start = goal.t_phase = t
            if goal.cutoff_pa is not None:
                self.stepper.set_cutoff(goal.cutoff_pa)
            if goal.voltage_v is not None:  # for this goal only: restored at its end
                goal.voltage_after = self.inputs.latest[realtime.VOLTAGE]
                self._press(realtime.VOLTAGE, goal.voltage_v)
            self._press(realtime.TRIGGER, True)
            goal.phase = PRESS
            return
        goal.peak_pa = max(goal.peak_pa, out['sensor_pa'])
        if state == realtime.FAULT:
            self._press(realtime.TRIGGER, False)
            self._press(realtime.RETRACT, False)
            self._crimp_finish(goal, out, state, FAULT, 'the model failed: %s' % self.fault)
            return
        cancel = goal.handle.is_cancel_requested
        if goal.phase == PRESS:
            self._crimp_press(goal, out, state, t, cancel)
        elif goal.phase == SETTLE and cancel and out['ram_position_m'] > HOME_TOLERANCE_M:
            self._crimp_retract(goal, t)  # cancelled after the cutoff: open the die
        elif goal.phase == RETRACT and (out['ram_position_m'] <= HOME_TOLERANCE_M
                                        or t - goal.t_phase > RETRACT_LIMIT_S):
            if out['ram_position_m'] > HOME_TOLERANCE_M:
                goal.reason = ('%s; ' % goal.reason if goal.reason else '') + (
                    'the ram is not home after %g s of retract' % RETRACT_LIMIT_S)
            self._press(realtime.RETRACT, False)
            goal.phase, goal.t_phase = SETTLE, t
        elif goal.phase == SETTLE and state == realtime.IDLE and not out['retract']:
            self._crimp_finish(goal, out, state)
            return
        self._crimp_feedback(goal, out, state)

    def _crimp_press(self, goal, out, state, t, cancel):
        if not goal.pressed:
            if not out['trigger']:
                return  # the press applies from the next sample
            goal.pressed = True
            goal.t_press = out['trigger_time_s'] if out['trigger_time_s'] is not None else t
            goal.ref = (t, out['sensor_pa'], out['ram_position_m'])
        if state == realtime.CUTOFF:  # (also if a cancel came with it: the crimp is made)
            last = self.crimps[-1] if self.crimps else None
            if last is not None and last.cutoff_time_s >= goal.t_press - 1e-9:
                goal.record = last
            goal.outcome = CUTOFF
            self._crimp_release(goal, t, retract=cancel or not goal.request.hold_closed)
        elif state == realtime.UNDERVOLTAGE:   # the pack ended the drive (docs/pack.md)
            goal.outcome, goal.reason = ABORTED, (
                'under-voltage cutoff: a cell below %.2f V under load, at %.1f bar'
                % (self.battery.pack.cutoff_cell_voltage_v, out['sensor_pa'] / 1e5))
            self._crimp_release(goal, t, retract=True)
        elif cancel:
            goal.outcome, goal.reason = CANCELLED, 'cancelled before the cutoff'
            self._crimp_release(goal, t, retract=True)
        else:
            t_ref, p_ref, x_ref = goal.ref
            if (out['sensor_pa'] > p_ref + self.stall_pressure_pa
                    or out['ram_position_m'] > x_ref + self.stall_travel_m):
                goal.ref = (t, out['sensor_pa'], out['ram_position_m'])
            elif t - t_ref > self.stall_window_s or t - goal.t_press > PRESS_LIMIT_S:
                goal.outcome = STALL
                goal.reason = (
                    'stall: no cutoff within %g s' % PRESS_LIMIT_S
                    if t - goal.t_press > PRESS_LIMIT_S else
                    'stall: no pressure rise (%.1f bar) nor ram travel (%.2f mm) in %g s, at '
                    '%.1f bar and %.2f mm' % (self.stall_pressure_pa / 1e5,
                                              self.stall_travel_m * 1e3, self.stall_window_s,
                                              out['sensor_pa'] / 1e5,
                                              out['ram_position_m'] * 1e3))
                self._crimp_release(goal, t, retract=True)

    def _crimp_release(self, goal, t, retract):
        """Release the trigger; then retract to home, or wait for IDLE."""
        goal.cutoff_ram_m = self.stepper.outputs()['ram_position_m']
        self._press(realtime.TRIGGER, False)
        if retract:
            self._crimp_retract(goal, t)
        else:
            goal.phase, goal.t_phase = SETTLE, t

    def _crimp_retract(self, goal, t):
        self._press(realtime.RETRACT, True)
        goal.phase, goal.t_phase = RETRACT, t

    def _crimp_feedback(self, goal, out, state):
        # from the press on (before it, the tool still says IDLE)
        if not goal.pressed or out['t'] < goal.next_feedback_t:
            return
        goal.next_feedback_t = out['t'] + FEEDBACK_PERIOD_S
        feedback = self.interfaces[0].Feedback(
            state=state, gauge_pressure_pa=out['sensor_pa'],
            ram_position_m=out['ram_position_m'],
            elapsed_s=round(out['t'] - goal.t_start, ELAPSED_DIGITS),
            energy_j=out['energy_j'] - self._press_energy_j if goal.pressed else 0.0)
        goal.handle.publish_feedback(feedback)

    def _crimp_finish(self, goal, out, state, outcome=None, reason=None):
        """Send the result: restore the node's cutoff set point, free the tool."""
        if outcome is not None:
            goal.outcome, goal.reason = outcome, reason
        if goal.cutoff_pa is not None and self.stepper is not None:
            self.stepper.set_cutoff(self.cutoff_pressure_pa)
        if goal.voltage_after is not None and self.stepper is not None:
            self._press(realtime.VOLTAGE, goal.voltage_after)
        success = goal.outcome == CUTOFF
        closed_m = settings.contact_position_m(self.tool, self.connector) - CLOSED_TOLERANCE_M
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
            energy = out['energy_j'] - self._press_energy_j
            crimp_time = out['t'] - goal.t_press
        else:
            energy = crimp_time = 0.0
        if success and goal.reason:
            goal.reason = 'cutoff reached; ' + goal.reason
        result = self.interfaces[0].Result(
            success=success, outcome=goal.outcome or ABORTED, reason=goal.reason or '',
            energy_j=float(energy), crimp_time_s=float(crimp_time),
            peak_gauge_pressure_pa=float(goal.peak_pa),
            final_ram_position_m=float(out['ram_position_m']), final_state=str(state),
            cutoff_ram_position_m=float(out['ram_position_m'] if goal.cutoff_ram_m is None
                                        else goal.cutoff_ram_m))
        with self._goal_lock:
            self._goal = None
            self._unclaimed = goal if goal.handle is None else None
        self.get_logger().info('~/crimp goal: %s%s, %.3f s, %.1f J' % (
            result.outcome, ' (%s)' % result.reason if result.reason else '',
            result.crimp_time_s, result.energy_j))
        goal.future.set_result((result.outcome, result))
        # the execute callback resumes when the executor next wakes: from the tick thread
        # wake it now, so the result goes out at once (not at the next diagnostics)
        executor = self.executor
        if executor is not None:
            executor.wake()

    def _crimp_abort(self, why):
        """End a goal the tick can no longer drive (reset, deactivate, shutdown)."""
        goal = getattr(self, '_goal', None)
        if goal is None:
            return
        out = self.stepper.outputs() if self.stepper is not None else {
            't': 0.0, 'energy_j': 0.0, 'ram_position_m': 0.0}
        if self.stepper is not None:
            self._press(realtime.TRIGGER, False)
            self._press(realtime.RETRACT, False)
        self._crimp_finish(goal, out, self.state or '', ABORTED, why)
