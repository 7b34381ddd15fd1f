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

"""Messages from stepper outputs and back: the conversions at the ROS edge of the node."""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import BatteryState, FluidPressure, JointState
from std_msgs.msg import Float64, String

from .. import streams

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR


def fluid_pressure(stamp, frame_id, gauge_pa, atmospheric_pa, variance=0.0):
    """Return a FluidPressure: the model's gauge pressure as the absolute Pa it defines."""
    msg = FluidPressure()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.fluid_pressure = float(gauge_pa) + float(atmospheric_pa)
    msg.variance = float(variance)
    return msg


def joint_state(stamp, frame_id, name, position, velocity, effort):
    """Return a one-joint JointState (SI: m or rad, m/s or rad/s, N or N m)."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.name = [name]
    msg.position = [float(position)]
    msg.velocity = [float(velocity)]
    msg.effort = [float(effort)]
    return msg


def joint_states(stamp, frame_id, fields):
    """Return a JointState of several joints from ``streams.joint_fields``."""
    names, position, velocity, effort = fields
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.name = names
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    msg.effort = [float(v) for v in effort]
    return msg


def battery_state(stamp, frame_id, fields):
    """Return a BatteryState from ``streams.battery_fields``."""
    msg = BatteryState(**fields)
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    return msg


def float64(value):
    return Float64(data=float(value))


def stream_messages(out, stamp, frame_id, *, atmospheric_pa, sensor_variance, battery):
    """
    Return the nine stream messages of stepper outputs ``out`` as message objects.

    In ``serialized.SerializedStreams.TOPICS`` order; the object form of what the node
    publishes each tick (it publishes the same content pre-serialised).
    """
    atm = atmospheric_pa
    return [
        fluid_pressure(stamp, frame_id, out['pump_pressure_pa'], atm),
        fluid_pressure(stamp, frame_id, out['cylinder_pressure_pa'], atm),
        fluid_pressure(stamp, frame_id, out['sensor_pa'], atm, sensor_variance),
        joint_state(stamp, frame_id, 'ram', out['ram_position_m'], out['ram_velocity_m_s'],
                    out['ram_force_n']),
        joint_state(stamp, frame_id, 'motor', out['motor_angle_rad'],
                    out['motor_speed_rad_s'], out['motor_torque_nm']),
        float64(out['motor_current_a']),
        float64(out['energy_j']),
        battery_state(stamp, frame_id, streams.battery_fields(out, battery)),
        joint_states(stamp, frame_id, streams.joint_fields(out)),
    ]


def string(value):
    return String(data=str(value))


def diagnostics(stamp, *, name, hardware_id, level, message, values):
    """Return a DiagnosticArray of one status; ``values`` is a {key: value} mapping."""
    status = DiagnosticStatus(level=level, name=name, message=message,
                              hardware_id=hardware_id)
    status.values = [KeyValue(key=str(k), value=_text(v)) for k, v in values.items()]
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [status]
    return msg


def _text(value):
    if isinstance(value, float):
        return '%.6g' % value
    if value is None:
        return ''
    return str(value)
