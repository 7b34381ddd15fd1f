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
The node's output streams and tool state: publishers, pre-serialized messages, publishing.

``Streams`` owns the publishers (``tool_state`` and ``/diagnostics`` from the start of
loading, the streams and, with a pack, the temperatures from configure), the published
state and the log throttles.  The message conversions live in ``convert``, the streams'
CDR buffers in ``serialized``.  With a pack (``battery_source: pack``) the temperatures go
out as sensor_msgs/Temperature in degC (``winding_temperature``, ``oil_temperature``),
stamped as the streams.
"""

import time

from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Temperature
from std_msgs.msg import Float64

from . import convert
from .interface import DIAGNOSTICS_QOS, LOG_BURST, LOG_PERIOD_S, STATE_QOS, STREAM_QOS
from .serialized import SerializedStreams
from .. import streams
from ..twin import realtime

TEMPERATURE_TOPICS = streams.TEMPERATURES


class Streams:
    """Publish the twin's outputs as the node's streams, and its state."""

    def __init__(self, node):
        self.node = node
        self.state = None  # the state published last
        self.pub_state = self.pub_diag = None
        self.serialized = None
        self.stream_publish = []  # in the order of SerializedStreams.fill
        self.temperatures = []
        self.log_state = realtime.LogThrottle(LOG_PERIOD_S, LOG_BURST)
        self.log_reset = realtime.LogThrottle(LOG_PERIOD_S, LOG_BURST)

    def make_status(self):
        """Create the tool_state and diagnostics publishers (before the model loads)."""
        self.pub_state = self.publisher(convert.String, 'tool_state', STATE_QOS)
        self.pub_diag = self.publisher(convert.DiagnosticArray, '/diagnostics',
                                       DIAGNOSTICS_QOS)

    def make(self):
        """Create the stream publishers (messages made once)."""
        node = self.node
        params, twin, interfaces = node.params, node.twin, node.action.interfaces
        tool = params.tool
        self.serialized = SerializedStreams(
            params.frame_id, atmospheric_pa=tool.fluid.atmospheric_pressure_pa,
            sensor_variance=tool.electronics.sensor_noise_pa ** 2, battery=tool.battery,
            pack=params.battery, stamped_type=None if interfaces is None else interfaces[1])
        stream = STREAM_QOS if params.reliability == 'reliable' else qos_profile_sensor_data
        pub = self.publisher
        publishers = [pub(convert.FluidPressure, 'pump_pressure', stream),
                      pub(convert.FluidPressure, 'cylinder_pressure', stream),
                      pub(convert.FluidPressure, 'pressure_sensor', stream),
                      pub(convert.JointState, 'ram', stream),
                      pub(convert.JointState, 'motor', stream),
                      pub(Float64, 'motor_current', stream), pub(Float64, 'energy', stream),
                      pub(convert.BatteryState, 'battery', stream),
                      pub(convert.JointState, 'joint_states', stream)]
        # the same two with a header (crimp_twin_interfaces/msg/Float64Stamped), if installed
        if interfaces is not None:
            publishers += [pub(interfaces[1], topic, stream)
                           for topic in SerializedStreams.STAMPED]
        self.stream_publish = [p.publish for p in publishers]
        self.temperatures = []
        if twin.heat is not None:  # with a pack
            for topic, key in TEMPERATURE_TOPICS:
                msg = Temperature()
                msg.header.frame_id = params.frame_id
                msg.variance = 0.0  # (a model's, not a sensor's)
                self.temperatures.append((pub(Temperature, topic, stream), msg, key))

    def publisher(self, msg_type, topic, qos):
        publisher = self.node.create_publisher(msg_type, topic, qos)
        self.node.entities.append(publisher)
        return publisher

    def publish_tick(self, tick):
        """Publish what a tick of the twin gave: the streams (unless FAULT) and the state."""
        out, node = tick.out, self.node
        if node.twin.fault is None:
            self.publish_streams(out)
            if self.temperatures:
                self.publish_temperatures(out)
            if node.recording.recorder is not None:
                node.recording.record('write_outputs', out['t'],
                                      dict(out, tool_state=str(tick.state)))
        self.publish_state(tick.state)

    def publish_streams(self, out):
        # the 1 kHz path: CDR buffers made once and patched (serialized.py), one stamp
        stamp_ns = self.node.twin.clock.clock_ns(out['t'])
        for publish, data in zip(self.stream_publish, self.serialized.fill(out, stamp_ns)):
            publish(data)

    def publish_temperatures(self, out):
        sec, nsec = divmod(int(self.node.twin.clock.clock_ns(out['t'])), 1_000_000_000)
        for publisher, msg, key in self.temperatures:
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nsec
            msg.temperature = out[key]
            publisher.publish(msg)

    def log_limited(self, throttle, text):
        held = throttle.allow(time.monotonic())
        if held is not None:
            self.node.get_logger().info(text + (' (%d similar lines held back)' % held
                                                if held else ''))

    def say(self, state):
        """Publish ``state`` on tool_state (LOADING, INACTIVE: no model steps)."""
        self.state = state
        self.pub_state.publish(convert.string(state))

    def publish_state(self, state):
        if state == self.state:
            return
        if self.state is not None:
            self.log_limited(self.log_state, '%s -> %s' % (self.state, state))
        self.say(state)
        self.node.recording.record('write_state', self.node.twin.t, str(state))


__all__ = ['Streams', 'TEMPERATURE_TOPICS']
