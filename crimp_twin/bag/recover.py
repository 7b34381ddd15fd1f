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
Recover an interrupted or damaged recording (``DIR.partial``, or a damaged bag) into a bag.

What rosbag2's ``ros2 bag reindex`` does for a bag without its metadata, for the files a
killed recorder leaves (an MCAP file without its summary and footer, possibly ending in a
torn record; an sqlite3 file whose last transaction was never committed) and for damaged
ones.  MCAP is read with ``mcapio.Scan`` (the ``mcap`` library's records, under the
decompression budget): every chunk that reads whole is kept, before and after a damaged
one (a bad CRC, a size it does not hold, a record length past the end), and every skipped
chunk is reported.  sqlite3 is read with plain ``sqlite3`` (which rolls back what was never
committed).  Topics, types, message definitions, type hashes, QoS, the ROS distribution
and custom_data are those of the original (its MCAP ``rosbag2`` metadata record, or its
sqlite3 schema and metadata tables), the message bytes unchanged.

The bag is written into ``DIR.recovering/`` and renamed to ``DIR`` only once complete: a
killed ``recover`` leaves no folder that looks like a bag, and the next run starts over.
The partial folder is left as it was.  A bit flip inside a chunk written without a CRC
(rosbag2's default) cannot be detected by any reader: such a chunk is recovered as read.
"""

import contextlib
import os
import shutil
import sqlite3

from . import convert, mcapio, rosbag2
from .errors import BagError
from .reader import check_sqlite_tables
from .storage import EXTENSIONS, PARTIAL_SUFFIX
from .writer import BagWriter

RECOVERING_SUFFIX = '.recovering'
RECOVERED_SUFFIX = '.recovered'  # (the default output of a damaged bag not named DIR.partial)
_MAX_LISTED = 5  # skipped chunks named one by one in the report


class Topic:
    """A topic as found on disk: name, type, definition (and its encoding), hash, QoS."""

    def __init__(self, name, msgtype, msgdef='', encoding='ros2msg', digest='', qos=()):
        self.name = name
        self.msgtype = msgtype
        self.msgdef = msgdef
        self.encoding = encoding or 'ros2msg'
        self.digest = digest or ''
        self.qos = list(qos)


class Report:
    """What ``recover`` did: the bag, messages kept, what it skipped, how the file ended."""

    def __init__(self, out, storage):
        self.out = out
        self.storage = storage
        self.count = 0
        self.last_ns = None
        self.chunks = 0
        self.skipped = []      # (file, byte offset, reason)
        self.unrecoverable = []  # topics that could not be written, with the reason
        self.end = None
        self.crc_free = False  # a chunk without CRC was kept (a bit flip would pass)

    def lines(self):
        """Return the report for people, one line per fact."""
        last = '' if self.last_ns is None else ' (last log time %.3f s)' % (self.last_ns * 1e-9)
        out = ['recovered %d messages into %s%s' % (self.count, self.out, last)]
        if self.storage == 'mcap':
            out.append('%d chunk(s) read whole; %d skipped%s'
                       % (self.chunks, len(self.skipped), ':' if self.skipped else ''))
        for path, offset, reason in self.skipped[:_MAX_LISTED]:
            name = os.path.basename(path)
            out.append('  skipped at byte %d of %s: %s' % (offset, name, reason))
        if len(self.skipped) > _MAX_LISTED:
            out.append('  ... and %d more' % (len(self.skipped) - _MAX_LISTED))
        for line in self.unrecoverable:
            out.append('  not recovered: %s' % line)
        if self.end == 'torn':
            out.append('the file ends in a torn record (a killed recording): dropped')
        if self.crc_free:
            out.append('note: some chunks carry no CRC; a bit flip inside them cannot be '
                       'detected and would be recovered as read')
        return out


def _inner_files(partial):
    """Return (storage, [files]) of the storage files inside ``partial`` (or a bag folder)."""
    name = os.path.basename(partial[:-len(PARTIAL_SUFFIX)] if partial.endswith(PARTIAL_SUFFIX)
                            else partial)
    folders = [os.path.join(partial, name)]
    with contextlib.suppress(OSError):
        folders += sorted(os.path.join(partial, n) for n in os.listdir(partial)
                          if os.path.isdir(os.path.join(partial, n)))
    folders.append(partial)
    folders = [f for f in folders if os.path.isdir(f)]
    for folder in folders:
        names = sorted(os.listdir(folder))
        for storage, ext in EXTENSIONS.items():
            found = [os.path.join(folder, n) for n in names
                     if n.endswith(ext) and os.path.isfile(os.path.join(folder, n))]
            if found:
                return storage, found
    for folder in folders:  # a bag's metadata.yaml without its files: name them
        try:
            problem = rosbag2.missing_storage(folder, rosbag2.read_metadata_yaml(folder))
        except Exception:  # noqa: B902  (unreadable yaml: no more to say than below)
            problem = None
        if problem:
            raise BagError('%s: %s' % (partial, problem))
    raise BagError('%s: no .mcap or .db3 storage file inside (not a recording)' % partial)


# -- reading ---------------------------------------------------------------------------------

def _meta_of(serialized):
    """(distro, custom_data) of a serialized rosbag2 metadata document ('' / {} if absent)."""
    try:
        doc = rosbag2.load_yaml(serialized or '', 'serialized metadata') or {}
    except BagError:  # (unreadable, an alias bomb, too large: as if absent)
        return '', {}
    if not isinstance(doc, dict):
        return '', {}
    doc = doc.get('rosbag2_bagfile_information', doc)
    custom = doc.get('custom_data') if isinstance(doc.get('custom_data'), dict) else {}
    return str(doc.get('ros_distro') or ''), {str(k): str(v) for k, v in custom.items()}


class _Found:
    """Distro and custom data found in a recording."""

    def __init__(self):
        self.distro = ''
        self.custom = {}

    def take(self, distro, custom):
        self.distro = distro or self.distro
        self.custom.update(custom)


def _mcap_messages(files, report, found, topics):
    """Yield (topic key, log ns, bytes) of every good chunk; fill ``topics`` as they come."""
    budget = mcapio.Budget()
    for path in files:
        scan = mcapio.Scan(path, budget, salvage=True)
        schemas, channels = {}, {}
        for rec in scan.records():
            if isinstance(rec, mcapio.Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, mcapio.Channel):
                channels[rec.id] = rec
            elif isinstance(rec, mcapio.Metadata):
                if rec.name == 'rosbag2':
                    found.take(*_meta_of(rec.metadata.get('serialized_metadata')))
                    found.take(rec.metadata.get('ROS_DISTRO', ''), {})  # (Humble's record)
            elif isinstance(rec, mcapio.Message):
                ch = channels.get(rec.channel_id)
                if ch is None:
                    continue  # its channel was in a skipped chunk
                key = ch.topic, ch.schema_id
                if key not in topics:
                    sch = schemas.get(ch.schema_id)
                    topics[key] = Topic(
                        ch.topic, sch.name if sch else '',
                        sch.data.decode('utf-8', 'replace') if sch else '',
                        sch.encoding if sch else '', ch.metadata.get('topic_type_hash', ''),
                        rosbag2.parse_qos(ch.metadata.get('offered_qos_profiles', '')))
                yield key, rec.log_time, rec.data
        report.chunks += scan.chunks
        report.skipped += [(path, off, why) for off, why in scan.skipped]
        report.end = scan.end
        report.crc_free = report.crc_free or scan.crc_free


def _sqlite_messages(files, report, found, topics):
    """Yield (topic key, timestamp ns, bytes) of every committed message."""
    for path in files:
        check_sqlite_tables(path)  # (names a renamed table or column)
        # read-only: rolls back (ignores) the transaction a killed writer left open
        try:
            db = sqlite3.connect('file:%s?mode=ro' % path, uri=True)
        except sqlite3.Error as exc:
            raise BagError('%s: cannot open the sqlite3 file (%s)' % (path, exc)) from None
        try:
            defs = {}
            with contextlib.suppress(sqlite3.OperationalError):  # before rosbag2 Iron
                defs = {r[0]: (r[1], r[2]) for r in db.execute(
                    'SELECT topic_type, encoding, encoded_message_definition '
                    'FROM message_definitions')}
            with contextlib.suppress(sqlite3.OperationalError):
                for (distro,) in db.execute('SELECT ros_distro FROM schema'):
                    found.take(str(distro or ''), {})
            with contextlib.suppress(sqlite3.OperationalError):
                for (text,) in db.execute('SELECT metadata FROM metadata'):
                    found.take(*_meta_of(text))
            cols = [r[1] for r in db.execute('PRAGMA table_info(topics)')]
            digest = 'type_description_hash' if 'type_description_hash' in cols else "''"
            qos = 'offered_qos_profiles' if 'offered_qos_profiles' in cols else "''"
            by_id = {}
            for tid, name, msgtype, qos_text, type_hash in db.execute(
                    'SELECT id, name, type, %s, %s FROM topics' % (qos, digest)):
                encoding, msgdef = defs.get(msgtype, ('ros2msg', ''))
                by_id[tid] = (name, tid)
                topics[(name, tid)] = Topic(name, msgtype, msgdef, encoding, type_hash,
                                            rosbag2.parse_qos(qos_text or ''))
            for tid, t_ns, data in db.execute(
                    'SELECT topic_id, timestamp, data FROM messages ORDER BY id'):
                if tid in by_id:
                    yield by_id[tid], int(t_ns), bytes(data)
        except sqlite3.Error as exc:
            raise BagError('%s: cannot read the sqlite3 file (%s)' % (path, exc)) from None
        finally:
            db.close()


# -- writing ---------------------------------------------------------------------------------

def _complete(topic, store):
    """
    Fill a topic's definition and hash from the type store when the file lacks them.

    (An old bag without hashes gets the hash its distribution gives the type: the store's.)
    """
    if topic.msgdef and topic.digest:
        return topic
    try:
        msgdef, _ = store.generate_msgdef(topic.msgtype, ros_version=2)
        digest = store.hash_rihs01(topic.msgtype)
    except Exception:  # noqa: B902  (a type the store does not know)
        return topic
    if not topic.msgdef:
        topic.msgdef, topic.encoding = msgdef, 'ros2msg'
    if not topic.digest:
        topic.digest = digest
    return topic


def recover(partial, out=None):
    """
    Write the readable part of the recording ``partial`` as the bag ``out``; return a Report.

    Parameters
    ----------
    partial : str
        An interrupted recording's folder, ``DIR.partial``, or a damaged (truncated,
        corrupt) bag folder ``DIR``.
    out : str, optional
        Bag folder to create (default: ``DIR`` for ``DIR.partial``, else ``DIR.recovered``);
        it must not exist.

    Returns
    -------
    Report

    """
    partial = os.fspath(partial).rstrip('/')
    if not os.path.isdir(partial):
        raise BagError('%s: no such folder' % partial)
    out = os.fspath(out or default_output(partial)).rstrip('/')
    if os.path.lexists(out):
        raise BagError('%s: exists already, not overwriting' % out)
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise BagError('%s: folder %s does not exist' % (out, parent))
    storage, files = _inner_files(partial)
    work = out + RECOVERING_SUFFIX
    try:
        if os.path.lexists(work):  # left by a recover that was killed: start over
            shutil.rmtree(work)
        os.mkdir(work)
        report = _recover_into(work, os.path.basename(out), storage, files,
                               _listed_metadata(files[0]))
        os.rename(os.path.join(work, os.path.basename(out)), out)
        os.rmdir(work)
    except BaseException as exc:
        shutil.rmtree(work, ignore_errors=True)
        if isinstance(exc, BagError):
            raise
        if not isinstance(exc, Exception):
            raise  # KeyboardInterrupt, SystemExit: after cleaning up
        raise BagError('%s: cannot recover (%s: %s)' % (
            partial, type(exc).__name__,
            (str(exc).splitlines() or [''])[0][:200])) from None
    report.out = out
    return report


def default_output(path):
    """Return the bag ``recover`` writes by default: DIR for DIR.partial, else DIR.recovered."""
    path = os.fspath(path).rstrip('/')
    if path.endswith(PARTIAL_SUFFIX):
        return path[:-len(PARTIAL_SUFFIX)]
    return path + RECOVERED_SUFFIX


def _listed_metadata(file):
    """Return a _Found with the distro and custom_data of a bag's metadata.yaml, if any."""
    found = _Found()
    try:
        info = rosbag2.read_metadata_yaml(os.path.dirname(file)) or {}
    except BagError:  # (unreadable or hostile: the storage file's own records say it)
        return found
    custom = info.get('custom_data')
    found.take(str(info.get('ros_distro') or ''), {
        str(k): str(v) for k, v in custom.items()} if isinstance(custom, dict) else {})
    return found


def _recover_into(work, name, storage, files, found):
    report = Report(os.path.join(work, name), storage)
    topics = {}
    reader = _mcap_messages if storage == 'mcap' else _sqlite_messages
    messages = reader(files, report, found, topics)
    first = next(messages, None)  # the first message brings the distro and the topics
    if first is None:
        raise BagError('%s: no complete chunk or committed message on disk%s'
                       % (files[0], _skipped_note(report)))
    distro = found.distro or _distro_of(topics.values())
    store = convert.typestore(rosbag2.store_distro(distro))
    bag = BagWriter(os.path.join(work, name), storage, distro=distro,
                    custom_data=found.custom)
    handles = {}
    try:
        for key, t_ns, data in _chain(first, messages):
            handle = handles.get(key)
            if handle is None:
                handle = handles[key] = _register(bag, topics[key], store, storage, report)
            if handle is False:
                continue
            bag.write(handle, t_ns, data)
            report.count += 1
            report.last_ns = t_ns if report.last_ns is None else max(report.last_ns, t_ns)
        bag.custom_data.update(found.custom)
        bag.close()
    except BaseException:
        with contextlib.suppress(Exception):
            bag.abort()
        raise
    if report.count == 0:
        raise BagError('%s: no message could be recovered%s' % (files[0], _skipped_note(report)))
    return report


def _skipped_note(report):
    if not report.skipped:
        return ''
    return ' (%d damaged chunk(s) skipped, the first at byte %d: %s)' % (
        len(report.skipped), report.skipped[0][1], report.skipped[0][2])


def _chain(first, rest):
    yield first
    yield from rest


def _register(bag, topic, store, storage, report):
    topic = _complete(topic, store)
    if storage == 'sqlite3' and not topic.digest:  # (rosbags' writer needs one)
        report.unrecoverable.append('%s (%s): no type hash on disk or in the type store'
                                    % (topic.name, topic.msgtype))
        return False
    return bag.add_topic(topic.name, topic.msgtype, topic.msgdef, topic.digest, topic.qos,
                         topic.encoding)


def _distro_of(topics):
    """Return the distro whose message definitions are those on disk (or the one here)."""
    topics = [t for t in topics if t.msgdef]
    for distro in ('kilted', 'jazzy', 'humble'):
        store = convert.typestore(distro)
        try:
            if topics and all(store.generate_msgdef(t.msgtype, ros_version=2)[0] == t.msgdef
                              for t in topics):
                return distro
        except Exception:  # noqa: B902  (a type this store does not know)
            continue
    return rosbag2.ros_distro()
