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
Hostile and damaged MCAP bags, built from a good one, for test_bag_budget.

``good_bag`` writes a recording of several chunks; the damage functions rewrite one chunk
of a copy in place: a flipped byte (bad CRC), a wrong declared size, a record length of
2**62, or a chunk replaced by a zstd or lz4 bomb that declares (and inflates to) 2 GiB.
"""

import os
import shutil
import struct

BOMB_BYTES = 2 << 30  # 2 GiB
_STEP = 1 << 22


def outputs(i):
    return {'pump_pressure_pa': 1e5 * i, 'cylinder_pressure_pa': 1e5 * i, 'sensor_pa': 0.0,
            'ram_position_m': 1e-4 * i, 'ram_velocity_m_s': 0.0, 'ram_force_n': 0.0,
            'motor_angle_rad': 0.0, 'motor_speed_rad_s': 0.0, 'motor_torque_nm': 0.0,
            'motor_current_a': 1.0, 'energy_j': float(i), 'tool_state': 'ADVANCING'}


def good_bag(path, *, chunks=5, per_chunk=50, storage='mcap'):
    """Write a bag of ``chunks`` flushed chunks of ``per_chunk`` samples; return its path."""
    from crimp_twin.bag.writer import BagRecorder
    rec = BagRecorder(str(path), storage=storage, metadata={'k': 'v'}, flush_period_s=3600.0)
    with rec:
        rec.write_inputs(0.0, trigger=True, voltage_v=18.0)
        for c in range(chunks):
            for j in range(per_chunk):
                i = c * per_chunk + j
                rec.write_outputs(0.01 * i, outputs(i))
            rec.flush()
    return str(path)


def tiny_bag(path, n, *, key='motor_current', out_of_order=False, storage='mcap',
             span_s=10.0):
    """
    Write a bag of ``n`` tiny Float64 messages on ``key`` over ``span_s``, beside a press.

    What a flooding publisher leaves (issue 29 item 5: 10**6 of them).  ``out_of_order``:
    the last message goes back in time (a bag refused for it, at its end).
    """
    from crimp_twin.bag.writer import BagRecorder
    import struct
    rec = BagRecorder(str(path), storage=storage, flush_period_s=3600.0)
    step = span_s / n
    with rec:
        rec.write_inputs(0.0, trigger=True, voltage_v=18.0)
        head = b'\x00\x01\x00\x00'  # (CDR little endian)
        for i in range(n):
            t = step * i if not (out_of_order and i == n - 1) else 0.5 * step * i
            rec.write_serialized(key, t, head + struct.pack('<d', 1.0 + (i % 7)))
    return str(path)


def mcap_file(bag):
    return os.path.join(bag, os.path.basename(bag) + '.mcap')


def chunk_offsets(file):
    """(start offset, record length) of every chunk, from the intact file's summary."""
    from mcap.reader import make_reader
    with open(file, 'rb') as fh:
        return [(ci.chunk_start_offset, ci.chunk_length)
                for ci in make_reader(fh).get_summary().chunk_indexes]


def as_partial(bag, root, name):
    """Copy ``bag`` to ``root/name.partial/name/name.mcap`` without metadata.yaml."""
    partial = os.path.join(str(root), name + '.partial')
    inner = os.path.join(partial, name)
    os.makedirs(inner)
    shutil.copy(mcap_file(bag), os.path.join(inner, name + '.mcap'))
    return partial, os.path.join(inner, name + '.mcap')


def _patch(file, offset, data):
    with open(file, 'r+b') as fh:
        fh.seek(offset)
        fh.write(data)


# the fields of a chunk record after its opcode (1 byte) and length (8)
_SIZE_AT = 1 + 8 + 8 + 8          # uncompressed size
_CRC_AT = _SIZE_AT + 8            # uncompressed crc


def flip_a_byte(file, chunk):
    """Flip a byte in the middle of chunk ``chunk``'s data (its CRC no longer matches)."""
    start, length = chunk_offsets(file)[chunk]
    with open(file, 'r+b') as fh:
        fh.seek(start + length - 40)
        b = fh.read(1)
        fh.seek(start + length - 40)
        fh.write(bytes([b[0] ^ 0x10]))


def drop_crc(file, chunk):
    """Store no CRC for chunk ``chunk`` (as rosbag2's writer does)."""
    start, _ = chunk_offsets(file)[chunk]
    _patch(file, start + _CRC_AT, struct.pack('<I', 0))


def bad_declared_size(file, chunk, size=12345):
    """Make chunk ``chunk`` declare an uncompressed size it does not hold."""
    start, _ = chunk_offsets(file)[chunk]
    _patch(file, start + _SIZE_AT, struct.pack('<Q', size))


def huge_record_length(file, chunk, length=2 ** 62):
    """Make chunk ``chunk``'s record declare a length of 2**62 (the framing is lost)."""
    start, _ = chunk_offsets(file)[chunk]
    _patch(file, start + 1, struct.pack('<Q', length))


def huge_data_length(file, chunk):
    """Set the top bit of chunk ``chunk``'s data length: 2**63 and more (a flipped bit)."""
    start, _ = chunk_offsets(file)[chunk]
    at = start + _CRC_AT + 4 + 4  # (after the CRC and an empty compression name)
    with open(file, 'r+b') as fh:
        fh.seek(at + 7)
        b = fh.read(1)
        fh.seek(at + 7)
        fh.write(bytes([b[0] ^ 0x80]))


def record_length_over_the_next(file, chunk):
    """Grow chunk ``chunk``'s record length by the next chunk's (it would swallow it)."""
    offsets = chunk_offsets(file)
    start, length = offsets[chunk]
    _patch(file, start + 1, struct.pack('<Q', length - 9 + offsets[chunk + 1][1]))


def alias_bomb(levels=9, width=9):
    """YAML lines of an alias bomb (width**levels items), indented for custom_data."""
    lines = ['    a0: &x0 [%s]' % ','.join(['1'] * width)]
    for i in range(1, levels):
        lines.append('    a%d: &x%d [%s]' % (i, i, ','.join(['*x%d' % (i - 1)] * width)))
    return '\n'.join(lines) + '\n'


def hostile_metadata(bag, custom_lines):
    """Replace the custom_data of ``bag``'s metadata.yaml by ``custom_lines``."""
    path = os.path.join(bag, 'metadata.yaml')
    with open(path, encoding='utf-8') as fh:
        text = fh.read()
    head, tail = text.split('  custom_data:\n', 1)
    tail = tail.split('\n', 1)[1].split('  ros_distro:', 1)[1]  # (custom_data: one key)
    with open(path, 'w', encoding='utf-8') as fh:
        fh.write(head + '  custom_data:\n' + custom_lines + '  ros_distro:' + tail)


def _bomb_data(compression, size):
    zero = bytes(_STEP)
    if compression == 'zstd':
        import zstandard
        c = zstandard.ZstdCompressor(level=1).compressobj(size=size)
        parts = [c.compress(zero) for _ in range(size // _STEP)]
        return b''.join(parts) + c.flush()
    import lz4.frame
    c = lz4.frame.LZ4FrameCompressor()
    parts = [c.begin()] + [c.compress(zero) for _ in range(size // _STEP)]
    return b''.join(parts) + c.flush()


def bomb_chunk(compression, size=BOMB_BYTES, declared=None):
    """Return a whole chunk record whose data inflates to ``size`` zero bytes."""
    data = _bomb_data(compression, size)
    comp = compression.encode()
    body = struct.pack('<QQQI', 0, 1, size if declared is None else declared, 0)
    body += struct.pack('<I', len(comp)) + comp + struct.pack('<Q', len(data)) + data
    return struct.pack('<BQ', 0x06, len(body)) + body


def insert_before_chunk(file, chunk, record):
    """Insert a record before chunk ``chunk`` (the file's summary is then stale: cut it)."""
    start, _ = chunk_offsets(file)[chunk]
    with open(file, 'rb') as fh:
        data = fh.read()
    with open(file, 'wb') as fh:
        fh.write(data[:start] + record + data[start:])


def bomb_bag(root, name, compression, size=BOMB_BYTES, declared=None):
    """Write a small complete bag whose second chunk is a bomb; return (bag, file)."""
    bag = good_bag(os.path.join(str(root), name), chunks=3, per_chunk=20)
    file = mcap_file(bag)
    insert_before_chunk(file, 1, bomb_chunk(compression, size, declared))
    return bag, file
