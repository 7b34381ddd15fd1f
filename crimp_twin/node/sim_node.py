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

The class only wires parameters, subscriptions, publishers, timers and the reset
service; the pacing arithmetic lives in ``realtime``, the checks in ``settings`` and the
message conversions in ``convert``.  All callbacks share the node's default (mutually
exclusive) callback group, so the model is never stepped from two threads at once,
whatever executor spins the node.
"""

import contextlib
import math
import sys
import threading
import time

from rcl_interfaces.msg import (FloatingPointRange, ParameterDescriptor, ParameterType,
                                SetParametersResult)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)
from rclpy.timer import TimerInfo
from std_msgs.msg import Bool, Float64
from std_srvs.srv import Trigger

from . import convert, realtime, settings
from .. import streams
from ..config import clip, default_params_file, load_tool
from ..model.params import ParamError
from ..model.simulate import IntegrationError
from ..model.stepper import Stepper

NODE_NAME = 'crimp_twin'
DIAGNOSTICS_PERIOD_S = 1.0
# Diagnostics stay at WARN this long after a rejected input or a jump ahead [s].
WARN_HOLD_S = 5.0
# Rate limit of the warnings about rejected inputs and jumps ahead [s].
WARN_THROTTLE_S = 5.0
# Late ticks in one diagnostics window above this share make the status WARN [%].
LATE_WARN_PERCENT = 1.0
# State-change and reset log lines: at most LOG_BURST per LOG_PERIOD_S, then a count.
LOG_PERIOD_S = 5.0
LOG_BURST = 5
# rclpy (Iron and newer) passes the rmw message info, with the publishers' sequence
# numbers, to a two-argument callback: the node counts the input messages lost with it.
try:
    from rclpy.subscription import Subscription as _Subscription
    WITH_MESSAGE_INFO = hasattr(_Subscription.CallbackType, 'WithMessageInfo')
except (ImportError, AttributeError):
    WITH_MESSAGE_INFO = False

COMMAND_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
# the streams (REP 2003: reliable, as SystemDefaultsQoS; qos_reliability best_effort gives
# qos_profile_sensor_data instead)
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
DOUBLE = ParameterType.PARAMETER_DOUBLE
TYPE_WORDS = {Parameter.Type.DOUBLE: 'number', Parameter.Type.STRING: 'string',
              Parameter.Type.BOOL: 'boolean', Parameter.Type.INTEGER: 'integer'}
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)


def warm_up(tool, connector, voltage_v, cutoff_pressure_pa):
    """Load (or compile) the model's kernels on a throwaway stepper, for a punctual start."""
    stepper = Stepper(tool, connector, voltage_v=voltage_v,
                      cutoff_pressure_pa=cutoff_pressure_pa)
    stepper.set_input(trigger=True)
    stepper.step_until(0.01)
    stepper.set_input(trigger=False, retract=True)
    stepper.step_until(0.02)
    stepper.outputs()


class SimNode(Node):
    """The crimper twin: inputs in, the model stepped on a timer, the streams out."""

    # Count lost input messages (two-argument callbacks with the rmw message info).  The
    # EventsExecutor of the Kilted wheels cannot call such callbacks (SystemError), so a
    # process spinning the node with it turns this off (cli/sim.py --executor events).
    count_lost_inputs = WITH_MESSAGE_INFO

    def __init__(self, node_name=NODE_NAME, **kwargs):
        super().__init__(node_name, **kwargs)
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

    def _declare_parameters(self):
        """Declare and check every parameter; refuse the ones not declared; load the tool."""
        self.recorder = None
        self.stepper = None
        self._timer = self._diag_timer = None
        self._entities = []
        self._active = False
        self.add_pre_set_parameters_callback(self._coerce_parameters)
        path = settings.text('params_file', self._declare('params_file', default_params_file()))
        try:
            self.tool = load_tool(path or None)
        except ParamError as exc:
            raise ParamError("parameter 'params_file': %s" % exc) from None
        tool = self.tool
        limits = settings.limits(tool)
        self.connector = settings.check_connector(
            tool, self._declare('connector', settings.DEFAULT_CONNECTOR))
        self.initial_voltage_v = settings.check_voltage(
            tool, self._declare('initial_voltage_v', tool.battery.nominal_voltage_v, limits))
        self.cutoff_pressure_pa = settings.check_cutoff_bar(
            tool, self._declare('cutoff_pressure_bar',
                                tool.electronics.cutoff_pressure_pa / 1e5, limits))
        self.pacing = settings.check_pacing(
            self._declare('publish_rate_hz', settings.DEFAULT_PUBLISH_RATE_HZ, limits),
            self._declare('real_time_factor', settings.DEFAULT_REAL_TIME_FACTOR, limits),
            self._declare('max_lag_s', settings.DEFAULT_MAX_LAG_S, limits))
        self.storage = settings.check_storage(
            self._declare('record_storage', settings.DEFAULT_STORAGE))
        self.bag_path = settings.text('record_bag', self._declare('record_bag', ''))
        self.reliability = settings.check_reliability(
            self._declare('qos_reliability', settings.DEFAULT_RELIABILITY))
        self.frame_id = settings.text('frame_id', self._declare(
            'frame_id', streams.default_frame_id(self.get_namespace(), self.get_name())))
        # a misspelt -p NAME:=VALUE (or file key) would otherwise be silently ignored
        unknown = sorted(set(self._parameter_overrides) - set(self._parameters))
        if unknown:
            raise ParamError('unknown parameter%s %s (declared: %s)'
                             % ('s' if len(unknown) > 1 else '', ', '.join(map(repr, unknown)),
                                ', '.join(sorted(self._parameters))))
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

    def _configure(self):
        """Open the bag, load and compile the model, create the topics and the service."""
        tool = self.tool
        voltage = self.initial_voltage_v
        # opened before the slow warm-up, so that a bad path is refused at once
        if self.bag_path:
            self.recorder = self._open_bag(self.bag_path, self.storage, voltage)

        self.get_logger().info('loading the model (%s, %s, %.1f V, cutoff %.1f bar)'
                               % (tool.name, self.connector, voltage,
                                  self.cutoff_pressure_pa / 1e5))
        try:
            warm_up(tool, self.connector, voltage, self.cutoff_pressure_pa)
        except Exception as exc:  # noqa: B902  (a valid file whose model cannot run)
            raise ParamError("parameter 'params_file': %s: the model fails in its first "
                             '20 ms (%s: %s)'
                             % (self.get_parameter('params_file').value or default_params_file(),
                                type(exc).__name__, clip(exc))) from None
        self.stepper = Stepper(tool, self.connector, voltage_v=voltage,
                               cutoff_pressure_pa=self.cutoff_pressure_pa)
        self.sample_period_s = self.stepper.sample_period_s
        self._atm_pa = tool.fluid.atmospheric_pressure_pa
        self._sensor_variance = tool.electronics.sensor_noise_pa ** 2

        self.inputs = realtime.InputQueue(self.sample_period_s, voltage_v=voltage)
        self.stats = realtime.TickStats()
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.fault = None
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
        self._last_clock_ns = 0
        self._anchor_stale = True
        self.model_clock = realtime.ModelClock(self.get_clock().now().nanoseconds,
                                               self.stepper.t, self._effective_rtf())
        self._record('write_inputs', self.stepper.t, trigger=False, retract=False,
                     voltage_v=voltage)

        self._make_stream_messages()
        stream = STREAM_QOS if self.reliability == 'reliable' else qos_profile_sensor_data
        pub = self._publisher
        self._pub_pump = pub(convert.FluidPressure, 'pump_pressure', stream)
        self._pub_cyl = pub(convert.FluidPressure, 'cylinder_pressure', stream)
        self._pub_sensor = pub(convert.FluidPressure, 'pressure_sensor', stream)
        self._pub_ram = pub(convert.JointState, 'ram', stream)
        self._pub_motor = pub(convert.JointState, 'motor', stream)
        self._pub_current = pub(Float64, 'motor_current', stream)
        self._pub_energy = pub(Float64, 'energy', stream)
        self._pub_battery = pub(convert.BatteryState, 'battery', stream)
        self._pub_joints = pub(convert.JointState, 'joint_states', stream)
        self._pub_state = pub(convert.String, 'tool_state', STATE_QOS)
        self._pub_diag = pub(convert.DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
        for msg_type, topic, callback in ((Bool, 'trigger', self._on_trigger),
                                          (Bool, 'retract', self._on_retract),
                                          (Float64, 'battery_voltage', self._on_voltage)):
            if self.count_lost_inputs:
                callback = self._counting(callback)
            self._entities.append(self.create_subscription(msg_type, topic, callback,
                                                           COMMAND_QOS))
        self._entities.append(self.create_service(Trigger, '~/reset', self._on_reset))

    def _publisher(self, msg_type, topic, qos):
        publisher = self.create_publisher(msg_type, topic, qos)
        self._entities.append(publisher)
        return publisher

    def _activate(self):
        """Start stepping and publishing; the model carries on from the state it holds."""
        self._active = True
        self._anchor_stale = True  # the model clock restarts at the held model time
        self._diag_steady_ns = self._steady_now_ns()
        self._publish_state(realtime.tool_state(self.stepper.outputs(), self.fault is not None))
        self._timer = self.create_timer(self.pacing.period_s, self._on_tick)
        # diagnostics on the steady clock: reported even while a simulated clock stands
        self._diag_timer = self.create_timer(DIAGNOSTICS_PERIOD_S, self._on_diagnostics,
                                             clock=self._steady)
        self.get_logger().info('ready: %g Hz, real-time factor %g%s, %s streams'
                               % (self.pacing.publish_rate_hz, self.pacing.real_time_factor,
                                  ' (ignored: use_sim_time)' if self._sim_time() else '',
                                  self.reliability))

    def _deactivate(self):
        """Stop the timers: the model holds its state, inputs wait for the next activation."""
        for timer in (self._timer, self._diag_timer):
            self.destroy_timer(timer)
        self._timer = self._diag_timer = None
        self._active = False

    def _cleanup(self):
        """Deactivate, close the bag and drop the model, the topics and the service."""
        if self._active:
            self._deactivate()
        self.stop_recording()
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

    def _declare(self, name, default, limits=None):
        """Declare a parameter of a fixed type (the default's), with its range if it has one."""
        spec = next(s for s in settings.SPECS if s.name == name)
        kind = Parameter.Type.from_parameter_value(default)
        descriptor = ParameterDescriptor(description=spec.description, type=kind.value,
                                         read_only=spec.read_only,
                                         additional_constraints=settings.CONSTRAINTS.get(
                                             name, ''))
        if limits and name in limits:
            low, high = limits[name]
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                                  to_value=float(high))]
        override = self._parameter_overrides.get(name)
        if (kind == Parameter.Type.DOUBLE and override is not None
                and override.type_ == Parameter.Type.INTEGER):
            # -p real_time_factor:=1 means the double 1.0 (rclpy would refuse the type)
            self._parameter_overrides[name] = Parameter(name, kind, float(override.value))
        try:
            return self.declare_parameter(name, default, descriptor).value
        except InvalidParameterTypeException:
            raise ParamError('parameter %r: expected a %s, got %r'
                             % (name, TYPE_WORDS[kind], override.value)) from None
        except InvalidParameterValueException:
            low, high = limits[name]
            raise ParamError('parameter %r: must be a number in [%g, %g], got %r'
                             % (name, low, high, override.value)) from None

    def _coerce_parameters(self, params):
        """``ros2 param set NODE real_time_factor 2`` sets the double 2.0, not an integer."""
        out = []
        for param in params:
            if (param.type_ == Parameter.Type.INTEGER and self.has_parameter(param.name)
                    and self.describe_parameter(param.name).type == DOUBLE):
                param = Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
            out.append(param)
        return out

    def _open_bag(self, path, storage, voltage):
        try:
            from ..bag.errors import BagError
            from ..bag.topics import TOPICS
            from ..bag.writer import BagRecorder, FLUSH_PERIOD_S
        except ImportError as exc:
            raise ParamError("parameter 'record_bag': needs the rosbags package (%s)"
                             % exc) from None
        tool = self.tool
        # bag times are seconds since a whole second of the clock, which converts to and
        # from nanoseconds exactly: the header stamps in the bag are the published ones
        epoch_s = self.get_clock().now().nanoseconds // 10**9
        self._bag_epoch_ns = epoch_s * 10**9
        names = {t.key: self.resolve_topic_name(t.key) for t in TOPICS if t.role != 'meta'}
        metadata = {
            'source': 'crimp_twin sim node %s' % self.get_fully_qualified_name(),
            'tool': tool.name, 'connector': self.connector,
            'params_file': self.get_parameter('params_file').value or default_params_file(),
            'cutoff_pressure_bar': '%g' % (self.cutoff_pressure_pa / 1e5),
            'initial_voltage_v': '%g' % voltage,
            'real_time_factor': '%g' % self._effective_rtf(),
            'use_sim_time': str(self._sim_time()).lower(),
            'stamps': 'node clock of the model state; log time = header stamp',
        }
        try:
            recorder = BagRecorder(path, storage=storage,
                                   atmospheric_pa=tool.fluid.atmospheric_pressure_pa,
                                   epoch_offset_s=float(epoch_s), metadata=metadata,
                                   names=names, flush_period_s=FLUSH_PERIOD_S,
                                   frame_id=self.frame_id, battery=tool.battery)
            recorder.open()
        except BagError as exc:
            raise ParamError("parameter 'record_bag': %s" % exc) from None
        self.get_logger().info('recording to %s (%s)' % (recorder.path, storage))
        return recorder

    def _record(self, method, model_s, *args, **kwargs):
        """Write to the bag at the clock time of model time ``model_s``, if recording."""
        if self.recorder is None:
            return
        t_s = (self.model_clock.clock_ns(model_s) - self._bag_epoch_ns) * 1e-9
        self._record_call(getattr(self.recorder, method), t_s, *args, **kwargs)

    def _record_call(self, func, *args, **kwargs):
        try:
            func(*args, **kwargs)
        except Exception as exc:  # noqa: B902  (rosbags and the file system raise several)
            self.get_logger().error('recording to %s failed, stopped: %s'
                                    % (self.recorder.path, exc))
            self.stop_recording('failed: %s' % exc)

    def stop_recording(self, failure=None):
        """Close the bag under its name, or after ``failure`` leave it marked incomplete."""
        recorder, self.recorder = getattr(self, 'recorder', None), None
        if recorder is None or recorder.closed:
            return
        if failure is not None:
            recorder.abort(failure)
            return
        try:
            recorder.close()
        except Exception as exc:  # noqa: B902
            recorder.abort('failed to close: %s' % exc)
            return
        message = 'recorded %d messages into %s' % (recorder.count, recorder.path)
        if self.context.ok():
            self.get_logger().info(message)
        else:  # after SIGINT: /rosout went with the context
            print('[%s] %s' % (self.get_fully_qualified_name(), message), file=sys.stderr)

    def destroy_node(self):
        """Close the recording (if any), then destroy the node."""
        self.stop_recording()
        return super().destroy_node()

    def _sim_time(self):
        return bool(self.get_parameter('use_sim_time').value)

    def _effective_rtf(self):
        return 1.0 if self._sim_time() else self.pacing.real_time_factor

    # -- inputs -------------------------------------------------------------------------

    def _model_now(self):
        if not self._active:
            return self.stepper.t  # held: applies from the first sample after activation
        return self.model_clock.model_time(self.get_clock().now().nanoseconds)

    def _steady_now_ns(self):
        return self._steady.now().nanoseconds

    def _counting(self, callback):
        """Wrap an input callback to count the messages lost before each one."""
        kind = {self._on_trigger: realtime.TRIGGER, self._on_retract: realtime.RETRACT,
                self._on_voltage: realtime.VOLTAGE}[callback]
        gaps = self.input_gaps[kind]

        def with_info(msg, info):
            gid = info.get('publisher_gid') if isinstance(info, dict) else None
            seq = info.get('publication_sequence_number') if isinstance(info, dict) else None
            if gid is not None and seq and seq < 2**63:  # (0 or 2**64-1: unsupported)
                lost = gaps.see(bytes(gid.get('data', b'')), seq)
                if lost:
                    self._warn_until = time.monotonic() + WARN_HOLD_S
                    self.get_logger().warning(
                        '%d %s message(s) lost before this one (%d in total): the input '
                        'queue overflowed or the network dropped them' % (lost, kind,
                                                                          gaps.lost),
                        throttle_duration_sec=WARN_THROTTLE_S)
            callback(msg)

        return with_info

    def _on_trigger(self, msg):
        self.inputs_received += 1
        self.inputs.put(realtime.TRIGGER, msg.data, self._model_now())

    def _on_retract(self, msg):
        self.inputs_received += 1
        self.inputs.put(realtime.RETRACT, msg.data, self._model_now())

    def _on_voltage(self, msg):
        self.inputs_received += 1
        problem = settings.voltage_problem(self.tool, msg.data)
        if problem is not None:
            self._reject('battery_voltage %s: kept %g V'
                         % (problem, self.inputs.latest[realtime.VOLTAGE]))
            return
        self.inputs.put(realtime.VOLTAGE, msg.data, self._model_now())

    def _reject(self, why):
        self.rejected_inputs += 1
        self.last_rejection = why
        self._warn_until = time.monotonic() + WARN_HOLD_S
        self.get_logger().warning('rejected %s (%d rejected so far)'
                                  % (why, self.rejected_inputs),
                                  throttle_duration_sec=WARN_THROTTLE_S)

    def _apply(self, kind, value):
        if kind == realtime.TRIGGER:
            if value and not self._applied_trigger:
                self._press_energy_j = self.stepper.outputs()['energy_j']
                self._press_stamp_ns = self.model_clock.clock_ns(self.stepper.t)
            self._applied_trigger = value
            self.stepper.set_input(trigger=value)
        elif kind == realtime.RETRACT:
            self.stepper.set_input(retract=value)
        else:
            self.stepper.set_input(voltage_v=value)
        # the input kinds are write_inputs' keywords; it applies from the next sample on
        self._record('write_inputs', self.stepper.t, **{kind: value})

    # -- the real-time loop -------------------------------------------------------------

    def _on_tick(self, info: TimerInfo = None):
        clock_ns = self.get_clock().now().nanoseconds
        if clock_ns <= 0:
            return  # use_sim_time and no /clock yet
        if self._anchor_stale or clock_ns < self._last_clock_ns:
            # first tick, clock source switched or the clock jumped back: carry on from here
            self.model_clock.restart(clock_ns, self.stepper.t, self._effective_rtf())
            self._anchor_stale = False
            lateness_s = 0.0
        elif info is not None:
            lateness_s = max(0.0, (clock_ns - info.expected_call_time.nanoseconds) * 1e-9)
        else:
            lateness_s = 0.0
        self._last_clock_ns = clock_ns
        ts = self.sample_period_s
        target = self.model_clock.model_time(clock_ns)
        backlog = target - self.stepper.t
        skipped = 0.0
        if backlog > self.pacing.max_lag_s:
            skipped = backlog
            self.stepper.skip_to(target)
            self._warn_until = time.monotonic() + WARN_HOLD_S
            self.get_logger().warning(
                'model %.0f ms behind the clock (max_lag_s %g): jumped ahead, state held'
                % (1e3 * backlog, self.pacing.max_lag_s), throttle_duration_sec=WARN_THROTTLE_S)
        events = self.inputs.pop_all()
        if self.fault is None:
            try:
                budget = int(math.ceil(self.pacing.max_lag_s / ts)) + 1
                # a change never acts on a sample already published: one that arrived
                # within the sample the last tick published applies from the next one
                earliest = self._published_t + ts
                for t_event, kind, value in events:
                    budget -= self.stepper.step_until(max(t_event, earliest) - ts,
                                                      max_samples=max(budget, 0))
                    self._apply(kind, value)
                self.stepper.step_until(target - ts, max_samples=max(budget, 0))
            except IntegrationError as exc:
                self._enter_fault(exc)
        if self.fault is not None:
            for _, kind, value in events:
                self._apply(kind, value)
            self.stepper.skip_to(target)
        reached = self.stepper.t > target - ts - 1e-9
        # the lag: how far the model's time trails the clock once the tick has stepped
        lag = self.model_clock.model_time(self.get_clock().now().nanoseconds) - self.stepper.t
        self.stats.record(lateness_s=lateness_s, period_s=self.pacing.period_s,
                          reached=reached, lag_s=max(lag, 0.0), backlog_s=max(backlog, 0.0),
                          skipped_s=skipped)
        out = self.stepper.outputs()
        self.outputs = out  # the latest outputs, for readers in other threads (tests)
        self._published_t = out['t']
        if self.fault is None:  # the state of a failed integration is no crimp
            self._note_crimp(out)
        state = realtime.tool_state(out, self.fault is not None)
        if self.fault is None:
            self._publish_streams(out)
            self._record('write_outputs', out['t'], dict(out, tool_state=state))
        self._publish_state(state)

    def _enter_fault(self, exc):
        self.fault = str(exc)
        self.get_logger().error('model failed, FAULT until ~/reset: %s' % exc)

    def _note_crimp(self, out):
        cut = out['cutoff_time_s']
        if cut is None or cut == self._last_cutoff_s:
            return
        self._last_cutoff_s = cut
        start = out['trigger_time_s'] if out['trigger_time_s'] is not None else cut
        record = realtime.CrimpRecord(
            trigger_time_s=start, cutoff_time_s=cut, crimp_time_s=cut - start,
            energy_j=out['energy_j'] - self._press_energy_j)
        self.crimps.append(record)
        self.get_logger().info('cutoff: crimp %d took %.3f s, %.1f J'
                               % (len(self.crimps), record.crimp_time_s, record.energy_j))

    def _make_stream_messages(self):
        reuse = self._reuse = convert.Reused(self.frame_id)
        self._msg_pump = reuse.fluid_pressure()
        self._msg_cyl = reuse.fluid_pressure()
        self._msg_sensor = reuse.fluid_pressure(self._sensor_variance)
        self._msg_ram = reuse.joint_state('ram')
        self._msg_motor = reuse.joint_state('motor')
        self._msg_current = convert.Float64()
        self._msg_energy = convert.Float64()

    def _publish_streams(self, out):
        # the 1 kHz path: messages made once (convert.Reused), one stamp for all
        self._reuse.stamp(self.model_clock.clock_ns(out['t']))
        atm = self._atm_pa
        m = self._msg_pump
        m.fluid_pressure = out['pump_pressure_pa'] + atm
        self._pub_pump.publish(m)
        m = self._msg_cyl
        m.fluid_pressure = out['cylinder_pressure_pa'] + atm
        self._pub_cyl.publish(m)
        m = self._msg_sensor
        m.fluid_pressure = out['sensor_pa'] + atm
        self._pub_sensor.publish(m)
        self._pub_ram.publish(convert.fill_joint(
            self._msg_ram, out['ram_position_m'], out['ram_velocity_m_s'], out['ram_force_n']))
        self._pub_motor.publish(convert.fill_joint(
            self._msg_motor, out['motor_angle_rad'], out['motor_speed_rad_s'],
            out['motor_torque_nm']))
        m = self._msg_current
        m.data = out['motor_current_a']
        self._pub_current.publish(m)
        m = self._msg_energy
        m.data = out['energy_j']
        self._pub_energy.publish(m)
        stamp, frame = self._reuse.time, self.frame_id
        self._pub_battery.publish(convert.battery_state(
            stamp, frame, streams.battery_fields(out, self.tool.battery)))
        self._pub_joints.publish(convert.joint_states(stamp, frame, streams.joint_fields(out)))

    def _log_limited(self, throttle, text):
        held = throttle.allow(time.monotonic())
        if held is not None:
            self.get_logger().info(text + (' (%d similar lines held back)' % held
                                           if held else ''))

    def _publish_state(self, state):
        if state == self.state:
            return
        if self.state is not None:
            self._log_limited(self._log_state, '%s -> %s' % (self.state, state))
        self.state = state
        self._pub_state.publish(convert.string(state))
        self._record('write_state', self.stepper.t, state)

    # -- reset, diagnostics, parameters -------------------------------------------------

    def _on_reset(self, request, response):
        # inputs that arrived before the request act before it: a press queued for the
        # next tick must not run the freshly reset model (it is held, not replayed)
        for _, kind, value in self.inputs.pop_all():
            self._apply(kind, value)
        self.stepper.reset()
        self.fault = None
        self._press_energy_j = 0.0
        self._last_cutoff_s = None
        self._publish_state(realtime.tool_state(self.stepper.outputs()))
        response.success = True
        response.message = 'model reset at model time %.3f s' % self.stepper.t
        self._log_limited(self._log_reset, response.message)
        return response

    def diagnostic_values(self):
        """Return the diagnostics key-value pairs as a dict (also for tests and benches)."""
        total = self.stats.total
        last = self.crimps[-1] if self.crimps else None
        return {
            'state': self.state,
            'model_time_s': float(self.stepper.t),
            'real_time_factor': self._effective_rtf(),
            'use_sim_time': self._sim_time(),
            'publish_rate_hz': self.pacing.publish_rate_hz,
            'missed_periods': total.missed,
            'voltage_v': self.inputs.latest[realtime.VOLTAGE],
            'cutoff_pressure_bar': self.stepper.cutoff_pressure_pa / 1e5,
            'ticks': total.ticks,
            'late_ticks': total.late,
            'late_tick_percent': total.late_percent,
            'lag_mean_ms': 1e3 * total.lag_mean_s,
            'lag_max_ms': 1e3 * total.lag_max_s,
            'backlog_max_ms': 1e3 * total.backlog_max_s,
            'jump_aheads': total.skips,
            'jumped_s': total.skipped_s,
            'inputs_received': self.inputs_received,
            'inputs_lost': sum(g.lost for g in self.input_gaps.values()),
            'inputs_lost_by_topic': ' '.join('%s=%d' % (k, g.lost)
                                             for k, g in self.input_gaps.items()),
            'input_queue_overflows': self.inputs.dropped,
            'rejected_inputs': self.rejected_inputs,
            'last_rejection': self.last_rejection,
            'crimps': len(self.crimps),
            'last_crimp_time_s': last.crimp_time_s if last else None,
            'last_crimp_energy_j': last.energy_j if last else None,
            'last_press_stamp_ns': self._press_stamp_ns,
            'fault': self.fault or '',
        }

    def _on_diagnostics(self):
        if self.recorder is not None:  # also while no message is written (FAULT, no /clock)
            self._record_call(self.recorder.flush)
        window = self.stats.roll_window()
        steady_ns = self._steady_now_ns()
        elapsed_s = max((steady_ns - self._diag_steady_ns) * 1e-9, 1e-9)
        self._diag_steady_ns = steady_ns
        values = self.diagnostic_values()
        # what the timer achieved, per second of steady time, next to its set point
        values['achieved_rate_hz'] = window.ticks / elapsed_s
        values['window_missed_periods'] = window.missed
        values['window_late_tick_percent'] = window.late_percent
        values['window_lag_max_ms'] = 1e3 * window.lag_max_s
        missed_share = 100.0 * window.missed / max(window.ticks + window.missed, 1)
        clock_ns = self.get_clock().now().nanoseconds
        if self.fault is not None:
            level, message = convert.ERROR, 'FAULT: %s' % self.fault
        elif self._sim_time() and (clock_ns <= 0 or window.ticks == 0):
            level, message = convert.WARN, (
                'use_sim_time: no /clock received, the model waits' if clock_ns <= 0 else
                'use_sim_time: /clock stands at %.3f s, the model waits' % (clock_ns * 1e-9))
        elif time.monotonic() < self._warn_until and self.last_rejection:
            level, message = convert.WARN, 'rejected %s' % self.last_rejection
        elif (time.monotonic() < self._warn_until or window.late_percent > LATE_WARN_PERCENT
              or missed_share > LATE_WARN_PERCENT):
            level, message = convert.WARN, (
                '%.1f %% late ticks, %d missed periods (%.0f of %g Hz), %d jumps ahead '
                '(%.3f s), %d inputs lost' % (
                    window.late_percent, window.missed, values['achieved_rate_hz'],
                    self.pacing.publish_rate_hz, window.skips, window.skipped_s,
                    values['inputs_lost']))
        else:
            level, message = convert.OK, 'running, %s' % self.state
        self._pub_diag.publish(convert.diagnostics(
            self.get_clock().now().to_msg(), name='%s: real-time model'
            % self.get_fully_qualified_name(), hardware_id=self.tool.name, level=level,
            message=message, values=values))

    def _check_parameters(self, params):
        changes = {p.name: p.value for p in params}
        pacing = {name: changes.get(name, getattr(self.pacing, name))
                  for name in settings.PACING}
        try:
            settings.check_pacing(**pacing)
            if 'cutoff_pressure_bar' in changes:
                settings.check_cutoff_bar(self.tool, changes['cutoff_pressure_bar'])
                if self.recorder is not None:
                    raise ParamError('parameter %r: not while recording to %s (its metadata '
                                     'holds the set point)'
                                     % ('cutoff_pressure_bar', self.recorder.path))
        except ParamError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params):
        names = {p.name for p in params}
        if 'cutoff_pressure_bar' in names:
            self.cutoff_pressure_pa = settings.check_cutoff_bar(
                self.tool, self.get_parameter('cutoff_pressure_bar').value)
            if self.stepper is not None:  # else configure builds the stepper with it
                self.stepper.set_cutoff(self.cutoff_pressure_pa)
            self.get_logger().info('cutoff set point %.1f bar from the next sample on'
                                   % (self.cutoff_pressure_pa / 1e5))
        if names & set(settings.PACING):
            old = self.pacing
            self.pacing = settings.check_pacing(
                **{n: self.get_parameter(n).value for n in settings.PACING})
            if self.pacing.publish_rate_hz != old.publish_rate_hz and self._timer is not None:
                self.destroy_timer(self._timer)
                self._timer = self.create_timer(self.pacing.period_s, self._on_tick)
            if self.pacing.real_time_factor != old.real_time_factor and self.stepper is not None:
                self.model_clock.rebase(self.get_clock().now().nanoseconds,
                                        self._effective_rtf())
        if 'use_sim_time' in names:
            self._anchor_stale = True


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
