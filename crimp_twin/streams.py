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
What the stamped outputs carry, free of ROS: the node and the bag writer share it.

``battery`` (sensor_msgs/BatteryState) and ``joint_states`` (one JointState with both
joints, for robot_state_publisher, Foxglove and PlotJuggler) beside the per-signal topics.
"""

import enum
import math

NODE_NAME = 'crimp_twin'  # the sim node's name, and its frame in the root namespace


class ToolState(str, enum.Enum):
    """
    The tool states the node publishes on ``tool_state`` (and a bag records), one meaning.

    A ``str``: each member is its published word (``ToolState.IDLE == 'IDLE'``, and
    ``str()`` and ``%s`` give the word), so messages, bags and logs read as before.
    """

    IDLE = 'IDLE'
    ADVANCING = 'ADVANCING'
    CUTOFF = 'CUTOFF'
    RETRACTING = 'RETRACTING'
    FAULT = 'FAULT'
    UNDERVOLTAGE = 'UNDERVOLTAGE'  # the pack's under-voltage cutoff latched (docs/pack.md)
    # the node's own states while no model steps: loading (and compiling) the model, and
    # configured but not active (sim_managed); never in a bag
    LOADING = 'LOADING'
    INACTIVE = 'INACTIVE'

    __str__ = str.__str__
    __format__ = str.__format__


JOINTS = ('ram', 'motor')  # the joint names, as in urdf/crimp_twin.urdf
# sensor_msgs/BatteryState constants (the message's own values)
POWER_SUPPLY_STATUS_DISCHARGING = 2
POWER_SUPPLY_STATUS_NOT_CHARGING = 3
POWER_SUPPLY_TECHNOLOGY_LION = 2


def default_frame_id(namespace, node_name):
    """Return the node's frame: its namespace without slashes (tool1/a: tool1_a), or its name."""
    frame = namespace.strip('/').replace('/', '_')
    return frame or node_name


def joint_fields(out):
    """Return (names, positions, velocities, efforts) of both joints from stepper outputs."""
    return (list(JOINTS), [out['ram_position_m'], out['motor_angle_rad']],
            [out['ram_velocity_m_s'], out['motor_speed_rad_s']],
            [out['ram_force_n'], out['motor_torque_nm']])


# the node's temperatures with a pack in the loop (twin/heat.py): topic, stepper-output key
TEMPERATURES = (('winding_temperature', 'winding_temperature_c'),
                ('oil_temperature', 'oil_temperature_c'))


def battery_fields(out, battery):
    """
    Return the BatteryState numbers from stepper outputs and the pack's parameters.

    The voltage is the terminal voltage at the tool.  With a pack in the loop (the
    stepper's ``battery``) the charge and capacity come from it by coulomb counting and
    ``cell_voltage`` holds every cell's terminal voltage; with the ideal source the pack is
    described by its usable energy at the nominal voltage, so its capacity [Ah] is
    ``pack_energy_j / nominal_voltage_v / 3600`` and the charge used is the energy drawn
    since start or reset at that voltage.  BatteryState's current is negative while
    discharging.
    """
    if 'battery_capacity_ah' in out:
        capacity_ah = out['battery_capacity_ah']
        charge_ah = out['battery_charge_ah']
    else:
        capacity_ah = battery.pack_energy_j / battery.nominal_voltage_v / 3600.0
        used_ah = out['energy_j'] / battery.nominal_voltage_v / 3600.0
        charge_ah = max(capacity_ah - used_ah, 0.0)
    current = out['motor_current_a']
    fields = {
        'voltage': float(out.get('terminal_voltage_v', out['voltage_v'])),
        'temperature': out.get('battery_temperature_c', math.nan),  # the pack's, if any
        'current': -float(current),
        'charge': charge_ah,
        'capacity': capacity_ah,
        'design_capacity': capacity_ah,
        'percentage': charge_ah / capacity_ah,
        'power_supply_status': (POWER_SUPPLY_STATUS_DISCHARGING if current > 0.0
                                else POWER_SUPPLY_STATUS_NOT_CHARGING),
        'power_supply_health': 0,  # UNKNOWN
        'power_supply_technology': POWER_SUPPLY_TECHNOLOGY_LION,
        'present': True,
    }
    if 'cell_voltage_v' in out:
        fields['cell_voltage'] = [float(v) for v in out['cell_voltage_v']]
        fields['cell_temperature'] = [float(v) for v in out.get(
            'cell_temperature_c', (fields['temperature'],) * len(fields['cell_voltage']))]
    return fields
