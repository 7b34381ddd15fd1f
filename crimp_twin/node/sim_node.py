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
The ``crimp_twin`` node: a shell that wires ROS to the ROS-free ``Twin``.

The twin (``crimp_twin.twin``) owns the model, its inputs, faults, heat and the crimp
goal's state machine.  The node owns the rclpy entities and the one model lock and
composes named parts, each in a module of its own and each the one owner of its state:
``Parameters`` (declaration and checked changes), ``Recording`` (the optional bag),
``Streams`` (the output streams and the tool state), ``Inputs`` (trigger, retract,
voltage), ``Ticking`` (the real-time loop), ``Diagnostics``, ``CrimpActionServer``
(``~/crimp``), ``FaultInjection`` (``~/inject_fault``) and ``BatterySwap``
(``~/swap_battery``); ``loading`` says LOADING while the model loads.  The pacing
arithmetic lives in ``twin.realtime``, the tick thread in ``ticker``, the checks in
``settings`` and the message conversions in ``convert``.  On the system clock the tick
runs in a thread of its own, under ``use_sim_time`` on the executor's timer; either way
the tick and every callback, transition and teardown that touches the twin hold the
node's model lock (an ``OwnedLock``: the twin refuses a caller without it), so the model
is never stepped from two threads at once, whatever executor spins the node.
"""

import contextlib
import functools
import threading

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger

from . import clock_guard, loading, ticker
from .action import CrimpActionServer
from .battery import BatterySwap
from .diagnostics import Diagnostics, DIAGNOSTICS_PERIOD_S, LATE_WARN_PERCENT
from .faults import FaultInjection
from .inputs import Inputs
from .interface import (COMMAND_QOS, DIAGNOSTICS_QOS, LOG_BURST, LOG_PERIOD_S, NODE_NAME,
                        SERVICE_QOS, STATE_QOS, STREAM_QOS, WARN_HOLD_S, WARN_THROTTLE_S,
                        WITH_MESSAGE_INFO)
from .parameters import NODE_OPTIONS, override_errors, Parameters, ros_arguments
from .publishing import Streams
from .recording import Recording
from .tick import Ticking
from ..config import clip, default_params_file
from ..model.params import ParamError
from ..twin import core, OwnedLock, Twin

# the node's names, as before the split into modules (importers use them from here)
__all__ = ['COMMAND_QOS', 'DIAGNOSTICS_PERIOD_S', 'DIAGNOSTICS_QOS', 'LATE_WARN_PERCENT',
           'LOG_BURST', 'LOG_PERIOD_S', 'NODE_NAME', 'running', 'SimNode', 'STATE_QOS',
           'STREAM_QOS', 'warm_up', 'WARN_HOLD_S', 'WARN_THROTTLE_S', 'WITH_MESSAGE_INFO']


def warm_up(tool, connector, voltage_v, cutoff_pressure_pa, battery=None, battery_source=None):
    """Load (or compile) the model's kernels on a throwaway stepper, for a punctual start."""
    stepper = core.make_stepper(tool, connector, voltage_v=voltage_v,
                                cutoff_pressure_pa=cutoff_pressure_pa,
                                battery_source=battery_source, battery=battery)
    stepper.set_input(trigger=True)
    stepper.step_until(0.01)
    stepper.set_input(trigger=False, retract=True)
    stepper.step_until(0.02)
    stepper.outputs()


def view(part, name):
    """Return a read-only attribute of the node: ``name`` of its part ``part`` (its owner)."""
    return property(lambda node: getattr(getattr(node, part, None), name, None),
                    doc='%s.%s (read only)' % (part, name))


class SimNode(Node):
    """The crimper twin: inputs in, the model stepped on a timer, the streams out."""

    # Count lost input messages (two-argument callbacks with the rmw message info).  The
    # EventsExecutor of the Kilted wheels cannot call such callbacks (SystemError), so a
    # process spinning the node with it turns this off (cli/sim.py --executor events).
    count_lost_inputs = WITH_MESSAGE_INFO
    # the tick thread's clocks (a test steps its own)
    tick_clocks = ticker.SYSTEM_CLOCKS
    # the goal's stall rule, which the twin reads here (a test may set its own)
    stall_window_s = core.STALL_WINDOW_S
    stall_pressure_pa = core.STALL_PRESSURE_PA
    stall_travel_m = core.STALL_TRAVEL_M

    # what tests, benches and clients read, each from the part that owns it
    stepper, inputs, fault, crimps = (view('twin', n) for n in ('stepper', 'inputs', 'fault',
                                                                'crimps'))
    outputs, heat, sample_period_s = (view('twin', n) for n in ('outputs', 'heat',
                                                                'sample_period_s'))
    model_clock = view('twin', 'clock')
    tool, connector, pacing = (view('params', n) for n in ('tool', 'connector', 'pacing'))
    cutoff_pressure_pa, faults_enabled = view('params', 'cutoff_pressure_pa'), view(
        'params', 'faults_enabled')
    ignored_parameters = view('params', 'ignored_parameters')
    stats, tick_errors = view('ticking', 'stats'), view('ticking', 'errors')
    inputs_received, rejected_inputs = view('input_topics', 'received'), view(
        'input_topics', 'rejected')
    last_rejection, input_gaps = view('input_topics', 'last_rejection'), view(
        'input_topics', 'gaps')
    state, interfaces = view('streams', 'state'), view('action', 'interfaces')
    duplicate_name = view('diagnostics', 'duplicate_name')

    def __init__(self, node_name=NODE_NAME, **kwargs):
        self._ros_arguments = ros_arguments(kwargs)  # its parameter files
        with override_errors():
            super().__init__(node_name, **NODE_OPTIONS, **kwargs)
        try:
            self._make_parts()
            self._configure()
            self._activate()
        except BaseException:
            if getattr(self, 'recording', None) is not None:
                self.recording.stop('the node failed to start')
            self.destroy_node()
            raise

    # -- wiring -------------------------------------------------------------------------
    # Three steps, which the managed node (node/managed.py) takes as lifecycle transitions:
    # parameters (node creation), model and interfaces (configure), timers (activate).

    def _make_parts(self):
        """Create the parts; declare and check the parameters, load the tool."""
        self.lock = OwnedLock()  # the one model lock
        self.twin = None
        self.entities = []  # the rclpy entities of configure (cleanup destroys them)
        self.active = False
        self.steady_clock = Clock(clock_type=ClockType.STEADY_TIME)  # (the diagnostics')
        self.clock_guard = clock_guard.guard(self)  # no /clock message ends the node
        self.recording = Recording(self)
        self.ticking = Ticking(self)
        self.streams = Streams(self)
        self.input_topics = Inputs(self)
        self.diagnostics = Diagnostics(self)
        self.action = CrimpActionServer(self)
        self.fault_injection = FaultInjection(self)
        self.battery_swap = BatterySwap(self)
        self.params = Parameters(self)
        self.params.declare()

    def _configure(self):
        """Open the bag, load and compile the model, create the topics and the services."""
        p = self.params
        tool, voltage = p.tool, p.initial_voltage_v
        # opened before the slow warm-up, so that a bad path is refused at once
        if p.bag_path:
            self.recording.start(p.bag_path, p.storage, voltage)
        self.streams.make_status()  # LOADING and diagnostics at once, while it loads
        pack = self.get_parameter('battery_pack').value
        source = {'pack': 'battery_source pack %s' % pack,
                  'topic': 'battery_source topic, %.1f V at the terminals of %s' % (voltage, pack),
                  'ideal': 'battery_source ideal, %.1f V' % voltage}[p.battery_source]
        self.get_logger().info('loading the model (%s, %s, %s, cutoff %.1f bar)'
                               % (tool.name, p.connector, source, p.cutoff_pressure_pa / 1e5))
        with loading.loading(self):
            try:
                warm_up(tool, p.connector, voltage, p.cutoff_pressure_pa, p.battery_pack,
                        p.battery_source)
            except Exception as exc:  # noqa: B902  (a valid file whose model cannot run)
                raise ParamError("parameter 'params_file': %s: the model fails in its first "
                                 '20 ms (%s: %s)'
                                 % (self.get_parameter('params_file').value
                                    or default_params_file(), type(exc).__name__,
                                    clip(exc))) from None
        with self.lock:
            self.twin = Twin(tool, p.connector, voltage_v=voltage,
                             cutoff_pressure_pa=p.cutoff_pressure_pa,
                             battery=p.battery_pack, battery_source=p.battery_source,
                             ambient_c=p.ambient_c, clock_ns=self.get_clock().now().nanoseconds,
                             rtf=p.effective_rtf(), stall=self, log=self.get_logger(),
                             record=self.recording.record, lock=self.lock)
            self.ticking.configure()
            self.input_topics.configure()
            self.diagnostics.configure()
            self.recording.record('write_inputs', self.twin.t, trigger=False, retract=False,
                                  voltage_v=voltage)
        self.action.make()  # first: the stamped streams need its interface package
        self.streams.make()
        self.input_topics.make()
        self.entities.append(self.create_service(Trigger, '~/reset', self.locked(self._reset),
                                                 qos_profile=SERVICE_QOS))
        self.fault_injection.make()
        self.battery_swap.make()

    def _activate(self):
        """Start stepping and publishing; the model carries on from the state it holds."""
        with self.lock:
            self.active = True
            self.ticking.anchor_stale = True  # the model clock restarts at the held time
            self.streams.publish_state(self.twin.state)
            self.diagnostics.start()
        # the process-wide settings of a ticking node, given back by the last one (ticker)
        ticker.PROCESS.hold(self.params.pacing.period_s)
        self.ticking.start()
        sim_time = self.params.sim_time()
        pacing = self.params.pacing
        self.get_logger().info('ready: %g Hz, real-time factor %g%s, %s streams, %s'
                               % (pacing.publish_rate_hz, pacing.real_time_factor,
                                  ' (ignored: use_sim_time)' if sim_time else '',
                                  self.params.reliability, 'ticking on the node clock '
                                  '(executor timer)' if sim_time else 'tick thread at %s'
                                  % self.ticking.thread.priority))

    def _deactivate(self):
        """Stop ticking: the model holds its state, inputs wait for the next activation."""
        self.ticking.stop()  # (first, and without the model lock: the tick takes it)
        with self.lock:
            self.action.abort('the node was deactivated')
            self.diagnostics.stop()
            self.active = False
        ticker.PROCESS.release()

    def _cleanup(self):
        """Deactivate, close the bag and drop the model, the topics and the services."""
        if self.active:
            self._deactivate()
        self.recording.stop()
        with self.lock:
            self.action.destroy('the node is shutting down')
        for entity in self.entities:
            if hasattr(entity, 'srv_type'):
                self.destroy_service(entity)
            elif hasattr(entity, 'callback'):
                self.destroy_subscription(entity)
            else:
                self.destroy_publisher(entity)
        self.entities = []
        with self.lock:
            self.twin = None
            self.streams.state = None

    def destroy_node(self):
        """Stop ticking, end a goal, close the recording and the action server; destroy."""
        if getattr(self, 'ticking', None) is not None:
            self.ticking.stop()
        if getattr(self, 'active', False):
            self.active = False
            ticker.PROCESS.release()  # (the last node of the process restores its settings)
        if getattr(self, 'action', None) is not None:
            with self.lock:  # (the goal's end touches the twin: under the lock, as all do)
                self.action.destroy('the node is shutting down')
        if getattr(self, 'recording', None) is not None:
            self.recording.stop()  # (detached under the lock, closed without it)
        return super().destroy_node()

    # -- what the parts share -----------------------------------------------------------

    def locked(self, callback):
        """Wrap an executor callback to run under the model lock."""
        lock = self.lock

        @functools.wraps(callback)  # (rclpy reads its signature: with the message info?)
        def with_lock(*args):
            with lock:
                return callback(*args)
        return with_lock

    def goal_running(self):
        """Return True while a ``~/crimp`` goal holds the tool."""
        return self.twin is not None and self.twin.goal is not None

    def diagnostic_values(self):
        """Return the diagnostics key-value pairs as a dict (also for tests and benches)."""
        with self.lock:
            return self.diagnostics.values()

    def _reset(self, request, response):
        """``~/reset``: the model from rest, FAULT cleared, a running goal ended."""
        twin = self.twin
        result = twin.reset()
        self.streams.publish_state(twin.state)
        if result is not None:
            self.action.deliver(result)
        response.success = True
        response.message = 'model reset at model time %.3f s' % twin.t
        self.streams.log_limited(self.streams.log_reset, response.message)
        return response


@contextlib.contextmanager
def running(**node_kwargs):
    """
    Run a ``SimNode`` in a context of its own, spun on a background thread; yield it.

    For in-process use (the live validation test, scripts/make_docs.py): the caller has
    pinned DDS to this host first (``crimp_twin.rosenv``).  ``node_kwargs`` go to
    ``SimNode``; the node, its executor and the context are shut down on exit.
    """
    context = rclpy.Context()
    rclpy.init(context=context)
    node = None
    try:
        node = SimNode(context=context, **node_kwargs)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        thread = threading.Thread(target=executor.spin, daemon=True)
        thread.start()
        try:
            yield node
        finally:
            executor.shutdown(timeout_sec=5.0)
            thread.join(timeout=5.0)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
