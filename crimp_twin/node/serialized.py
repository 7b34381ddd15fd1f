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
The stream messages of a tick as pre-serialized CDR buffers, patched in place.

Publishing a message object makes rclpy read every field through Python and convert it
to C before the middleware serialises it; at 1 kHz that (and building the BatteryState
and the two-joint JointState) was most of a tick (issue 22).  Here each stream's message
is built once with today's converters (``convert``), serialised by rclpy, and the byte
offsets of the numbers that change (stamp, pressures, joints, current, energy, battery
figures) are found by serialising marker values; a tick packs the new numbers into
those offsets (one flat plan of offsets and output keys) and publishes the bytes
(rclpy's ``Publisher.publish`` takes serialised messages as well as objects).  Topics,
types and QoS are the publishers' own, unchanged; the bytes deserialise to the messages
the object path published (test_serialized).
"""

import math
import struct

from rclpy.serialization import serialize_message

from . import convert
from .. import streams

# Marker values whose encodings occur once in a serialised template; the stamp markers
# fit int32 seconds and uint32 nanoseconds below 1e9.
_SEC_MARK = 0x1D2C3B4A
_NSEC_MARK = 0x0ABCDEF1


def _double_marks(n):
    """Return n distinct doubles of unusual bit patterns (no accidental match)."""
    return [struct.unpack('<d', struct.pack('<Q', 0x3FF1D2C3B4A59687 + 7919 * k))[0]
            for k in range(n)]


def _float_marks(n):
    """Return n distinct float32 values of unusual bit patterns, as Python floats."""
    return [struct.unpack('<f', struct.pack('<I', 0x3F9D2C3B + 7919 * k))[0]
            for k in range(n)]


def _offset(buf, packed, what):
    at = buf.find(packed)
    if at < 0 or buf.find(packed, at + 1) >= 0:
        raise RuntimeError('serialized streams: cannot place %s in its CDR template' % what)
    return at


class _Template:
    """One stream's serialised message and the offsets of its changing numbers."""

    def __init__(self, msg, fields, stamped=True):
        """
        Serialise ``msg`` (holding markers) and locate them.

        ``fields`` is a list of (name, struct format, marker) in the order ``fill`` takes
        the values.
        """
        self.buf = bytearray(serialize_message(msg))
        self.stamp_at = -1
        if stamped:
            self.stamp_at = _offset(self.buf, struct.pack('<iI', _SEC_MARK, _NSEC_MARK),
                                    'the stamp')
        self.packers = []
        for name, fmt, mark in fields:
            at = _offset(self.buf, struct.pack('<' + fmt, mark), name)
            self.packers.append((struct.Struct('<' + fmt).pack_into, at))


class SerializedStreams:
    """
    The stream messages of a tick as CDR bytes: the nine of ``TOPICS``, then ``STAMPED``.

    ``fill(out, stamp_ns)`` returns the serialised messages for stepper outputs ``out``
    stamped ``stamp_ns`` (clock ns): the same content as the object path of ``convert``
    (gauge pressures as absolute Pa, BatteryState from ``streams.battery_fields``, the
    two-joint JointState from ``streams.joint_fields``).  With ``stamped_type`` (the
    interface package's Float64Stamped) two more follow: current and energy with a
    header on the same stamp.
    """

    TOPICS = ('pump_pressure', 'cylinder_pressure', 'pressure_sensor', 'ram', 'motor',
              'motor_current', 'energy', 'battery', 'joint_states')
    STAMPED = ('motor_current_stamped', 'energy_stamped')
    # the outputs key of each double field, in the order of the templates' fields
    _GAUGE = ('pump_pressure_pa', 'cylinder_pressure_pa', 'sensor_pa')
    _PLAIN = (('ram_position_m', 'ram_velocity_m_s', 'ram_force_n'),
              ('motor_angle_rad', 'motor_speed_rad_s', 'motor_torque_nm'),
              ('motor_current_a',), ('energy_j',))
    _JOINTS = ('ram_position_m', 'motor_angle_rad', 'ram_velocity_m_s', 'motor_speed_rad_s',
               'ram_force_n', 'motor_torque_nm')
    _STAMPED_KEYS = ('motor_current_a', 'energy_j')

    def __init__(self, frame_id, *, atmospheric_pa, sensor_variance, battery,
                 stamped_type=None, pack=None):
        """
        Build the templates for ``frame_id`` and the pack ``battery`` (parameters).

        ``pack`` (model.pack.Pack), the pack in the loop: BatteryState then carries its
        charge, capacity, temperature and one voltage per cell (streams.battery_fields).
        """
        self._atm = float(atmospheric_pa)
        self._battery = battery
        self._cells = pack.pack.n_cells if pack is not None else 0
        stamp = convert.FluidPressure().header.stamp
        stamp.sec, stamp.nanosec = _SEC_MARK, _NSEC_MARK
        d = _double_marks(8)
        pressure = [_Template(convert.fluid_pressure(stamp, frame_id, d[0], 0.0, v),
                              [('fluid_pressure', 'd', d[0])])
                    for v in (0.0, 0.0, sensor_variance)]
        joints = [_Template(convert.joint_state(stamp, frame_id, name, d[0], d[1], d[2]),
                            [('position', 'd', d[0]), ('velocity', 'd', d[1]),
                             ('effort', 'd', d[2])])
                  for name in ('ram', 'motor')]
        scalars = [_Template(convert.float64(d[0]), [('data', 'd', d[0])], stamped=False)
                   for _ in range(2)]
        n = self._cells
        f = _float_marks(4 + 2 * n + (1 if n else 0))
        fake = {'voltage_v': 0.0, 'motor_current_a': 1.0, 'energy_j': 0.0}
        if pack is not None:
            fake.update(battery_capacity_ah=pack.capacity_ah(), battery_charge_ah=0.0,
                        cell_voltage_v=f[4:4 + n], battery_temperature_c=f[4 + n],
                        cell_temperature_c=f[5 + n:])
        fields = streams.battery_fields(fake, battery)
        fields.update(voltage=f[0], current=f[1], charge=f[2], percentage=f[3],
                      power_supply_status=0xA5)
        batt = _Template(convert.battery_state(stamp, frame_id, fields),
                         [('voltage', 'f', f[0]), ('current', 'f', f[1]),
                          ('charge', 'f', f[2]), ('percentage', 'f', f[3])]
                         + [('cell_voltage[%d]' % j, 'f', f[4 + j]) for j in range(n)]
                         + ([('temperature', 'f', f[4 + n])] if n else [])
                         + [('cell_temperature[%d]' % j, 'f', f[5 + n + j])
                            for j in range(n)])
        # the status byte (uint8, no alignment) comes right after percentage, the last
        # float32; a search past it could meet 0xA5 in the padding before the cell arrays,
        # which holds whatever rclpy's buffer held (a sim once failed to start so)
        at = batt.packers[3][1] + 4
        if batt.buf[at] != 0xA5:
            raise RuntimeError('serialized streams: cannot place power_supply_status')
        self._status_at = at
        names = list(streams.JOINTS)
        both = _Template(convert.joint_states(stamp, frame_id, (names, d[0:2], d[2:4], d[4:6])),
                         [('position[0]', 'd', d[0]), ('position[1]', 'd', d[1]),
                          ('velocity[0]', 'd', d[2]), ('velocity[1]', 'd', d[3]),
                          ('effort[0]', 'd', d[4]), ('effort[1]', 'd', d[5])])
        stamped = []
        if stamped_type is not None:
            for _ in self.STAMPED:
                msg = stamped_type()
                msg.header.stamp, msg.header.frame_id, msg.data = stamp, frame_id, d[0]
                stamped.append(_Template(msg, [('data', 'd', d[0])]))
        self._templates = pressure + joints + scalars + [batt, both] + stamped
        self.topics = self.TOPICS + (self.STAMPED if stamped else ())
        self._battery_buf = batt.buf
        self._stamps = [(t.buf, t.stamp_at) for t in self._templates if t.stamp_at >= 0]
        self._pack_stamp = struct.Struct('<iI').pack_into
        # one flat plan of the doubles that follow the outputs: (pack, buffer, offset, key)
        keys = ([(k,) for k in self._GAUGE] + list(self._PLAIN) + [None, self._JOINTS]
                + [(k,) for k in self._STAMPED_KEYS[:len(stamped)]])
        plan = [(pack, t.buf, at, key) for t, ks in zip(self._templates, keys) if ks
                for (pack, at), key in zip(t.packers, ks)]
        self._gauge_plan, self._plan = plan[:len(self._GAUGE)], plan[len(self._GAUGE):]
        self._battery_plan = [(pack, batt.buf, at) for pack, at in batt.packers]
        self._bufs = [t.buf for t in self._templates]
        self._volts = battery.nominal_voltage_v
        self._capacity_ah = battery.pack_energy_j / battery.nominal_voltage_v / 3600.0

    def fill(self, out, stamp_ns):
        """Return the serialised messages (bytes) for outputs ``out`` at ``stamp_ns``."""
        sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
        pack_stamp = self._pack_stamp
        for buf, at in self._stamps:
            pack_stamp(buf, at, sec, nsec)
        atm = self._atm
        for pack, buf, at, key in self._gauge_plan:
            pack(buf, at, out[key] + atm)
        for pack, buf, at, key in self._plan:
            pack(buf, at, out[key])
        for (pack, buf, at), v in zip(self._battery_plan, self._battery_values(out)):
            pack(buf, at, v)
        return [bytes(buf) for buf in self._bufs]

    def _battery_values(self, out):
        # streams.battery_fields, the numbers that change (as float32, as rclpy stores them)
        current = out['motor_current_a']
        if self._cells:
            capacity = out['battery_capacity_ah']
            charge = out['battery_charge_ah']
            cells = tuple(_f32(v) for v in out['cell_voltage_v'])
            # the cells' temperatures (twin/heat.py), else the pack's in its file
            t_pack = out['battery_temperature_c']
            cells += (_f32(t_pack),) + tuple(
                _f32(v) for v in out.get('cell_temperature_c', (t_pack,) * self._cells))
        else:
            capacity = self._capacity_ah
            charge = max(capacity - out['energy_j'] / self._volts / 3600.0, 0.0)
            cells = ()
        self._battery_buf[self._status_at] = (
            streams.POWER_SUPPLY_STATUS_DISCHARGING if current > 0.0
            else streams.POWER_SUPPLY_STATUS_NOT_CHARGING)
        return (_f32(out.get('terminal_voltage_v', out['voltage_v'])), _f32(-current),
                _f32(charge), _f32(charge / capacity)) + cells


def _f32(value):
    """Return a double for a float32 field, inf beyond its range (as a C cast gives)."""
    v = float(value)
    if math.isfinite(v) and abs(v) > 3.4028234663852886e38:
        return math.copysign(math.inf, v)
    return v
