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
``validate --live``: feed recorded inputs to a running sim node over DDS, record its outputs.

The client finds the node by its latched ``tool_state``, reads its ``real_time_factor``,
releases both triggers and calls ``~/reset``, so the node starts from rest.  It then
publishes the recorded input changes at their recorded times divided by the factor,
and keeps every output the node publishes.  Stamped outputs keep their header stamps.
``motor_current`` and ``energy`` have no header: each takes the stamp of the stamped
message the node sent just before it in the same tick, matched by DDS source timestamps.
The node's time axis starts at the press as the node applied it (``last_press_stamp_ns``
in its diagnostics: the sample the press took effect in, which starts at most one
sample before its arrival, and arrives after the publication by the delivery and the
node's callback) and is scaled by the factor back to model
seconds, so it lines up with the recording's.  This module is a shell: it returns plain
arrays, and ``crimp_twin.bag.compare`` does the comparison.
"""

import dataclasses
import math
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rcl_interfaces.srv import GetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Bool, Float64, String
from std_srvs.srv import Trigger

from .sim_node import COMMAND_QOS, DIAGNOSTICS_QOS, NODE_NAME, STATE_QOS
from ..streams import ToolState

# signal name -> (node topic, message type); what the comparison can use
STREAMS = {
    'ram_position': ('ram', JointState),
    'cylinder_pressure': ('cylinder_pressure', FluidPressure),
    'pump_pressure': ('pump_pressure', FluidPressure),
    'sensor_pressure': ('pressure_sensor', FluidPressure),
    'motor_current': ('motor_current', Float64),
    'energy': ('energy', Float64),
}
# Outputs recorded after the last recorded sample, so the twin covers it [clock s].
TAIL_S = 0.1
POLL_S = 0.002


class LiveError(Exception):
    """The live run is not possible: no node, a refused reset, ... (one line, exit 2)."""


@dataclasses.dataclass
class LiveRun:
    """What the node published during a live run, on the node's clock."""

    node: str
    connector: str
    real_time_factor: float
    publish_rate_hz: float
    published_ns: int      # clock time the press was published
    press_ns: int          # stamp of the sample the node applied it in
    series: dict           # signal name -> (stamp_ns int64 array, value array; Pa absolute)
    states: list           # (receive clock ns, tool_state)
    wall_time_s: float
    inputs_sent: int

    def model_seconds(self, stamp_ns):
        """Node stamps [ns] as model seconds since the press."""
        return (np.asarray(stamp_ns, dtype=np.int64) - self.press_ns) * 1e-9 \
            * self.real_time_factor

    def cutoff_after_press_s(self):
        """Model time from the press to the arrival of CUTOFF, nan if none arrived."""
        for t_ns, state in self.states:
            if state == ToolState.CUTOFF and t_ns > self.press_ns:
                return float(self.model_seconds(t_ns))
        return math.nan


class LiveClient(Node):
    """The recording's operator: the node's inputs out, its outputs in."""

    def __init__(self, *, context, namespace='/', node_name=NODE_NAME, signals=None):
        super().__init__('crimp_twin_validate_live', namespace=namespace, context=context)
        self.target = self.get_namespace().rstrip('/') + '/' + node_name
        self.pub = {
            'trigger': self.create_publisher(Bool, 'trigger', COMMAND_QOS),
            'retract': self.create_publisher(Bool, 'retract', COMMAND_QOS),
            'battery_voltage': self.create_publisher(Float64, 'battery_voltage', COMMAND_QOS),
        }
        self.recording = False
        self.stamped = {}   # topic -> [(source ns, header stamp ns, value)]
        self.plain = {}     # topic -> [(source ns, value)]
        self.states = []
        # the wanted streams only, and ram always: it times motor_current and energy
        wanted = set(STREAMS) if signals is None else set(signals) | {'ram_position'}
        for topic, kind in {STREAMS[name] for name in wanted}:
            if kind is Float64:
                self.plain[topic] = []
            else:
                self.stamped[topic] = []
            self.create_subscription(kind, topic, self._keeper(topic, kind),
                                     qos_profile_sensor_data)
        self.create_subscription(String, 'tool_state', self._on_state, STATE_QOS)
        self.diagnostics_name = '%s: real-time model' % self.target
        self.press_stamps = []
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                 DIAGNOSTICS_QOS)
        self.tool_state_topic = self.resolve_topic_name('tool_state')
        self.reset_client = self.create_client(Trigger, self.target + '/reset')
        self.param_client = self.create_client(GetParameters,
                                               self.target + '/get_parameters')
        self.energy_seen = []

    def _keeper(self, topic, kind):
        if kind is Float64:
            def keep(msg, info):
                if topic == 'energy':
                    self.energy_seen.append(msg.data)
                if self.recording:
                    self.plain[topic].append((info['source_timestamp'], msg.data))
        else:
            def keep(msg, info):
                if not self.recording:
                    return
                stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                if kind is JointState:
                    value = msg.position[0] if len(msg.position) else math.nan
                else:
                    value = msg.fluid_pressure
                self.stamped[topic].append((info['source_timestamp'], stamp, value))
        return keep

    def _on_state(self, msg):
        self.states.append((self.get_clock().now().nanoseconds, msg.data))

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name == self.diagnostics_name:
                stamp = [kv.value for kv in status.values if kv.key == 'last_press_stamp_ns']
                if stamp and stamp[0].isdigit():
                    self.press_stamps.append(int(stamp[0]))

    def clock_ns(self):
        return self.get_clock().now().nanoseconds

    def publish(self, key, value):
        kind = Float64 if key == 'battery_voltage' else Bool
        self.pub[key].publish(kind(data=float(value) if kind is Float64 else bool(value)))

    def series(self):
        """Return signal name -> (stamp_ns, values) of what was recorded, by stamp."""
        ticks = sorted((src, stamp) for rows in self.stamped.values() for src, stamp, _ in rows)
        src = np.array([t[0] for t in ticks], dtype=np.int64)
        stamps = np.array([t[1] for t in ticks], dtype=np.int64)
        out = {}
        for name, (topic, kind) in STREAMS.items():
            if topic not in self.plain and topic not in self.stamped:
                continue
            if kind is Float64:
                rows = self.plain[topic]
                if not rows or not src.size:
                    continue
                at = np.array([r[0] for r in rows], dtype=np.int64)
                # the tick of a plain message: the last stamped one sent before it
                idx = np.searchsorted(src, at, side='right') - 1
                ok = idx >= 0
                t = stamps[idx[ok]]
                v = np.array([r[1] for r in rows])[ok]
            else:
                rows = self.stamped[topic]
                if not rows:
                    continue
                t = np.array([r[1] for r in rows], dtype=np.int64)
                v = np.array([r[2] for r in rows])
            t, first = np.unique(t, return_index=True)
            out[name] = (t, v[first])
        return out


def _wait(predicate, timeout_s):
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            return False
        time.sleep(POLL_S)
    return True


def _parameters(client, names, timeout_s):
    if not client.param_client.wait_for_service(timeout_sec=timeout_s):
        raise LiveError('%s: no parameter service (%s/get_parameters)'
                        % (client.target, client.target))
    future = client.param_client.call_async(GetParameters.Request(names=list(names)))
    if not _wait(future.done, timeout_s) or future.result() is None:
        raise LiveError('%s: the parameter service did not answer' % client.target)
    values = [parameter_value_to_python(v) for v in future.result().values]
    if len(values) != len(names):
        raise LiveError('%s: is not a crimp_twin sim node (parameters %s)'
                        % (client.target, ', '.join(names)))
    return dict(zip(names, values))


def run_live(events, *, end_s, context, namespace='/', node_name=NODE_NAME,
             timeout_s=10.0, signals=None):
    """
    Feed input changes to a running sim node and record its outputs.

    Parameters
    ----------
    events : list of (float, str, value)
        Model seconds since the start of the run, input key ('trigger', 'retract',
        'battery_voltage') and value; the first ones (at 0) are the initial inputs.
    end_s : float
        Model seconds since the start to keep recording for.
    context : rclpy.Context
        An initialised context of the caller's.
    namespace : str
        The sim node's namespace (its topics are relative to it).
    node_name : str
        The sim node's name (for ``~/reset`` and its parameters).
    timeout_s : float
        How long to wait for the node and each of its answers [s].
    signals : iterable of str, optional
        Signal names (``STREAMS`` keys) to record (default: all).

    Returns
    -------
    LiveRun

    """
    client = LiveClient(context=context, namespace=namespace, node_name=node_name,
                        signals=signals)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(client)
    spinning = threading.Event()
    spinning.set()

    def spin():
        # spin until told to stop, then let the executor shut down from here: shutting it
        # down while its spin() ran raced a task's guard condition (AttributeError in the
        # spinning thread, seen once in a test run)
        while spinning.is_set() and context.ok():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    try:
        if not _wait(lambda: client.states, timeout_s):
            found = client.count_publishers(client.tool_state_topic)
            raise LiveError('no sim node answered on %s within %g s (%s)'
                            % (client.tool_state_topic, timeout_s,
                               'a publisher was found, but sent no state' if found else
                               'no publisher; check ROS_DOMAIN_ID and the namespace'))
        found = client.count_publishers(client.tool_state_topic)
        if found > 1:
            raise LiveError('%d nodes publish %s: the inputs would drive them all; give each '
                            'its own namespace' % (found, client.tool_state_topic))
        params = _parameters(client, ('real_time_factor', 'use_sim_time', 'connector',
                                      'publish_rate_hz'), timeout_s)
        if params['use_sim_time']:
            raise LiveError('%s runs under use_sim_time: --live needs it on the system clock'
                            % client.target)
        rtf = float(params['real_time_factor'])
        if not _wait(lambda: all(p.get_subscription_count() > 0 for p in client.pub.values()),
                     timeout_s):
            raise LiveError('%s: its trigger, retract and battery_voltage subscriptions did '
                            'not match' % client.target)
        # the initial inputs, then a reset: the node starts from rest at zero energy
        initial = [(key, value) for t, key, value in events if t <= 0.0]
        for key, value in initial:
            client.publish(key, value)
        if not _wait(lambda: client.states[-1][1] == ToolState.IDLE, timeout_s):
            raise LiveError('%s: tool_state is %s, not IDLE, with the triggers released'
                            % (client.target, client.states[-1][1]))
        if not client.reset_client.wait_for_service(timeout_sec=timeout_s):
            raise LiveError('%s: no reset service' % client.target)
        reset_ns = client.clock_ns()
        future = client.reset_client.call_async(Trigger.Request())
        if not _wait(future.done, timeout_s) or not future.result().success:
            raise LiveError('%s/reset failed' % client.target)
        n = len(client.energy_seen)
        if not _wait(lambda: len(client.energy_seen) > n and client.energy_seen[-1] == 0.0,
                     timeout_s):
            raise LiveError('%s: no energy reading after the reset' % client.target)

        client.recording = True
        start = time.monotonic()
        published_ns = None
        sent = 0
        for t, key, value in events:
            if t <= 0.0:
                continue
            delay = start + t / rtf - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            if key == 'trigger' and value and published_ns is None:
                published_ns = client.clock_ns()
            client.publish(key, value)
            sent += 1
        delay = start + end_s / rtf + TAIL_S - time.monotonic()
        if delay > 0.0:
            time.sleep(delay)
        client.recording = False
        wall = time.monotonic() - start
        if published_ns is None:
            raise LiveError('the recording never presses the trigger')
        # the node reports the press in its next diagnostics (about 1 Hz)
        if not _wait(lambda: any(s > reset_ns for s in client.press_stamps), timeout_s):
            raise LiveError('%s: no press in its diagnostics (last_press_stamp_ns)'
                            % client.target)
        press_ns = next(s for s in client.press_stamps if s > reset_ns)
        return LiveRun(node=client.target, connector=str(params['connector']),
                       real_time_factor=rtf, publish_rate_hz=float(params['publish_rate_hz']),
                       published_ns=published_ns, press_ns=press_ns, series=client.series(),
                       states=list(client.states), wall_time_s=wall,
                       inputs_sent=sent + len(initial))
    finally:
        client.recording = False
        # leave the tool at rest, also after an error or Ctrl-C: both triggers released
        client.publish('trigger', False)
        client.publish('retract', False)
        time.sleep(0.05)  # let the reliable writers deliver before they go
        spinning.clear()
        spinner.join(timeout=5.0)
        executor.shutdown(timeout_sec=5.0)
        client.destroy_node()
