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


class Reused:
    """
    The stream messages of a tick, made once and refilled: the node's 1 kHz path.

    Building seven messages per tick (with their headers and stamps) cost about as much
    as publishing them; here every stamped message shares one ``builtin_interfaces/Time``
    (set once per tick with ``stamp``), and a fill sets only the numbers.  rclpy
    serialises a message when it is published, so refilling it afterwards is safe.
    """

    def __init__(self, frame_id, variance=0.0):
        self.time = FluidPressure().header.stamp  # the shared stamp
        self._variance = float(variance)
        self.frame_id = frame_id

    def stamp(self, ns):
        """Set the shared stamp to the clock time ``ns`` [ns]."""
        self.time.sec, self.time.nanosec = divmod(int(ns), 10**9)

    def fluid_pressure(self, variance=0.0):
        """Return a FluidPressure on the shared stamp, to refill with ``fill_pressure``."""
        msg = FluidPressure()
        msg.header.stamp = self.time
        msg.header.frame_id = self.frame_id
        msg.variance = float(variance)
        return msg

    def joint_state(self, name):
        """Return a one-joint JointState on the shared stamp, to refill with ``fill_joint``."""
        return joint_state(self.time, self.frame_id, name, 0.0, 0.0, 0.0)


def fill_joint(msg, position, velocity, effort):
    """Set the one joint of a ``Reused.joint_state`` message in place."""
    msg.position[0] = position
    msg.velocity[0] = velocity
    msg.effort[0] = effort
    return msg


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
