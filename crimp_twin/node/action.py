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

The goal's state machine is the twin's (``Twin.start_goal``, driven by each
``Twin.advance``); ``CrimpActionServer`` is the ROS side: the goal, cancel and execute
callbacks in a callback group of their own (the goal callback under the node's model
lock, as it asks the twin), the feedback of each tick, and the result.  A result is
delivered on the executor, whatever thread ended the goal (the tick thread, a reset, a
deactivate): it is queued and a guard condition wakes the executor, which resolves the
execute callback's future.
"""

import collections
import ctypes
import dataclasses
import glob
import importlib.util
import os

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.task import Future

from . import settings
from ..model.params import ParamError
from ..twin.core import ABORTED, CANCELLED, CLOSED_TOLERANCE_M, HOME_TOLERANCE_M, TwinError

__all__ = ['ABORTED', 'CANCELLED', 'CLOSED_TOLERANCE_M', 'CrimpActionServer',
           'HOME_TOLERANCE_M', 'load_interfaces']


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
    try:  # (a package of its own, built by colcon: optional, found where it is installed)
        from crimp_twin_interfaces.action import Crimp
        from crimp_twin_interfaces.msg import Float64Stamped
    except ImportError:
        return None
    return Crimp, Float64Stamped


class CrimpActionServer:
    """Serve ``~/crimp`` (crimp_twin_interfaces/action/Crimp) beside the topics."""

    def __init__(self, node):
        self.node = node
        self.interfaces = None
        self.server = None
        self.handle = None  # the running goal's handle, once its execute callback runs
        self._goal = self._future = None  # the twin's goal and its result's future
        self._unclaimed = None  # the future of a goal that ended before it was executed
        self._ready = collections.deque()  # (future, result) for the executor to resolve
        self._wake = None

    def make(self):
        """Create the action server and the stamped-stream types, where they are installed."""
        node = self.node
        self.interfaces = load_interfaces()
        if self.interfaces is None:
            node.get_logger().warning(
                'crimp_twin_interfaces is not installed: no ~/crimp action and no stamped '
                'current and energy (build it: make build, or colcon build --base-paths '
                '. crimp_twin_interfaces, and source install/setup.bash)')
            return
        group = MutuallyExclusiveCallbackGroup()
        self._wake = node.create_guard_condition(self._resolve, callback_group=group)
        self.server = ActionServer(
            node, self.interfaces[0], '~/crimp', execute_callback=self._execute,
            goal_callback=node.locked(self._on_goal), cancel_callback=self._on_cancel,
            callback_group=group)

    def destroy(self, why):
        """End a running goal (under the model lock) and destroy the server."""
        self.abort(why)
        self._resolve()  # (at teardown the executor may spin no more: resolved here)
        server, self.server = self.server, None
        if server is not None:
            server.destroy()
        wake, self._wake = self._wake, None
        if wake is not None:
            self.node.destroy_guard_condition(wake)

    # -- the action server's callbacks (their own callback group) ------------------------

    def _problem(self, request):
        """Return why a goal cannot run now, or None; and the set points it asks for."""
        node = self.node
        twin, params = node.twin, node.params
        if not node.active:
            return 'the node is not active', None, None
        if twin.goal is not None:
            return 'a goal is running (one goal at a time)', None, None
        if node.diagnostics.check_duplicate_name():
            return ('another node is named %s on this ROS graph: both would execute this '
                    'goal, so neither does while the name is shared (give each its own '
                    'namespace)' % node.get_fully_qualified_name(), None, None)
        problem = twin.goal_problem()
        if problem is not None:
            return problem, None, None
        connector = request.connector
        if connector and connector != params.connector:
            if connector not in params.tool.connectors:
                return ('unknown connector %r (known: %s)'
                        % (connector, ', '.join(sorted(params.tool.connectors))), None, None)
            return ('this twin crimps %r (parameter connector, its die set); %r needs a '
                    'twin started with connector:=%s' % (params.connector, connector,
                                                         connector), None, None)
        voltage = None
        if request.voltage_v != 0.0:
            problem = settings.goal_voltage_problem(params.tool, request.voltage_v)
            if problem is not None:
                return 'voltage_v %s' % problem, None, None
            voltage = float(request.voltage_v)
        cutoff = None
        if request.cutoff_pressure_pa != 0.0:
            try:
                cutoff = settings.check_cutoff_pa(params.tool, request.cutoff_pressure_pa,
                                                  params.connector)
            except ParamError as exc:
                return str(exc), None, None
            if node.recording.recorder is not None:
                return ('cutoff_pressure_pa: not while recording to %s (its metadata holds '
                        'the set point)' % node.recording.recorder.path, None, None)
        return None, cutoff, voltage

    def _on_goal(self, request):
        node = self.node
        problem, cutoff, voltage = self._problem(request)
        if problem is None:
            try:
                self._goal = node.twin.start_goal(hold_closed=request.hold_closed,
                                                  cutoff_pa=cutoff, voltage_v=voltage)
            except TwinError as exc:
                problem = str(exc)
        if problem is not None:
            node.input_topics.reject('~/crimp goal: %s' % problem)
            return GoalResponse.REJECT
        self._future, self._unclaimed = Future(), None
        node.get_logger().info('~/crimp goal accepted (%s%s%s)' % (
            node.params.connector, '' if voltage is None else ', %g V' % voltage,
            '' if cutoff is None else ', cutoff %g bar' % (cutoff / 1e5)))
        return GoalResponse.ACCEPT

    def _on_cancel(self, goal_handle):
        if self.handle is None or self.handle is not goal_handle:
            return CancelResponse.REJECT
        return CancelResponse.ACCEPT  # the tick releases the trigger and retracts

    async def _execute(self, goal_handle):
        with self.node.lock:
            goal, future = self._goal, self._future
            if goal is None or goal.claimed or goal is not self.node.twin.goal:
                # ended between acceptance and execution (reset, deactivate)
                future, self._unclaimed = self._unclaimed, None
            else:
                goal.claimed = True
                self.handle = goal_handle
        if future is None:
            goal_handle.abort()
            return self.interfaces[0].Result(success=False, outcome=ABORTED,
                                             reason='ended before it started')
        outcome, result = await future
        if outcome == CANCELLED and goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif result.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result

    # -- driven by the tick and the transitions (under the model lock) -------------------

    def before_tick(self):
        """Hand the twin a cancel the server took for the running goal."""
        goal = self.node.twin.goal
        if goal is not None and self.handle is not None and self.handle.is_cancel_requested:
            goal.cancel_requested = True

    def after_tick(self, tick):
        """Send the tick's feedback and the result of a goal that ended in it."""
        if tick.feedback is not None and self.handle is not None:
            self.handle.publish_feedback(self.interfaces[0].Feedback(**tick.feedback))
        if tick.result is not None:
            self.deliver(tick.result)

    def deliver(self, result):
        """Queue the result of the goal that ended for the executor (which resolves it)."""
        future, claimed = self._future, self.handle is not None
        self._goal = self._future = self.handle = None
        if future is None:
            return
        if not claimed:
            self._unclaimed = future  # its execute callback, when it runs, returns it
        self._ready.append((future, self.interfaces[0].Result(**dataclasses.asdict(result))))
        if self._wake is not None:
            self._wake.trigger()  # (thread-safe: the executor wakes and resolves it)

    def _resolve(self):
        """Resolve the futures of the ended goals (on the executor)."""
        while self._ready:
            future, result = self._ready.popleft()
            future.set_result((result.outcome, result))
        executor = self.node.executor
        if executor is not None:
            executor.wake()  # the execute callback resumes at the executor's next turn

    def abort(self, why):
        """End a goal the tick can no longer drive (reset, deactivate, shutdown)."""
        twin = self.node.twin
        if twin is None:
            return
        result = twin.abort_goal(why, state=self.node.streams.state or '')
        if result is not None:
            self.deliver(result)
