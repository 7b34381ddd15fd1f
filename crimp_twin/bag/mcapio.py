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
MCAP files through the official ``mcap`` library, with a decompression budget.

Writing: ``mcap.writer.Writer`` (profile ``ros2``, ros2msg schemas, chunks with message
indexes, CRCs and a summary).  Reading: the records are decoded by ``mcap.records`` (the
library's own record classes) from bounded byte strings; this module only walks the
record framing, so that it can

- hold every chunk to the **decompression budget** before inflating it: a chunk whose
  declared uncompressed size is over ``Budget.chunk_bytes``, or that would take the file's
  declared total over ``Budget.file_bytes``, is refused in one line before anything is
  allocated, and a chunk that inflates to more than it declares is stopped at the declared
  size (zstd and lz4 are inflated incrementally with an output cap);
- check each chunk on its own (framing, declared size, CRC when the writer stored one,
  the records inside it) and, when salvaging (``recover``), skip a damaged chunk and find
  the next good one, reporting what it skipped.  A chunk written without a CRC (rosbag2's
  default ``noChunkCRC``) that has a flipped bit in a message body cannot be told from a
  good one: no reader can detect that.

The budget defaults (64 MiB per chunk, 1 GiB per file) can be changed with the
environment variables ``CRIMP_TWIN_MAX_CHUNK_MIB`` and ``CRIMP_TWIN_MAX_BAG_MIB``.
"""

import io
import os
import struct
import zlib

import lz4.frame
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.writer import CompressionType, IndexType, MCAP0_MAGIC, Writer
import zstandard

from .errors import BagError, DamagedBagError

MIB = 1 << 20
DEFAULT_CHUNK_MIB = 64
DEFAULT_FILE_MIB = 1024
ENV_CHUNK = 'CRIMP_TWIN_MAX_CHUNK_MIB'
ENV_FILE = 'CRIMP_TWIN_MAX_BAG_MIB'
COMPRESSIONS = ('', 'zstd', 'lz4')
# the fixed part of a chunk record: times, size, crc, compression and data lengths
_CHUNK_FIXED = 8 + 8 + 8 + 4 + 4 + 8
_INFLATE_STEP = 1 << 20


def _env_mib(name, default):
    text = os.environ.get(name, '').strip()
    if not text:
        return default
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value > 0 or value > 1 << 24:
        raise BagError('%s=%r: expected a size in MiB, > 0' % (name, text))
    return value


class Budget:
    """How many bytes a reader may inflate: per chunk and per file (declared sizes)."""

    def __init__(self, chunk_bytes=None, file_bytes=None):
        self.chunk_bytes = int(chunk_bytes if chunk_bytes is not None
                               else _env_mib(ENV_CHUNK, DEFAULT_CHUNK_MIB) * MIB)
        self.file_bytes = int(file_bytes if file_bytes is not None
                              else _env_mib(ENV_FILE, DEFAULT_FILE_MIB) * MIB)
        self.spent = 0

    def describe(self):
        return '%s per chunk, %s per file' % (size_text(self.chunk_bytes),
                                              size_text(self.file_bytes))

    def refusal(self, declared):
        """Return why a chunk declaring ``declared`` bytes is refused, or None; charge it."""
        if declared > self.chunk_bytes:
            return ('declares %s uncompressed, over the budget of %s per chunk (%s)'
                    % (size_text(declared), size_text(self.chunk_bytes), ENV_CHUNK))
        if self.spent + declared > self.file_bytes:
            return ('would take the file past the budget of %s uncompressed per file (%s)'
                    % (size_text(self.file_bytes), ENV_FILE))
        self.spent += declared
        return None


def size_text(n):
    """Write a byte count for people: '2 GiB', '512 KiB', '17 B'."""
    for unit, scale in (('GiB', 1 << 30), ('MiB', MIB), ('KiB', 1 << 10)):
        if n >= scale:
            return '%.3g %s' % (n / scale, unit)
    return '%d B' % n


class Damage(Exception):
    """A record that cannot be read: the message says what is wrong with it."""


class _Exact(io.BytesIO):
    """Bytes whose every read must be served in full (a length past the end is damage)."""

    def __init__(self, data):
        super().__init__(data)
        self._total = len(data)

    def read(self, n=-1):
        if n is None or n < 0:
            raise Damage('negative length')
        if n > self._total - self.tell():  # (also a length of 2**63 and more)
            raise Damage('a length runs past the end of its record')
        data = super().read(n)
        if len(data) != n:
            raise Damage('a length runs past the end of its record')
        return data


def _stream(data):
    return ReadDataStream(_Exact(data))


def _parse(op, body):
    """Decode one record body with the library's record class (None: not needed here)."""
    s = _stream(body)
    try:
        if op == Opcode.MESSAGE:
            return Message.read(s, len(body))
        kind = _CLASSES.get(op)
        rec = kind.read(s) if kind is not None else None
    except (McapError, UnicodeDecodeError, ValueError, OverflowError) as exc:
        raise Damage('%s record does not decode (%s)' % (_name(op), exc)) from None
    if op == Opcode.CHUNK and _CHUNK_FIXED + len(rec.compression) + len(rec.data) != len(body):
        # a record length that grew would swallow the next chunk, one that shrank cut this one
        raise Damage('its record length %d is not what its fields take' % len(body))
    return rec


_CLASSES = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel, Opcode.CHUNK: Chunk,
            Opcode.METADATA: Metadata, Opcode.HEADER: Header, Opcode.FOOTER: Footer}
_KNOWN = frozenset(int(o) for o in Opcode)
_READ = frozenset(_CLASSES) | {Opcode.MESSAGE}


def _name(op):
    return Opcode(op).name.lower() if op in _KNOWN else 'record'


def _span(op, times):
    """'; lost with it: log times A to B s' (what a damaged chunk declares it held)."""
    if op != Opcode.CHUNK or len(times) != 16:
        return ''
    start, end = struct.unpack('<QQ', times)  # (its first fields, readable however it is)
    return '; lost with it: log times %.3f to %.3f s' % (start * 1e-9, end * 1e-9)


def _framing(head):
    s = ReadDataStream(io.BytesIO(head))
    return s.read1(), s.read8()


def _inflate(chunk):
    """Inflate a chunk's records, never past its declared size; Damage if it lies."""
    declared = chunk.uncompressed_size
    if chunk.compression == '':
        data = chunk.data
    elif chunk.compression == 'zstd':
        try:
            reader = zstandard.ZstdDecompressor().stream_reader(
                io.BytesIO(chunk.data), read_across_frames=True)
            data = _capped(reader.read, declared)
        except zstandard.ZstdError as exc:
            raise Damage('zstd data does not inflate (%s)' % exc) from None
    elif chunk.compression == 'lz4':
        try:
            dec = lz4.frame.LZ4FrameDecompressor()
            data = dec.decompress(chunk.data, max_length=declared + 1)
        except RuntimeError as exc:
            raise Damage('lz4 data does not inflate (%s)' % exc) from None
    else:
        raise Damage('unknown compression %r' % chunk.compression[:20])
    if len(data) != declared:
        raise Damage('declares %d bytes uncompressed, holds %s'
                     % (declared, 'more' if len(data) > declared else len(data)))
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise Damage('CRC mismatch (stored %08x, computed %08x)'
                     % (chunk.uncompressed_crc, zlib.crc32(data)))
    return data


def _capped(read, declared):
    """Read at most ``declared + 1`` bytes from a decompressing reader."""
    parts, total = [], 0
    while total <= declared:
        part = read(min(_INFLATE_STEP, declared + 1 - total))
        if not part:
            break
        parts.append(part)
        total += len(part)
    return b''.join(parts)


_FRAMING = struct.Struct('<BQ')
_MESSAGE_HEAD = struct.Struct('<HIQQ')  # channel id, sequence, log time, publish time


def _chunk_records(data):
    """Return the schema, channel and message records of an inflated chunk (Damage: bad)."""
    out = []
    n, pos = len(data), 0
    framing, head = _FRAMING.unpack_from, _MESSAGE_HEAD.unpack_from
    while pos < n:
        if n - pos < 9:
            raise Damage('torn record at the end of the chunk')
        op, length = framing(data, pos)
        if length > n - pos - 9:
            raise Damage('a record inside declares length %d, past the chunk end' % length)
        if op == Opcode.MESSAGE:
            # the bulk of a chunk: its fixed fields read in place, as Message.read reads
            # them (a million tiny messages took 20 s through the library's stream)
            if length < _MESSAGE_HEAD.size:
                raise Damage('message record of %d bytes, under the %d its fields take'
                             % (length, _MESSAGE_HEAD.size))
            cid, seq, log_time, publish_time = head(data, pos + 9)
            out.append(Message(channel_id=cid, sequence=seq, log_time=log_time,
                               publish_time=publish_time,
                               data=data[pos + 9 + _MESSAGE_HEAD.size:pos + 9 + length]))
        else:
            rec = _parse(op, data[pos + 9:pos + 9 + length])
            if rec is not None:
                out.append(rec)
        pos += 9 + length
    return out


class Scan:
    """
    Read an MCAP file record by record under a Budget: ``for rec in Scan(path).records()``.

    Yields Header, Schema, Channel, Message and Metadata records in file order (the summary
    section repeats schemas and channels: a topic without messages may be only there).  Strict
    (the default): the first damage is a BagError.  ``salvage=True``: damaged chunks are
    skipped (``skipped`` lists them, with offsets and reasons) and reading goes on at the
    next good chunk; ``end`` says how the file ended: 'footer', 'torn' (a record cut off,
    as a killed writer leaves it) or 'eof'.
    """

    def __init__(self, path, budget=None, *, salvage=False):
        self.path = os.fspath(path)
        self.budget = budget or Budget()
        self.salvage = salvage
        self.skipped = []   # (offset, reason)
        self.end = None
        self.chunks = 0
        self.crc_free = False  # a chunk without a CRC was read (damage in it is invisible)

    def _fail(self, offset, reason):
        if not self.salvage:
            raise DamagedBagError('%s: truncated or corrupt at byte %d: %s'
                                  % (self.path, offset, reason))
        self.skipped.append((offset, reason))

    def records(self):
        with open(self.path, 'rb') as fh:
            self._fh = fh
            self._size = os.fstat(fh.fileno()).st_size
            if self._read_at(0, 8) != MCAP0_MAGIC:
                raise BagError('%s: not an MCAP file (no MCAP magic at its start)' % self.path)
            # a closed file ends in the magic: a record running past its end is damage
            self._closed = self._size >= 16 and self._read_at(self._size - 8, 8) == MCAP0_MAGIC
            yield from self._walk(8)

    def _read_at(self, pos, n):
        self._fh.seek(pos)
        return self._fh.read(max(0, min(n, self._size - pos)))

    def _walk(self, pos):
        limit = self.budget.chunk_bytes + MIB  # a record larger than this is not read
        while True:
            head = self._read_at(pos, 9)
            if len(head) == 0:
                self.end = 'eof'
                return
            if len(head) < 9:
                self.end = 'torn'
                self._torn(pos)
                return
            op, length = _framing(head)
            try:
                if pos + 9 + length > self._size:
                    if self._resync(pos + 1) is None and not self._closed:
                        self.end = 'torn'  # the torn end of a killed recording
                        self._torn(pos)
                        return
                    raise Damage('record length %d runs past the end of the file' % length)
                if op not in _KNOWN:
                    raise Damage('unknown record opcode 0x%02x' % op)
                if op in _READ:
                    if length > limit:
                        raise Damage('%s record of %s, over the %s a record may have'
                                     % (_name(op), size_text(length), size_text(limit)))
                    rec = _parse(op, self._read_at(pos + 9, length))
                    recs = self._open_chunk(rec, pos) if op == Opcode.CHUNK else [rec]
                    for r in recs:
                        if isinstance(r, Footer):
                            self.end = 'footer'
                            return
                        yield r
                pos += 9 + length
            except Damage as exc:
                self._fail(pos, '%s: %s%s' % (_name(op), exc,
                                              _span(op, self._read_at(pos + 9, 16))))
                nxt = self._resync(pos + 1)
                if nxt is None:
                    self.end = 'eof'
                    return
                pos = nxt

    def _torn(self, pos):
        if not self.salvage:
            raise DamagedBagError('%s: truncated or corrupt: the file ends inside the record '
                                  'at byte %d' % (self.path, pos))

    def _open_chunk(self, chunk, pos):
        if chunk.compression not in COMPRESSIONS:
            raise Damage('unknown compression %r' % chunk.compression[:20])
        refused = self.budget.refusal(chunk.uncompressed_size)
        if refused:
            if not self.salvage:
                raise BagError('%s: byte %d: chunk %s; refused before inflating it'
                               % (self.path, pos, refused))
            raise Damage(refused)
        recs = _chunk_records(_inflate(chunk))
        self.chunks += 1
        self.crc_free = self.crc_free or not chunk.uncompressed_crc
        return recs

    def _resync(self, start):
        """Offset of the next chunk record that reads whole, after damage (None: none)."""
        if not self.salvage:
            return None
        pos = start
        block = 1 << 20
        while pos < self._size:
            data = self._read_at(pos, block)
            i = data.find(bytes([Opcode.CHUNK]))
            if i < 0:
                pos += len(data)
                continue
            cand = pos + i
            if self._plausible_chunk(cand):
                return cand
            pos = cand + 1
        return None

    def _plausible_chunk(self, pos):
        head = self._read_at(pos, 9 + _CHUNK_FIXED)
        if len(head) < 9 + _CHUNK_FIXED:
            return False
        _op, length = _framing(head[:9])
        if length < _CHUNK_FIXED or pos + 9 + length > self._size \
                or length > self.budget.chunk_bytes + MIB:
            return False
        try:
            chunk = _parse(Opcode.CHUNK, self._read_at(pos + 9, length))
        except Damage:
            return False
        if (chunk.compression not in COMPRESSIONS
                or chunk.message_start_time > chunk.message_end_time
                or _CHUNK_FIXED + len(chunk.compression) + len(chunk.data) != length
                or chunk.uncompressed_size > self.budget.chunk_bytes):
            return False
        try:
            _chunk_records(_inflate(chunk))
        except Damage:
            return False
        return True


# -- writing ---------------------------------------------------------------------------------

class McapWriter:
    """
    An MCAP file as rosbag2's MCAP plugin writes it, through ``mcap.writer.Writer``.

    ``chunk_bytes``: chunk size threshold (0: no chunks, every record written as it comes;
    only for measurements: rosbag2 always chunks); ``compress``: zstd chunks.  Chunks carry CRCs
    (rosbag2 leaves them out; with them a reader can detect a damaged chunk).
    """

    def __init__(self, path, *, chunk_bytes=1 << 20, compress=False, library='crimp_twin'):
        self.path = os.fspath(path)
        self._fh = open(self.path, 'xb')
        self._writer = Writer(self._fh, chunk_size=int(chunk_bytes or 0),
                              use_chunking=bool(chunk_bytes),
                              compression=CompressionType.ZSTD if compress
                              else CompressionType.NONE,
                              index_types=IndexType.ALL, enable_crcs=True)
        self._writer.start(profile='ros2', library=library)
        self._schemas = {}

    def add_channel(self, topic, msgtype, msgdef, *, qos_text, type_hash,
                    encoding='ros2msg'):
        """Register (once) the schema of ``msgtype`` and a channel; return the channel id."""
        sid = self._schemas.get(msgtype)
        if sid is None:
            sid = self._writer.register_schema(msgtype, encoding, msgdef.encode('utf-8'))
            self._schemas[msgtype] = sid
        return self._writer.register_channel(
            topic, 'cdr', sid, metadata={'offered_qos_profiles': qos_text,
                                         'topic_type_hash': type_hash})

    def write(self, channel_id, t_ns, data, sequence=0):
        self._writer.add_message(channel_id, log_time=t_ns, data=bytes(data),
                                 publish_time=t_ns, sequence=sequence)

    def add_metadata(self, name, mapping):
        self._writer.add_metadata(name, dict(mapping))

    def flush(self):
        """Close the open chunk and hand everything to the operating system."""
        self._writer.flush()

    def close(self):
        """Write the summary and footer and close the file."""
        try:
            self._writer.finish()
            self._fh.flush()
            os.fsync(self._fh.fileno())
        finally:
            self._fh.close()

    def abort(self):
        """Close the file as it is (what was flushed stays readable to ``recover``)."""
        try:
            self._writer.flush()
        finally:
            self._fh.close()
