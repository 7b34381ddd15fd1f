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

"""Messages to and from plain floats: the edge between the twin's arrays and ROS types."""

import math

import numpy as np
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

from . import rosbag2
from .errors import BagError
from .topics import (ADVANCING, CUTOFF, FLOAT64_STAMPED, FLOAT64_STAMPED_DEFINITION, IDLE,
                     RETRACTING)

DISTROS = {
    'humble': Stores.ROS2_HUMBLE,
    'jazzy': Stores.ROS2_JAZZY,
    'kilted': Stores.ROS2_KILTED,
}
# the type store for decoding when the writing distro does not matter (std and sensor msgs)
DEFAULT_DISTRO = rosbag2.DEFAULT_DISTRO
BAG_VERSION = rosbag2.BAG_VERSION

_STORES = {}


def typestore(distro=DEFAULT_DISTRO):
    """Return the (cached) rosbags type store of a ROS 2 distro (humble, jazzy, kilted, ...)."""
    distro = rosbag2.NEAREST_STORE.get(distro, distro)
    if distro not in DISTROS:
        raise BagError('unknown ROS distro %r (expected one of %s)'
                       % (distro, ', '.join(sorted(DISTROS))))
    if distro not in _STORES:
        store = get_typestore(DISTROS[distro])
        # the node's own stamped reading (crimp_twin_interfaces), for bags that hold it
        store.register(get_types_from_msg(FLOAT64_STAMPED_DEFINITION, FLOAT64_STAMPED))
        _STORES[distro] = store
    return _STORES[distro]


def split_ns(t_ns):
    """Split integer nanoseconds into (sec, nanosec)."""
    return int(t_ns // 1_000_000_000), int(t_ns % 1_000_000_000)


def to_ns(t_s):
    """Seconds (float) to integer nanoseconds, rounded."""
    return int(round(t_s * 1e9))


class MessageFactory:
    """Build the node's messages from floats with one type store."""

    def __init__(self, store, frame_id=''):
        self.store = store
        self.frame_id = frame_id  # of every header, as the node's frame_id parameter
        t = store.types
        self._bool = t['std_msgs/msg/Bool']
        self._float = t['std_msgs/msg/Float64']
        self._string = t['std_msgs/msg/String']
        self._fluid = t['sensor_msgs/msg/FluidPressure']
        self._joint = t['sensor_msgs/msg/JointState']
        self._battery = t['sensor_msgs/msg/BatteryState']
        self._temperature = t['sensor_msgs/msg/Temperature']
        self._header = t['std_msgs/msg/Header']
        self._float_stamped = t[FLOAT64_STAMPED]
        self._time = t['builtin_interfaces/msg/Time']

    def header(self, t_ns):
        sec, nsec = split_ns(t_ns)
        return self._header(stamp=self._time(sec=sec, nanosec=nsec), frame_id=self.frame_id)

    def boolean(self, value):
        return self._bool(data=bool(value))

    def float64(self, value):
        return self._float(data=float(value))

    def string(self, value):
        return self._string(data=str(value))

    def float64_stamped(self, t_ns, value):
        return self._float_stamped(header=self.header(t_ns), data=float(value))

    def fluid_pressure(self, t_ns, pressure_abs_pa, variance=0.0):
        return self._fluid(header=self.header(t_ns), fluid_pressure=float(pressure_abs_pa),
                           variance=float(variance))

    def joint_state(self, t_ns, name, position, velocity, effort):
        return self._joint(header=self.header(t_ns), name=[name],
                           position=np.array([position], dtype=np.float64),
                           velocity=np.array([velocity], dtype=np.float64),
                           effort=np.array([effort], dtype=np.float64))

    def joint_states(self, t_ns, fields):
        """Return a JointState of several joints from ``streams.joint_fields``."""
        names, position, velocity, effort = fields
        return self._joint(header=self.header(t_ns), name=list(names),
                           position=np.array(position, dtype=np.float64),
                           velocity=np.array(velocity, dtype=np.float64),
                           effort=np.array(effort, dtype=np.float64))

    def battery_state(self, t_ns, fields):
        """Return a BatteryState from ``streams.battery_fields``."""
        fields = dict(fields)
        # a pack in the loop gives one voltage and one temperature per cell (streams)
        cells = {k: np.array(fields.pop(k, ()), dtype=np.float32)
                 for k in ('cell_voltage', 'cell_temperature')}
        return self._battery(header=self.header(t_ns), location='', serial_number='',
                             **cells, **fields)

    def temperature(self, t_ns, celsius, variance=0.0):
        """Return a sensor_msgs/Temperature [degC] (the node's winding and oil)."""
        return self._temperature(header=self.header(t_ns), temperature=float(celsius),
                                 variance=float(variance))

    def serialize(self, msg, msgtype):
        return self.store.serialize_cdr(msg, msgtype)


def tool_state(motor_on, latched, retract):
    """Tool state string from the electronics flags (the node's names)."""
    if retract:
        return RETRACTING
    if latched:
        return CUTOFF
    if motor_on:
        return ADVANCING
    return IDLE


def stamp_ns(msg):
    """Header stamp of a message in integer nanoseconds."""
    st = msg.header.stamp
    return int(st.sec) * 1_000_000_000 + int(st.nanosec)


def _first(seq):
    return float(seq[0]) if len(seq) else math.nan


# value extractors: message -> float, per (message type, field)
def fluid_pressure(msg):
    return float(msg.fluid_pressure)


def joint_position(msg):
    return _first(msg.position)


def joint_velocity(msg):
    return _first(msg.velocity)


def joint_effort(msg):
    return _first(msg.effort)


def data(msg):
    return float(msg.data)
