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
The ``crimp_twin`` node: the crimper model as a live ROS component.

The class only composes its parts and takes the three wiring steps; each part is a mixin
in a module of its own: ``parameters`` (declaration and checked changes), ``recording``
(the optional bag), ``loading`` (LOADING and diagnostics while the model loads),
``publishing`` (the output streams and the tool state), ``inputs`` (trigger, retract,
voltage), ``tick`` (the real-time loop, faults and ``~/reset``), ``diagnostics`` and
``action`` (the ``~/crimp`` action, driven from the tick).  The pacing arithmetic lives in
``realtime``, the tick thread in ``ticker``, the checks in ``settings`` and the message
conversions in ``convert``.  On the system clock the tick runs in a thread of its own,
under ``use_sim_time`` on the executor's timer; either way the tick and every callback
that touches the model hold the node's model lock, so the model is never stepped from two
threads at once, whatever executor spins the node.
"""

import contextlib
import math
import threading

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger

from . import clock_guard, ticker
from .action import CrimpActionMixin
from .battery import BatteryMixin
from .diagnostics import DIAGNOSTICS_PERIOD_S, DiagnosticsMixin, LATE_WARN_PERCENT
from .faults import FaultInjectionMixin
from .inputs import InputsMixin
from .interface import (COMMAND_QOS, DIAGNOSTICS_QOS, LOG_BURST, LOG_PERIOD_S, NODE_NAME,
                        SERVICE_QOS, STATE_QOS, STREAM_QOS, WARN_HOLD_S, WARN_THROTTLE_S,
                        WITH_MESSAGE_INFO)
from .loading import LoadingMixin
from .parameters import NODE_OPTIONS, override_errors, ParametersMixin, ros_arguments
from .publishing import PublishingMixin
from .recording import RecordingMixin
from .tick import TickMixin
from ..config import clip, default_params_file
from ..model.params import ParamError
from ..model.stepper import Stepper
from ..twin import realtime
from ..twin.heat import PackHeat

# the node's names, as before the split into modules (importers use them from here)
__all__ = ['COMMAND_QOS', 'DIAGNOSTICS_PERIOD_S', 'DIAGNOSTICS_QOS', 'LATE_WARN_PERCENT',
           'LOG_BURST', 'LOG_PERIOD_S', 'NODE_NAME', 'running', 'SimNode', 'STATE_QOS',
           'STREAM_QOS', 'warm_up', 'WARN_HOLD_S', 'WARN_THROTTLE_S', 'WITH_MESSAGE_INFO']


def warm_up(tool, connector, voltage_v, cutoff_pressure_pa, battery=None):
    """Load (or compile) the model's kernels on a throwaway stepper, for a punctual start."""
    stepper = Stepper(tool, connector, voltage_v=voltage_v,
                      cutoff_pressure_pa=cutoff_pressure_pa, battery=battery)
    stepper.set_input(trigger=True)
    stepper.step_until(0.01)
    stepper.set_input(trigger=False, retract=True)
    stepper.step_until(0.02)
    stepper.outputs()


class SimNode(ParametersMixin, RecordingMixin, LoadingMixin, PublishingMixin, InputsMixin,
              TickMixin, DiagnosticsMixin, CrimpActionMixin, FaultInjectionMixin,
              BatteryMixin, Node):
    """The crimper twin: inputs in, the model stepped on a timer, the streams out."""

    # Count lost input messages (two-argument callbacks with the rmw message info).  The
    # EventsExecutor of the Kilted wheels cannot call such callbacks (SystemError), so a
    # process spinning the node with it turns this off (cli/sim.py --executor events).
    count_lost_inputs = WITH_MESSAGE_INFO

    def __init__(self, node_name=NODE_NAME, **kwargs):
        self._ros_arguments = ros_arguments(kwargs)  # its parameter files
        with override_errors():
            super().__init__(node_name, **NODE_OPTIONS, **kwargs)
        self.clock_guard = clock_guard.guard(self)  # no /clock message ends the node
        try:
            self._declare_parameters()
            self._configure()
            self._activate()
        except BaseException:
            self.stop_recording('the node failed to start')
            self.destroy_node()
            raise

    # -- wiring -------------------------------------------------------------------------
    # Three steps, which the managed node (node/managed.py) takes as lifecycle transitions:
    # parameters (node creation), model and interfaces (configure), timers (activate).

    def _configure(self):
        """Open the bag, load and compile the model, create the topics and the service."""
        tool = self.tool
        voltage = self.initial_voltage_v
        # opened before the slow warm-up, so that a bad path is refused at once
        if self.bag_path:
            self.recorder = self._open_bag(self.bag_path, self.storage, voltage)

        self._make_status_publishers()  # LOADING and diagnostics at once, while it loads
        self.get_logger().info('loading the model (%s, %s, %.1f V, cutoff %.1f bar)'
                               % (tool.name, self.connector, voltage,
                                  self.cutoff_pressure_pa / 1e5))
        with self._loading():
            try:
                warm_up(tool, self.connector, voltage, self.cutoff_pressure_pa,
                        getattr(self, 'battery', None))
            except Exception as exc:  # noqa: B902  (a valid file whose model cannot run)
                raise ParamError("parameter 'params_file': %s: the model fails in its first "
                                 '20 ms (%s: %s)'
                                 % (self.get_parameter('params_file').value
                                    or default_params_file(), type(exc).__name__,
                                    clip(exc))) from None
        self.stepper = Stepper(tool, self.connector, voltage_v=voltage,
                               cutoff_pressure_pa=self.cutoff_pressure_pa,
                               battery=getattr(self, 'battery', None))
        self.heat = None
        if getattr(self, 'battery', None) is not None:
            self.heat = PackHeat(self.stepper, self.battery, self.ambient_c)
            self.heat.press(self.stepper)  # the tool at the room's temperature
        self.sample_period_s = self.stepper.sample_period_s
        self._atm_pa = tool.fluid.atmospheric_pressure_pa
        self._sensor_variance = tool.electronics.sensor_noise_pa ** 2

        self.inputs = realtime.InputQueue(self.sample_period_s, voltage_v=voltage)
        self.stats = realtime.TickStats()
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.fault = None
        self.tick_errors = 0  # ticks that raised (the tick thread carries on, in FAULT)
        self.state = None
        self.inputs_received = 0
        self.input_gaps = {kind: realtime.SequenceGaps() for kind in realtime.INPUTS}
        self.rejected_inputs = 0
        self.last_rejection = ''
        self.crimps = []
        self.outputs = self.stepper.outputs()
        self._published_t = -math.inf  # model time of the last published sample [s]
        self._applied_trigger = False
        self._press_energy_j = 0.0
        self._press_stamp_ns = None
        self._last_cutoff_s = None
        self._warn_until = 0.0
        self._log_state = realtime.LogThrottle(LOG_PERIOD_S, LOG_BURST)
        self._log_reset = realtime.LogThrottle(LOG_PERIOD_S, LOG_BURST)
        self._diag_steady_ns = self._steady_now_ns()
        self.duplicate_name = False
        self._last_clock_ns = 0
        self._last_steady_ns = self._diag_steady_ns
        self._anchor_stale = True
        self.model_clock = realtime.ModelClock(self.get_clock().now().nanoseconds,
                                               self.stepper.t, self._effective_rtf())
        self._record('write_inputs', self.stepper.t, trigger=False, retract=False,
                     voltage_v=voltage)

        self._make_action()  # first: the stamped streams need its interface package
        self._make_publishers()
        self._make_subscriptions()
        self._entities.append(self.create_service(Trigger, '~/reset',
                                                  self._locked(self._on_reset),
                                                  qos_profile=SERVICE_QOS))
        self._make_fault_service()
        if self.heat is not None:
            self._entities.append(self.create_service(
                Trigger, '~/swap_battery', self._locked(self._on_swap_battery),
                qos_profile=SERVICE_QOS))

    def _activate(self):
        """Start stepping and publishing; the model carries on from the state it holds."""
        self._active = True
        self._anchor_stale = True  # the model clock restarts at the held model time
        self._diag_steady_ns = self._steady_now_ns()
        self._publish_state(realtime.tool_state(self.stepper.outputs(), self.fault is not None))
        # diagnostics on the steady clock: reported even while a simulated clock stands
        self._diag_timer = self.create_timer(DIAGNOSTICS_PERIOD_S, self._on_diagnostics,
                                             clock=self._steady)
        ticker.freeze_heap()  # no 30 ms full collection while it ticks
        self._start_ticking()
        self.get_logger().info('ready: %g Hz, real-time factor %g%s, %s streams, %s'
                               % (self.pacing.publish_rate_hz, self.pacing.real_time_factor,
                                  ' (ignored: use_sim_time)' if self._sim_time() else '',
                                  self.reliability, 'ticking on the node clock (executor '
                                  'timer)' if self._sim_time() else 'tick thread at %s'
                                  % self._ticker.priority))

    def _deactivate(self):
        """Stop ticking: the model holds its state, inputs wait for the next activation."""
        self._stop_ticking()  # (first, and without the model lock: the tick takes it)
        with self._model_lock:
            self._crimp_abort('the node was deactivated')
            self.destroy_timer(self._diag_timer)
            self._diag_timer = None
            self._active = False
        ticker.thaw_heap()

    def _cleanup(self):
        """Deactivate, close the bag and drop the model, the topics and the service."""
        if self._active:
            self._deactivate()
        self.stop_recording()
        self._destroy_action()
        for entity in self._entities:
            if hasattr(entity, 'srv_type'):
                self.destroy_service(entity)
            elif hasattr(entity, 'callback'):
                self.destroy_subscription(entity)
            else:
                self.destroy_publisher(entity)
        self._entities = []
        self.stepper = None
        self.state = None

    def destroy_node(self):
        """Stop ticking, close the recording (if any) and the action server, destroy the node."""
        if getattr(self, '_ticker', None) is not None:
            self._stop_ticking()
        if getattr(self, '_active', False):
            # the heap frozen at activation (ticker.freeze_heap) is the process's: give it
            # back, or every later collection of the process skips what was alive then
            self._active = False
            ticker.thaw_heap()
        self.stop_recording()
        self._destroy_action()
        return super().destroy_node()

    def _steady_now_ns(self):
        # the steady clock's reading without an rclpy Time per call (a tick reads it at
        # 1 kHz): rcl's steady time and time.monotonic_ns are both CLOCK_MONOTONIC
        return self.tick_clocks.steady_ns()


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
