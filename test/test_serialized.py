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
The node's pre-serialized stream messages against the message objects, field by field.

A tick publishes CDR bytes patched in place (node/serialized.py); deserialised, each must
equal the message the object path builds from the same outputs and stamp (convert): the
same types in the same topic order, the same stamps, frames, names and numbers as a
subscriber of the object path receives (the message through rclpy's own serialisation).
No rclpy context is needed.
"""

import math

from crimp_twin.config import load_pack
from crimp_twin.model.stepper import Stepper
from crimp_twin.node import convert
from crimp_twin.node.serialized import SerializedStreams
from helpers import CONNECTOR, tool
import pytest
from rclpy.serialization import deserialize_message, serialize_message

TYPES = {'pump_pressure': convert.FluidPressure, 'cylinder_pressure': convert.FluidPressure,
         'pressure_sensor': convert.FluidPressure, 'ram': convert.JointState,
         'motor': convert.JointState, 'motor_current': convert.Float64,
         'energy': convert.Float64, 'battery': convert.BatteryState,
         'joint_states': convert.JointState}


def assert_same(got, want, path):
    """Compare two ROS messages field by field (NaN equals NaN), naming the field."""
    if hasattr(want, 'get_fields_and_field_types'):
        assert type(got) is type(want), path
        for name in want.get_fields_and_field_types():
            assert_same(getattr(got, name), getattr(want, name), path + '.' + name)
    elif isinstance(want, (list, tuple)) or hasattr(want, 'tolist'):
        got, want = list(got), list(want)
        assert len(got) == len(want), path
        for i, (g, w) in enumerate(zip(got, want)):
            assert_same(g, w, '%s[%d]' % (path, i))
    elif isinstance(want, float):
        assert (math.isnan(got) and math.isnan(want)) or got == want, (path, got, want)
    else:
        assert got == want, (path, got, want)


def outputs_along_a_crimp(battery=None):
    """Stepper outputs at rest, advancing, at the cutoff and after a release."""
    t = tool()
    stepper = Stepper(t, CONNECTOR, cutoff_pressure_pa=20e5, battery=battery)
    outs = [stepper.outputs()]
    stepper.set_input(trigger=True)
    for until in (0.05, 0.4, 1.5):
        stepper.step_until(until)
        outs.append(stepper.outputs())
    stepper.set_input(trigger=False, retract=True, voltage_v=16.5)
    stepper.step_until(1.6)
    outs.append(stepper.outputs())
    return t, outs


@pytest.mark.parametrize('frame_id,variance,pack', [
    ('crimp_twin', 0.0, None), ('tool1_a', 2.5e7, None), ('tool1_a', 0.0, 'xc5.0')])
def test_serialized_streams_deserialise_to_the_object_path_messages(frame_id, variance, pack):
    battery = load_pack(pack) if pack else None
    t, outs = outputs_along_a_crimp(battery)
    atm = t.fluid.atmospheric_pressure_pa
    streams = SerializedStreams(frame_id, atmospheric_pa=atm, sensor_variance=variance,
                                battery=t.battery, pack=battery)
    assert tuple(TYPES) == SerializedStreams.TOPICS
    stamps = (0, 1, 999_999_999, 1_700_000_000_123_456_789, 2**31 * 10**9 - 1)
    checked = 0
    for out, stamp_ns in zip(outs * 2, stamps * 2):
        data = streams.fill(out, stamp_ns)
        stamp = convert.FluidPressure().header.stamp
        stamp.sec, stamp.nanosec = divmod(stamp_ns, 10**9)
        want = convert.stream_messages(out, stamp, frame_id, atmospheric_pa=atm,
                                       sensor_variance=variance, battery=t.battery)
        assert len(data) == len(want) == len(TYPES)
        for topic, raw, msg in zip(TYPES, data, want):
            assert isinstance(raw, bytes)
            # what a subscriber of the object path receives: the message through CDR
            wire = serialize_message(msg)
            assert_same(deserialize_message(raw, TYPES[topic]),
                        deserialize_message(wire, TYPES[topic]), topic)
            assert len(raw) == len(wire), topic     # the same layout (padding may differ)
            checked += 1
    assert checked == 10 * len(TYPES)
    # the outputs cover both battery states: drawing current and not
    assert {o['motor_current_a'] > 0.0 for o in outs} == {True, False}
    if battery is not None:
        # the pack's BatteryState: a voltage per cell, the charge by coulomb counting
        msg = deserialize_message(streams.fill(outs[2], 0)[7], convert.BatteryState)
        assert len(msg.cell_voltage) == battery.pack.n_cells
        assert msg.voltage < battery.open_circuit_v()       # drawing: below the OCV
        assert msg.capacity == pytest.approx(5.0)
        assert 0.0 < msg.percentage < battery.state.soc[0]


def test_a_fill_does_not_touch_the_bytes_of_an_earlier_fill():
    t, outs = outputs_along_a_crimp()
    streams = SerializedStreams('crimp_twin', atmospheric_pa=1e5, sensor_variance=0.0,
                                battery=t.battery)
    first = streams.fill(outs[1], 10**9)
    copy = [bytes(b) for b in first]
    streams.fill(outs[2], 2 * 10**9)
    assert first == copy


def test_the_stamped_current_and_energy_deserialise_to_their_messages(interfaces):
    stamped_type = interfaces[1]
    t, outs = outputs_along_a_crimp()
    kwargs = {'atmospheric_pa': t.fluid.atmospheric_pressure_pa, 'sensor_variance': 0.0,
              'battery': t.battery}
    both = SerializedStreams('tool1_a', stamped_type=stamped_type, **kwargs)
    plain = SerializedStreams('tool1_a', **kwargs)
    assert both.topics == SerializedStreams.TOPICS + SerializedStreams.STAMPED
    assert plain.topics == SerializedStreams.TOPICS
    for out, stamp_ns in zip(outs, (0, 7, 999_999_999, 1_700_000_000_123_456_789, 10**9)):
        data = both.fill(out, stamp_ns)
        for topic, raw, alone in zip(TYPES, data, plain.fill(out, stamp_ns)):
            # (CDR padding bytes are whatever rclpy's buffer held: compare the messages)
            assert_same(deserialize_message(raw, TYPES[topic]),
                        deserialize_message(alone, TYPES[topic]), topic)
        for raw, key in zip(data[len(plain.topics):], ('motor_current_a', 'energy_j')):
            want = stamped_type()
            want.header.stamp.sec, want.header.stamp.nanosec = divmod(stamp_ns, 10**9)
            want.header.frame_id = 'tool1_a'
            want.data = out[key]
            wire = serialize_message(want)
            assert_same(deserialize_message(raw, stamped_type),
                        deserialize_message(wire, stamped_type), key)
            assert len(raw) == len(wire), key
