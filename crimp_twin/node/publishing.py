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
The node's output streams and tool state: publishers, reused messages, publishing.

A mixin of ``SimNode``: the message conversions live in ``convert``.
"""

import time

from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import Float64

from . import convert
from .interface import STREAM_QOS
from .. import streams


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
        # tool_state and /diagnostics exist from the start of loading (loading.py)

    def _publisher(self, msg_type, topic, qos):
        publisher = self.create_publisher(msg_type, topic, qos)
        self._entities.append(publisher)
        return publisher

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
