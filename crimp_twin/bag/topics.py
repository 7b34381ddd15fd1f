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

"""The node's topics as they appear in a bag: names, message types, QoS profiles."""

import dataclasses

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)

from ..streams import TEMPERATURES, ToolState

BOOL = 'std_msgs/msg/Bool'
FLOAT64 = 'std_msgs/msg/Float64'
STRING = 'std_msgs/msg/String'
FLUID_PRESSURE = 'sensor_msgs/msg/FluidPressure'
JOINT_STATE = 'sensor_msgs/msg/JointState'
BATTERY_STATE = 'sensor_msgs/msg/BatteryState'
DIAGNOSTIC_ARRAY = 'diagnostic_msgs/msg/DiagnosticArray'
# crimp_twin_interfaces/msg/Float64Stamped: its definition, for a type store that has not
# got it (rosbags': the bag writer registers it; test_layouts checks it against the .msg)
FLOAT64_STAMPED = 'crimp_twin_interfaces/msg/Float64Stamped'
FLOAT64_STAMPED_DEFINITION = 'std_msgs/Header header\nfloat64 data\n'
TEMPERATURE = 'sensor_msgs/msg/Temperature'

_ZERO = QosTime(0, 0)  # RMW_DURATION_UNSPECIFIED: the middleware default (infinite)


def _qos(reliability, durability, depth):
    return Qos(QosHistory.KEEP_LAST, depth, reliability, durability, _ZERO, _ZERO,
               QosLiveliness.AUTOMATIC, _ZERO, False)


# the node's streams (reliable by default, REP 2003; qos_profile_sensor_data with
# qos_reliability best_effort), the default reliable profile (commands) and a latched
# profile (tool_state), as the node offers them
SENSOR_QOS = _qos(QosReliability.BEST_EFFORT, QosDurability.VOLATILE, 5)
STREAM_QOS = _qos(QosReliability.RELIABLE, QosDurability.VOLATILE, 10)
COMMAND_QOS = _qos(QosReliability.RELIABLE, QosDurability.VOLATILE, 10)
LATCHED_QOS = _qos(QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, 1)
DIAGNOSTICS_QOS = _qos(QosReliability.RELIABLE, QosDurability.VOLATILE, 10)


@dataclasses.dataclass(frozen=True)
class Topic:
    """One topic of the node: bag name, message type, offered QoS, role."""

    key: str
    name: str
    msgtype: str
    qos: Qos
    # 'input', 'output', 'copy' (an output again with a header, for plots that need one:
    # recorded, not read by the tools) or 'optional' (recorded only when asked for)
    role: str


TOPICS = (
    Topic('trigger', '/trigger', BOOL, COMMAND_QOS, 'input'),
    Topic('retract', '/retract', BOOL, COMMAND_QOS, 'input'),
    Topic('battery_voltage', '/battery_voltage', FLOAT64, COMMAND_QOS, 'input'),
    Topic('pump_pressure', '/pump_pressure', FLUID_PRESSURE, STREAM_QOS, 'output'),
    Topic('cylinder_pressure', '/cylinder_pressure', FLUID_PRESSURE, STREAM_QOS, 'output'),
    Topic('pressure_sensor', '/pressure_sensor', FLUID_PRESSURE, STREAM_QOS, 'output'),
    Topic('ram', '/ram', JOINT_STATE, STREAM_QOS, 'output'),
    Topic('motor', '/motor', JOINT_STATE, STREAM_QOS, 'output'),
    Topic('motor_current', '/motor_current', FLOAT64, STREAM_QOS, 'output'),
    Topic('energy', '/energy', FLOAT64, STREAM_QOS, 'output'),
    Topic('battery', '/battery', BATTERY_STATE, STREAM_QOS, 'output'),
    Topic('joint_states', '/joint_states', JOINT_STATE, STREAM_QOS, 'output'),
    Topic('tool_state', '/tool_state', STRING, LATCHED_QOS, 'output'),
    Topic('motor_current_stamped', '/motor_current_stamped', FLOAT64_STAMPED, STREAM_QOS,
          'copy'),
    Topic('energy_stamped', '/energy_stamped', FLOAT64_STAMPED, STREAM_QOS, 'copy'),
    Topic('diagnostics', '/diagnostics', DIAGNOSTIC_ARRAY, DIAGNOSTICS_QOS, 'optional'),
    # ground truth of injected faults (model/faults.py), JSON in a String: what was
    # injected, not what the tool can know, so never on /diagnostics (docs/faults.md)
    Topic('fault_truth', '/fault_truth', STRING, LATCHED_QOS, 'optional'),
    # the node on a pack (battery_source pack, twin/heat.py): recorded when it publishes them
    Topic('winding_temperature', '/winding_temperature', TEMPERATURE, STREAM_QOS, 'optional'),
    Topic('oil_temperature', '/oil_temperature', TEMPERATURE, STREAM_QOS, 'optional'),
)
# the optional topics of the node's temperatures, and their stepper-output keys
TEMPERATURE_KEYS = TEMPERATURES

BY_KEY = {t.key: t for t in TOPICS}
INPUT_KEYS = tuple(t.key for t in TOPICS if t.role == 'input')
OUTPUT_KEYS = tuple(t.key for t in TOPICS if t.role == 'output')
READ_KEYS = INPUT_KEYS + OUTPUT_KEYS  # what the tools read from a bag
RECORDED_KEYS = tuple(t.key for t in TOPICS if t.role != 'optional')  # a bag's default

# the tool states the node publishes on tool_state
IDLE, ADVANCING, CUTOFF = ToolState.IDLE, ToolState.ADVANCING, ToolState.CUTOFF
RETRACTING, FAULT = ToolState.RETRACTING, ToolState.FAULT
