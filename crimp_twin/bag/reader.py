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
Read the node's topics from a bag into arrays; unusable input is one BagError line.

Times are integer nanoseconds: the header stamp for stamped types (``stamps='header'``),
else the bag's log (receive) time.  Checks: the bag exists and opens, the wanted topics are
present with the expected types and have messages, every message decodes, the number read
matches the bag's index (a truncated storage file reads short), stamps never go backwards.
"""

import array
import contextlib
import dataclasses
import os
import re
import sqlite3

import numpy as np
from rosbags.rosbag2 import Reader

from . import convert, mcapio, rosbag2
from .errors import BagError, DamagedBagError
from .storage import PARTIAL_SUFFIX, storage_of_file
from .topics import (BATTERY_STATE, BOOL, BY_KEY, FLOAT64, FLUID_PRESSURE, JOINT_STATE, STRING,
                     TEMPERATURE, TEMPERATURE_KEYS)

# topic key -> fields read from it, each (field name, extractor)
FIELDS = {
    'trigger': (('value', convert.data),),
    'retract': (('value', convert.data),),
    'battery_voltage': (('value', convert.data),),
    'pump_pressure': (('value', convert.fluid_pressure),),
    'cylinder_pressure': (('value', convert.fluid_pressure),),
    'pressure_sensor': (('value', convert.fluid_pressure),),
    'ram': (('position', convert.joint_position), ('velocity', convert.joint_velocity),
            ('effort', convert.joint_effort)),
    'motor': (('position', convert.joint_position), ('velocity', convert.joint_velocity),
              ('effort', convert.joint_effort)),
    'motor_current': (('value', convert.data),),
    'energy': (('value', convert.data),),
    # the node on a pack: the pack's terminal voltage, charge and temperatures (twin/heat.py)
    'battery': (('voltage', lambda msg: float(msg.voltage)),
                ('percentage', lambda msg: float(msg.percentage)),
                ('temperature', lambda msg: float(msg.temperature)),
                ('cell_temperature_max', lambda msg: (float(max(msg.cell_temperature))
                                                      if len(msg.cell_temperature)
                                                      else float('nan')))),
    'winding_temperature': (('value', lambda msg: float(msg.temperature)),),
    'oil_temperature': (('value', lambda msg: float(msg.temperature)),),
}
# other message types a real tool's bag may carry for a topic key: type -> extractor
ALTERNATIVES = {
    'battery_voltage': {BATTERY_STATE: lambda msg: float(msg.voltage)},
    # BatteryState's current is negative while discharging; the motor draws it
    'motor_current': {BATTERY_STATE: lambda msg: -float(msg.current)},
}
STAMPED = (FLUID_PRESSURE, JOINT_STATE, BATTERY_STATE, TEMPERATURE)
_READ_ERRORS = (Exception,)


@dataclasses.dataclass
class Series:
    """One topic's samples: times [ns] and named float columns."""

    topic: str
    msgtype: str
    t_ns: np.ndarray
    columns: dict
    text: list = dataclasses.field(default_factory=list)

    @property
    def size(self):
        return int(self.t_ns.size)


@dataclasses.dataclass
class Recording:
    """The topics read from one bag."""

    path: str
    storage: str
    topics: dict            # every topic in the bag: name -> message type
    series: dict            # topic key -> Series
    custom_data: dict
    start_ns: int
    # key -> (its own topic, the topic read instead): read_bag's ``fallbacks``
    substituted: dict = dataclasses.field(default_factory=dict)

    def metadata_text(self):
        """Return the bag's custom_data as 'key: value' lines."""
        return '\n'.join('%s: %s' % kv for kv in sorted(self.custom_data.items()))

    def terminal_pack(self, default):
        """
        Return the pack whose terminal voltage the recorded battery_voltage is, else None.

        The node on a pack (its BatteryState read for battery_voltage: ``substituted``) and
        the node whose ``battery_source`` is ``topic`` (a terminal voltage at the tool,
        docs/node.md) record a terminal voltage; their bags name the pack in custom_data
        (``battery_pack``), a bag of a node that did not: ``default``.  A tool's voltage
        topic, or the ideal source's: None, the source behind the lumped fit.
        """
        source = self.custom_data.get('battery_source')
        if 'battery_voltage' in self.substituted or source in ('pack', 'topic'):
            return self.custom_data.get('battery_pack') or default
        return None


def default_names():
    """Topic key -> the node's bag topic name."""
    # (the node's temperatures on a pack are read where a bag has them)
    temperatures = {k for k, _ in TEMPERATURE_KEYS}
    return {k: t.name for k, t in BY_KEY.items()
            if t.role in ('input', 'output') or k in temperatures}


# what the node's recorder writes as custom_data 'source' (node.recording)
_SOURCE = re.compile(r'^crimp_twin sim node (/\S*?)/[^/\s]+$')


def recorded_namespace(path):
    """
    Return the namespace of the sim node that recorded the bag ``path`` ('' for the root).

    From the ``source`` its recorder writes into custom_data ('crimp_twin sim node
    /t1/crimp_twin': '/t1'), read from metadata.yaml; '' when the bag does not say (or its
    metadata.yaml does not read: ``read_bag`` then says why).
    """
    folder = os.fspath(path)
    if not os.path.isdir(folder):
        return ''
    try:
        info = rosbag2.read_metadata_yaml(folder) or {}
    except BagError:
        return ''
    custom = info.get('custom_data')
    found = _SOURCE.match(str(custom.get('source', ''))) if isinstance(custom, dict) else None
    return found.group(1) if found else ''


def _storage_of(path):
    if os.path.isdir(path):
        for name in os.listdir(path):
            if storage_of_file(name):
                return storage_of_file(name)
        return 'unknown'
    return storage_of_file(path) or 'unknown'


def _one_line(exc):
    text = str(exc).strip().splitlines()
    return (text[0] if text else type(exc).__name__).rstrip('.')


def read_bag(path, names=None, *, required=(), optional=None, stamps='header', joints=None,
             budget=None, fallbacks=None):
    """
    Read topics of a bag; return a Recording.

    Parameters
    ----------
    path : str
        Bag folder (or a single .mcap / .db3 file).
    names : dict, optional
        Topic key -> bag topic name (default: the node's names).
    required : iterable of str
        Keys that must be present with messages.
    optional : iterable of str, optional
        Further keys read when present (default: all other known keys).
    stamps : {'header', 'log'}
        Time source of stamped messages.
    joints : dict, optional
        Topic key -> joint name read from a JointState (default: the key, or the only
        joint of a one-joint message); a missing joint is a BagError naming the joints.
    budget : mcapio.Budget, optional
        Decompression budget of an MCAP bag (default: ``mcapio.Budget()``).
    fallbacks : dict, optional
        Key -> a bag topic read for it when its own topic has no messages, if that topic
        is of one of the key's alternative types (``ALTERNATIVES``): the node on a pack
        publishes no ``battery_voltage`` but the pack's BatteryState on ``/battery``.
        Recording.substituted says which were read so.

    Returns
    -------
    Recording

    """
    path = os.fspath(path)
    names = dict(default_names(), **(names or {}))
    required = list(required)
    optional = [k for k in (names if optional is None else optional) if k not in required]
    wanted = {k: names[k] for k in required + optional if k in BY_KEY}
    if not os.path.exists(path):
        raise BagError('%s: no such bag' % path)
    interrupted = interrupted_recording(path)
    if interrupted:
        raise BagError(interrupted)
    first = wanted[required[0]] if required else ', '.join(sorted(wanted.values()))
    try:
        try:
            source = open_source(path, budget,
                                 set(wanted.values()) | set((fallbacks or {}).values()))
        except BagError as exc:
            text = str(exc)
            text = text[len(path) + 2:] if text.startswith(path + ': ') else text
            raise type(exc)('%s: topic %s: %s' % (path, first, text)) from None
        except _READ_ERRORS as exc:
            raise DamagedBagError('%s: topic %s: cannot read the bag, truncated or corrupt (%s)'
                                  % (path, first, _one_line(exc))) from None
        try:
            return _read(source, path, wanted, required, stamps, joints or {},
                         fallbacks or {})
        finally:
            source.close()
    except DamagedBagError as exc:
        if _storage_of(path) != 'mcap':  # (a truncated sqlite3 file does not open at all)
            raise
        # the way forward (issue 29): recover keeps every chunk that reads whole
        folder = path if os.path.isdir(path) else os.path.dirname(os.path.abspath(path))
        raise DamagedBagError('%s; `python -m crimp_twin recover %s` salvages what reads '
                              'whole' % (exc, folder.rstrip('/'))) from None


def interrupted_recording(path):
    """
    Say how to recover ``path`` if it is an interrupted recording, else return None.

    ``DIR.partial`` (or the ``DIR.partial/DIR`` inside it) without a metadata.yaml is what
    a killed or failed recording leaves: 'PATH: an interrupted recording ...: make it a bag
    with `python -m crimp_twin recover DIR.partial`'.
    """
    path = os.fspath(path)
    partial = [p for p in (path.rstrip('/'), os.path.dirname(path.rstrip('/')))
               if p.endswith(PARTIAL_SUFFIX)]
    if partial and os.path.isdir(path) and not os.path.isfile(
            os.path.join(path, 'metadata.yaml')):
        return ('%s: an interrupted recording (no metadata.yaml): make it a bag with '
                '`python -m crimp_twin recover %s`' % (path, partial[0]))
    return None


class Messages:
    """
    The messages of one topic as they were read: log times [ns] and the CDR bytes end to end.

    Compact (8 + 8 bytes and the message per message; a Python object per message cost ten
    times that): ``times`` and ``ends`` are int64 arrays, message i is
    ``data[ends[i - 1]:ends[i]]``.
    """

    def __init__(self):
        self.times = array.array('q')
        self.ends = array.array('q')
        self.data = bytearray()

    def __len__(self):
        return len(self.times)

    def add(self, t_ns, data):
        self.times.append(t_ns)
        self.data += data
        self.ends.append(len(self.data))

    def extend(self, other):
        for i, t_ns in enumerate(other.times):
            self.add(t_ns, other.message(i))

    def message(self, i):
        return bytes(self.data[self.ends[i - 1] if i else 0:self.ends[i]])

    def in_time_order(self):
        """Return the same messages in log time order (stable)."""
        order = np.argsort(np.frombuffer(self.times, dtype=np.int64), kind='stable')
        out = Messages()
        for i in order:
            out.add(self.times[i], self.message(i))
        return out


class Connection:
    """A topic of a bag: id, name, type and the message count its index lists (or 0)."""

    def __init__(self, cid, topic, msgtype, msgcount=0):
        self.id = cid
        self.topic = topic
        self.msgtype = msgtype
        self.msgcount = msgcount


class McapSource:
    """
    The messages of an MCAP bag, read with ``mcapio.Scan`` under a decompression budget.

    One pass over the files; the messages of ``topics`` (names; None: all) are kept per
    channel as a Messages (log times, CDR bytes end to end), the others only counted (a
    million tiny messages: about 30 MB, where a list of them took 400).
    """

    storage = 'mcap'

    def __init__(self, files, info, budget=None, topics=None):
        budget = budget or mcapio.Budget()
        counts = {}
        custom = {}
        if info is not None:
            for t in info.get('topics_with_message_count') or []:
                meta = t.get('topic_metadata') or {}
                counts[meta.get('name')] = int(t.get('message_count') or 0)
            custom = dict(info.get('custom_data') or {})
        self.connections, self.raw = [], {}
        by_key = {}
        count = 0

        def connection(ch):
            key = (ch.topic, schemas.get(ch.schema_id, ''))
            if key not in by_key:
                by_key[key] = Connection(len(by_key) + 1, key[0], key[1],
                                         counts.get(key[0], 0))
                self.connections.append(by_key[key])
                self.raw[by_key[key].id] = Messages()
            return by_key[key]
        for path in files:
            schemas, channels = {}, {}
            for rec in mcapio.Scan(path, budget).records():
                if isinstance(rec, mcapio.Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, mcapio.Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, mcapio.Message):
                    ch = channels.get(rec.channel_id)
                    if ch is None:
                        raise BagError('%s: a message on channel %d, which no channel record '
                                       'declares' % (path, rec.channel_id))
                    count += 1
                    if topics is None or ch.topic in topics:
                        self.raw[connection(ch).id].add(rec.log_time, rec.data)
                elif isinstance(rec, mcapio.Metadata) and rec.name == 'rosbag2' and not info:
                    custom.update(_custom_of_record(rec))
            for ch in channels.values():  # topics without messages are topics too
                connection(ch)
        self.message_count = count
        self.custom_data = {str(k): str(v) for k, v in custom.items()}

    def close(self):
        self.raw = {}

    def columns(self, connections):
        """Yield (connection, Messages) of each connection."""
        for c in connections:
            yield c, self.raw[c.id]


def _custom_of_record(rec):
    try:
        doc = rosbag2.load_yaml(rec.metadata.get('serialized_metadata') or '',
                                'the rosbag2 metadata record') or {}
    except BagError:
        return {}
    return dict(doc.get('custom_data') or {}) if isinstance(doc, dict) else {}


class Sqlite3Source:
    """The messages of an sqlite3 bag, through rosbags' Reader."""

    storage = 'sqlite3'

    def __init__(self, path, info):
        if info is not None and (info.get('compression_mode') or ''):
            raise BagError('%s: a compressed sqlite3 bag (compression_mode %s) is not read: '
                           'decompress it first (ros2 bag convert)'
                           % (path, info.get('compression_mode')))
        for db in ([path] if os.path.isfile(path) else sorted(
                os.path.join(path, n) for n in os.listdir(path) if n.endswith('.db3'))):
            check_sqlite_tables(db)
        self.reader = Reader(path)
        self.reader.open()
        self.connections = [Connection(c.id, c.topic, c.msgtype, c.msgcount)
                            for c in self.reader.connections]
        self.message_count = self.reader.message_count
        self.custom_data = dict((info or {}).get('custom_data') or {})
        self._by_id = {c.id: c for c in self.reader.connections}

    def columns(self, connections):
        """Yield (connection, Messages) of each connection."""
        wanted = [self._by_id[c.id] for c in connections]
        out = {c.id: Messages() for c in connections}
        for conn, t_ns, data in self.reader.messages(connections=wanted):
            out[conn.id].add(t_ns, data)
        for c in connections:
            yield c, out[c.id]

    def close(self):
        if self.reader.is_open:
            self.reader.close()


# the tables and columns of rosbag2's sqlite3 schema that a reader needs (every version)
SQLITE_TABLES = {'topics': ('id', 'name', 'type', 'serialization_format'),
                 'messages': ('id', 'topic_id', 'timestamp', 'data')}


def check_sqlite_tables(db):
    """Raise a BagError naming the table or column of rosbag2's schema ``db`` lacks."""
    try:
        with contextlib.closing(sqlite3.connect('file:%s?mode=ro' % db, uri=True)) as con:
            tables = {r[0] for r in con.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
            for table, needed in SQLITE_TABLES.items():
                if table not in tables:
                    raise BagError('%s: not a rosbag2 sqlite3 file: it has no table %r (its '
                                   'tables: %s)' % (db, table, ', '.join(sorted(tables))
                                                    or 'none'))
                cols = [r[1] for r in con.execute('PRAGMA table_info(%s)' % table)]
                missing = [c for c in needed if c not in cols]
                if missing:
                    raise BagError('%s: not a rosbag2 sqlite3 file: its table %r has no column '
                                   '%r (its columns: %s)' % (db, table, missing[0],
                                                             ', '.join(cols)))
    except sqlite3.Error as exc:
        raise DamagedBagError('%s: sqlite3 file truncated or corrupt (%s)' % (db, exc)) from None


def open_source(path, budget=None, topics=None):
    """
    Open a bag folder or storage file for reading: an McapSource or Sqlite3Source.

    ``topics``: the names whose messages an MCAP bag keeps (None: all).
    """
    storage = _storage_of(path)
    folder = path if os.path.isdir(path) else None
    try:
        info = rosbag2.read_metadata_yaml(folder) if folder else None
    except BagError as exc:
        raise BagError('%s: %s' % (path, exc)) from None
    except Exception as exc:  # noqa: B902  (yaml and file errors)
        raise BagError('%s: unreadable metadata.yaml (%s)' % (path, _one_line(exc))) from None
    if storage == 'mcap':
        if folder is None:
            return McapSource([path], None, budget, topics)
        listed = [os.path.join(folder, p) for p in (info or {}).get('relative_file_paths') or []]
        files = [p for p in listed if p.endswith('.mcap')] or sorted(
            os.path.join(folder, n) for n in os.listdir(folder) if n.endswith('.mcap'))
        missing = [p for p in files if not os.path.isfile(p)]
        if missing:
            raise BagError('%s: storage file %s is missing' % (path, missing[0]))
        return McapSource(files, info, budget, topics)
    if storage == 'sqlite3':
        return Sqlite3Source(path, info)
    raise BagError('%s: %s' % (path, folder and rosbag2.missing_storage(folder, info)
                               or 'no .mcap or .db3 storage file (not a rosbag2 bag)'))


def _substitute(reader, wanted, fallbacks):
    """Point each key with a fallback at it where its own topic has no messages."""
    raw = getattr(reader, 'raw', {})  # (an MCAP file without metadata.yaml lists no counts)

    def count(c):
        return c.msgcount or (len(raw[c.id]) if c.id in raw else 0)
    substituted = {}
    for key, alt in fallbacks.items():
        if key not in wanted:
            continue
        if sum(count(c) for c in reader.connections if c.topic == wanted[key]):
            continue
        if any(c.topic == alt and count(c) and c.msgtype in ALTERNATIVES.get(key, {})
               for c in reader.connections):
            substituted[key] = (wanted[key], alt)
            wanted[key] = alt
    return substituted


def _read(reader, path, wanted, required, stamps, joints, fallbacks):
    topics = {c.topic: c.msgtype for c in reader.connections}
    if reader.message_count == 0:
        first = wanted[required[0]] if required else 'any topic'
        raise BagError('%s: topic %s: empty bag (no messages on any topic)' % (path, first))
    wanted = dict(wanted)
    substituted = _substitute(reader, wanted, fallbacks)
    conns = {}
    for key, name in wanted.items():
        found = [c for c in reader.connections if c.topic == name]
        if not found:
            if key in required:
                raise BagError('%s: topic %s: not in the bag (it has %s)'
                               % (path, name, ', '.join(sorted(topics)) or 'no topics'))
            continue
        expected = BY_KEY[key].msgtype
        accepted = [expected] + sorted(ALTERNATIVES.get(key, ()))
        for c in found:
            if c.msgtype not in accepted:
                raise BagError('%s: topic %s: message type %s, expected %s'
                               % (path, name, c.msgtype, ' or '.join(accepted)))
        conns[key] = found
    by_id = {}  # one topic may feed several keys (a BatteryState: voltage and current)
    for key, cs in conns.items():
        for c in cs:
            by_id.setdefault(c.id, []).append(key)
    store = convert.typestore(convert.DEFAULT_DISTRO)
    raw = {}
    selected = list({c.id: c for cs in conns.values() for c in cs}.values())
    current = None
    try:
        for conn, msgs in reader.columns(selected):
            current = conn.topic
            for key in by_id[conn.id]:
                if key in raw:  # (one topic of two types)
                    raw[key].extend(msgs)
                else:
                    raw[key] = msgs
    except _READ_ERRORS as exc:
        raise DamagedBagError('%s: topic %s: storage file truncated or corrupt (%s)'
                              % (path, current or ', '.join(sorted(set(wanted.values()))),
                                 _one_line(exc))) from None
    series = {}
    for key, cs in conns.items():
        name = cs[0].topic
        listed = sum(c.msgcount for c in cs)
        msgs = raw.get(key, Messages())
        if len(cs) > 1:  # (one topic of two types: in log time order, as a bag plays it)
            msgs = msgs.in_time_order()
        if listed and len(msgs) < listed:
            raise DamagedBagError('%s: topic %s: only %d of the %d indexed messages are '
                                  'readable, the storage file is truncated or corrupt'
                                  % (path, name, len(msgs), listed))
        if not len(msgs):
            if key in required:
                raise BagError('%s: topic %s: no messages' % (path, name))
            continue
        series[key] = _decode(path, name, key, cs[0].msgtype, msgs, store, stamps,
                              joints.get(key))
    start = min((int(s.t_ns[0]) for s in series.values() if s.size), default=0)
    return Recording(path=path, storage=reader.storage, topics=topics, series=series,
                     custom_data=dict(reader.custom_data), start_ns=start,
                     substituted=substituted)


def _joint_index(path, name, key, names, joint, chosen):
    """Index of the joint read from a JointState; BagError if it is not there."""
    if joint in names:
        return names.index(joint)
    if len(names) == 1 and not chosen:
        return 0  # a one-joint message: whatever its joint is called
    raise BagError('%s: topic %s: no joint %r in its JointState (joints: %s); choose one '
                   'with --joint %s=NAME' % (path, name, joint, ', '.join(names) or 'none',
                                             key))


# CDR of the fixed-size std_msgs a bag holds most of: the little-endian encapsulation header
# (as rmw writes it), then the value: (value dtype, the sizes a message may have with its
# trailing alignment padding)
_CDR_LE = b'\x00\x01\x00\x00'
_FIXED = {FLOAT64: ('<f8', (12,)), BOOL: ('u1', (5, 6, 7, 8))}


def _fixed_values(msgtype, msgs):
    """
    Return the values of Float64 or Bool messages, read in place with numpy.

    None if they are not all one size of little-endian CDR (then rosbags decodes them one
    by one).  What rosbags' ``deserialize_cdr`` gives (``msg.data``; a Bool is any byte but 0),
    without a Python object per message: a million of them in a fraction of a second.
    """
    if msgtype not in _FIXED or not len(msgs):
        return None
    kind, sizes = _FIXED[msgtype]
    size = msgs.ends[0]
    ends = np.frombuffer(msgs.ends, dtype=np.int64)
    if size not in sizes or ends[-1] != size * ends.size or np.any(np.diff(ends) != size):
        return None
    layout = np.dtype({'names': ['head', 'value'], 'formats': ['<u4', kind],
                       'offsets': [0, 4], 'itemsize': size})
    rows = np.frombuffer(msgs.data, dtype=layout)
    if np.any(rows['head'] != np.frombuffer(_CDR_LE, '<u4')[0]):
        return None
    value = rows['value']
    return (value != 0).astype(float) if msgtype == BOOL else value.astype(float)


def _decode(path, name, key, msgtype, msgs, store, stamps, joint=None):
    n = len(msgs)
    t_ns = np.empty(n, dtype=np.int64)
    fields = FIELDS.get(key, ())
    if msgtype in ALTERNATIVES.get(key, {}):
        fields = (('value', ALTERNATIVES[key][msgtype]),)
    use_header = stamps == 'header' and msgtype in STAMPED
    if not use_header:  # log stamps are known before decoding: refused before it (issue 29)
        _check_order(path, name, 'log', np.frombuffer(msgs.times, dtype=np.int64))
    fast = _fixed_values(msgtype, msgs) if fields == (('value', convert.data),) else None
    if fast is not None:
        cols = {'value': fast}
        t_ns[:] = np.frombuffer(msgs.times, dtype=np.int64)
        text = []
    else:
        cols, text = _decode_each(path, name, key, msgtype, msgs, store, use_header, joint,
                                  fields, t_ns)
    if use_header:
        _check_order(path, name, 'header', t_ns)
    return Series(topic=name, msgtype=msgtype, t_ns=t_ns, columns=cols, text=text)


def _check_order(path, name, kind, t_ns):
    """Raise a BagError at the first stamp of ``t_ns`` that goes backwards."""
    if t_ns.size > 1:
        back = np.flatnonzero(t_ns[1:] < t_ns[:-1])
        if back.size:
            j = int(back[0]) + 1
            raise BagError('%s: topic %s: %s stamps go backwards at message %d (%.6f s < %.6f s)'
                           % (path, name, kind, j, t_ns[j] * 1e-9, t_ns[j - 1] * 1e-9))


def _decode_each(path, name, key, msgtype, msgs, store, use_header, joint, fields, t_ns):
    """Decode message by message with rosbags; fill ``t_ns``; return (columns, text)."""
    n = len(msgs)
    cols = {f: np.empty(n) for f, _ in fields}
    text = []
    chosen = joint is not None
    if msgtype == JOINT_STATE and joint is None:
        joint = BY_KEY[key].name.lstrip('/')
    for i in range(n):
        try:
            msg = store.deserialize_cdr(msgs.message(i), msgtype)
        except _READ_ERRORS as exc:
            raise BagError('%s: topic %s: message %d does not decode as %s (%s)'
                           % (path, name, i, msgtype, _one_line(exc))) from None
        t_ns[i] = convert.stamp_ns(msg) if use_header else msgs.times[i]
        if msgtype == JOINT_STATE and 'position' in cols:
            j = _joint_index(path, name, key, list(msg.name), joint, chosen)
            cols['position'][i] = msg.position[j] if len(msg.position) > j else np.nan
            cols['velocity'][i] = msg.velocity[j] if len(msg.velocity) > j else np.nan
            cols['effort'][i] = msg.effort[j] if len(msg.effort) > j else np.nan
            continue
        for f, get in fields:
            cols[f][i] = get(msg)
        if msgtype == STRING:
            text.append(str(msg.data))
    return cols, text


__all__ = ['BOOL', 'FLOAT64', 'read_bag', 'Recording', 'Series']
