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

A mixin of ``SimNode``: the message conversions live in ``convert``, the streams' CDR
buffers in ``serialized``.
"""

import time

from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import Float64

from . import convert
from .interface import STREAM_QOS
from .serialized import SerializedStreams


class PublishingMixin:
    """Publish the model's outputs as the node's streams."""

    def _make_publishers(self):
        """Create the stream publishers (messages made once)."""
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
        publishers = [self._pub_pump, self._pub_cyl, self._pub_sensor, self._pub_ram,
                      self._pub_motor, self._pub_current, self._pub_energy, self._pub_battery,
                      self._pub_joints]
        # the same two with a header (crimp_twin_interfaces/msg/Float64Stamped), if installed
        if self.interfaces is not None:
            publishers += [pub(self.interfaces[1], topic, stream)
                           for topic in SerializedStreams.STAMPED]
        # in the order of SerializedStreams.fill
        self._stream_publish = [p.publish for p in publishers]
        self._make_temperature_publishers(stream)  # with a pack (node/battery.py)
        # tool_state and /diagnostics exist from the start of loading (loading.py)

    def _publisher(self, msg_type, topic, qos):
        publisher = self.create_publisher(msg_type, topic, qos)
        self._entities.append(publisher)
        return publisher

    def _make_stream_messages(self):
        self._serialized = SerializedStreams(
            self.frame_id, atmospheric_pa=self._atm_pa, sensor_variance=self._sensor_variance,
            battery=self.tool.battery, pack=getattr(self, 'battery', None),
            stamped_type=None if self.interfaces is None else self.interfaces[1])

    def _publish_streams(self, out):
        # the 1 kHz path: CDR buffers made once and patched (serialized.py), one stamp
        stamp_ns = self.model_clock.clock_ns(out['t'])
        for publish, data in zip(self._stream_publish, self._serialized.fill(out, stamp_ns)):
            publish(data)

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
