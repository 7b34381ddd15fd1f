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
Recover an interrupted recording (``DIR.partial``) into a readable bag ``DIR``.

What rosbag2's ``ros2 bag reindex`` does for a bag without its metadata, for the files a
killed ``BagRecorder`` leaves: an MCAP file without its summary and footer (possibly
ending in a torn record), or an sqlite3 file whose last transaction was never committed.
Every complete chunk (every committed message) is read and written again, with the same
topics, types, QoS and bytes, into a new bag with its metadata; the ``custom_data`` are
taken from the ``/metadata`` message the recorder wrote first.  The partial folder is
left as it was.
"""

import io
import os
import shutil
import sqlite3
import struct

from . import convert
from .errors import BagError
from .writer import PARTIAL_SUFFIX, STORAGES

MCAP_MAGIC = b'\x89MCAP0\r\n'
OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x03, 0x04, 0x05, 0x06
METADATA_TOPIC = '/metadata'


class _Conn:
    """A topic as found on disk: name, type, definition, hash and QoS text."""

    def __init__(self, topic, msgtype, msgdef, qos_text, digest=None):
        self.topic = topic
        self.msgtype = msgtype
        self.msgdef = msgdef
        self.qos_text = qos_text
        self.digest = digest


def _string(bio):
    (n,) = struct.unpack('<I', _exact(bio, 4))
    return _exact(bio, n).decode('utf-8')


def _exact(bio, n):
    data = bio.read(n)
    if len(data) != n:
        raise EOFError
    return data


def _records(bio):
    """Yield (opcode, body) of the complete records of an MCAP stream; stop at a torn one."""
    while True:
        head = bio.read(9)
        if len(head) < 9:
            return
        op, n = struct.unpack('<BQ', head)
        body = bio.read(n)
        if len(body) < n:
            return
        yield op, body


def _chunk_records(body):
    from rosbags.rosbag2.storage_mcap import decompress

    bio = io.BytesIO(body)
    bio.read(16)  # message start and end time
    size, crc = struct.unpack('<QI', _exact(bio, 12))
    compression = _string(bio)
    (n,) = struct.unpack('<Q', _exact(bio, 8))
    data = decompress(_exact(bio, n), compression, size, crc)
    return _records(io.BytesIO(data))


def read_mcap(path):
    """Return ({channel id: _Conn}, [(channel id, log time ns, bytes), ...]) of an MCAP."""
    schemas, conns, msgs = {}, {}, []
    with open(path, 'rb') as bio:
        if bio.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise BagError('%s: not an MCAP file (no magic)' % path)
        for op, body in _records(bio):
            if op != OP_CHUNK:
                continue  # header, message indexes: rebuilt by the writer
            try:
                for sub, rec in _chunk_records(body):
                    b = io.BytesIO(rec)
                    if sub == OP_SCHEMA:
                        (sid,) = struct.unpack('<H', _exact(b, 2))
                        name = _string(b)
                        _string(b)  # schema encoding: ros2msg or ros2idl
                        (n,) = struct.unpack('<I', _exact(b, 4))
                        schemas[sid] = (name, _exact(b, n).decode('utf-8'))
                    elif sub == OP_CHANNEL:
                        cid, sid = struct.unpack('<HH', _exact(b, 4))
                        topic = _string(b)
                        _string(b)  # message encoding: cdr
                        (n,) = struct.unpack('<I', _exact(b, 4))
                        meta = io.BytesIO(_exact(b, n))
                        qos = ''
                        while meta.tell() < n:
                            key, value = _string(meta), _string(meta)
                            if key == 'offered_qos_profiles':
                                qos = value
                        name, msgdef = schemas.get(sid, ('', ''))
                        conns[cid] = _Conn(topic, name, msgdef, qos)
                    elif sub == OP_MESSAGE:
                        cid, _seq, log_ns, _pub = struct.unpack('<HIQQ', _exact(b, 22))
                        msgs.append((cid, log_ns, rec[22:]))
            except (EOFError, ValueError, KeyError, struct.error, UnicodeDecodeError):
                break  # a damaged chunk: what follows it is not trusted either
    return conns, msgs


def read_sqlite(path):
    """Return ({topic id: _Conn}, [(topic id, timestamp ns, bytes), ...]) of the committed."""
    try:
        db = sqlite3.connect(path)  # rolls back a transaction the killed writer left open
        try:
            defs = {row[0]: row[1] for row in db.execute(
                'SELECT topic_type, encoded_message_definition FROM message_definitions')}
            conns = {row[0]: _Conn(row[1], row[2], defs.get(row[2], ''), row[3], row[4])
                     for row in db.execute('SELECT id, name, type, offered_qos_profiles, '
                                           'type_description_hash FROM topics')}
            msgs = list(db.execute('SELECT topic_id, timestamp, data FROM messages '
                                   'ORDER BY id'))
        finally:
            db.close()
    except sqlite3.Error as exc:
        raise BagError('%s: cannot read the sqlite3 file (%s)' % (path, exc)) from None
    return conns, msgs


def _distro_of(conns):
    """Return the distro whose message definitions are those on disk (or the default)."""
    for distro in ('kilted', 'jazzy', 'humble'):
        store = convert.typestore(distro)
        try:
            if all(store.generate_msgdef(c.msgtype, ros_version=2)[0] == c.msgdef
                   for c in conns.values()):
                return distro
        except Exception:  # noqa: B902  (a type this store does not know)
            continue
    return convert.DEFAULT_DISTRO


def _custom_data(conns, msgs):
    meta = [cid for cid, c in conns.items() if c.topic == METADATA_TOPIC]
    if not meta:
        return {}
    store = convert.typestore(_distro_of(conns))
    for cid, _t, data in msgs:
        if cid == meta[0]:
            text = store.deserialize_cdr(bytes(data), 'std_msgs/msg/String').data
            return dict(line.split(': ', 1) for line in text.splitlines() if ': ' in line)
    return {}


def storage_file(partial):
    """Return (storage, file) of the bag inside ``partial``."""
    inner = os.path.join(partial, os.path.basename(partial[:-len(PARTIAL_SUFFIX)]))
    for storage, ext in (('mcap', '.mcap'), ('sqlite3', '.db3')):
        path = os.path.join(inner, os.path.basename(inner) + ext)
        if os.path.isfile(path):
            return storage, path
    raise BagError('%s: no %s.mcap or .db3 inside (not a crimp_twin recording)'
                   % (partial, inner))


def recover(partial, out=None):
    """
    Write the readable part of the recording ``partial`` as the bag ``out``.

    Parameters
    ----------
    partial : str
        An interrupted recording's folder, ``DIR.partial``.
    out : str, optional
        Bag folder to create (default: ``DIR``); it must not exist.

    Returns
    -------
    tuple
        (bag path, messages recovered, last log time [ns] or None)

    """
    from rosbags.rosbag2 import Writer
    from rosbags.rosbag2.metadata import parse_qos

    partial = os.fspath(partial).rstrip('/')
    if not partial.endswith(PARTIAL_SUFFIX):
        raise BagError('%s: expected an interrupted recording DIR%s' % (partial, PARTIAL_SUFFIX))
    if not os.path.isdir(partial):
        raise BagError('%s: no such folder' % partial)
    out = os.fspath(out or partial[:-len(PARTIAL_SUFFIX)]).rstrip('/')
    if os.path.lexists(out):
        raise BagError('%s: exists already, not overwriting' % out)
    storage, path = storage_file(partial)
    conns, msgs = read_mcap(path) if storage == 'mcap' else read_sqlite(path)
    if not msgs:
        raise BagError('%s: no complete chunk or committed message on disk' % path)
    distro = _distro_of(conns)
    store = convert.typestore(distro)
    writer = Writer(out, version=convert.BAG_VERSION[distro], storage_plugin=STORAGES[storage])
    for key, value in _custom_data(conns, msgs).items():
        writer.set_custom_data(key, value)
    try:
        writer.open()
        made = {}
        for cid, c in sorted(conns.items()):
            kwargs = ({'msgdef': c.msgdef, 'rihs01': c.digest} if c.digest and c.msgdef
                      else {'typestore': store})
            made[cid] = writer.add_connection(
                c.topic, c.msgtype, serialization_format='cdr',
                offered_qos_profiles=parse_qos(c.qos_text) if c.qos_text else [], **kwargs)
        for cid, t_ns, data in msgs:
            if cid in made:
                writer.write(made[cid], t_ns, data)
        writer.close()
    except Exception as exc:  # noqa: B902  (rosbags raises several kinds)
        shutil.rmtree(out, ignore_errors=True)  # created above: no half bag under DIR
        raise BagError('%s: cannot write the recovered bag (%s)' % (out, exc)) from None
    return out, len(msgs), max(t for _, t, _ in msgs)
