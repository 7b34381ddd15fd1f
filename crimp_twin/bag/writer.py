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
Write bags: a streaming recorder (the node) and a whole SimResult at once (``crimp --bag``).

A bag is written as ``DIR.partial/DIR`` (so its storage file already has its final name)
and moved to ``DIR`` only once it was closed successfully.  An interrupted or failed
recording is closed as far as possible and left in ``DIR.partial/`` beside an
``INCOMPLETE.txt`` note, so nothing half-written ever sits under the final name.

MCAP is written with the ``mcap`` library (``mcapio.McapWriter``), sqlite3 with rosbags'
``Writer``; metadata.yaml, the MCAP ``rosbag2`` metadata record and the sqlite3 schema and
metadata tables are written as rosbag2 writes them (``rosbag2``), with the ROS distribution
that runs here and the recording's own metadata as ``custom_data``.

A streaming recording is made resilient the way rosbag2's ``resilient`` storage preset
does it: at least every ``flush_period_s`` of wall time the open MCAP chunk is closed and
handed to the file (``mcap.writer.Writer.flush``; sqlite3: the open transaction is
committed), so a killed process leaves everything written until about then on disk.
``crimp_twin.bag.recover`` turns such a ``DIR.partial`` into a readable bag.
"""

import contextlib
import importlib.metadata
import json
import math
import os
import sys
import time

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer

from . import convert, rosbag2
from .errors import BagError
from .mcapio import McapWriter
from .storage import DEFAULT_STORAGE, EXTENSIONS, PARTIAL_SUFFIX, STORAGES
from .topics import BY_KEY, RECORDED_KEYS, TEMPERATURE_KEYS
from ..model.states import S, Y
from ..streams import battery_fields, default_frame_id, joint_fields, NODE_NAME

INCOMPLETE_NOTE = 'INCOMPLETE.txt'
# the frame of the offline bags: the node's default in the root namespace
DEFAULT_FRAME_ID = default_frame_id('/', NODE_NAME)
# Wall time between two flushes of a streaming recording [s]: a kill loses at most this
# much (plus the flush itself), well inside the one second rosbag2's resilient preset keeps.
FLUSH_PERIOD_S = 0.5
# MCAP chunk size threshold [bytes] (the mcap library's default): a streaming recording
# closes its chunk on the flush period long before (1 kHz fills 1 MiB in about 4 s).
# Chosen over the two other ways the mcap library offers (bench/bag_kill_bench.py measures
# all three): a chunk size tied to the data rate bounds the loss only while the rate holds
# (a chunk is written when full) and lost the most; unchunked writing with the same
# flushes lost the least, but has no chunk index, no message index and no compression.
CHUNK_BYTES = 1 << 20
LIBRARY = 'crimp_twin'
# The note is written when the recording starts (while the disk has room) and rewritten
# in place when it ends badly: rewriting at most one block of an existing file allocates
# nothing, so a full disk still gets a filled note (issue 19), and so does a killed
# recording (the first text says how it began).
NOTE_MAX_BYTES = 4000


def partial_path(path):
    """Where a bag is written until it is complete."""
    return os.fspath(path).rstrip('/') + PARTIAL_SUFFIX


class _McapStorage:
    """MCAP through the mcap library; the rosbag2 metadata record at open and at close."""

    def __init__(self, path, *, compress, chunk_bytes, custom_data, distro, version):
        self.file = McapWriter(path, chunk_bytes=chunk_bytes, compress=compress,
                               library=_library_id())
        self.version = version
        # what a killed recording keeps: distro and custom data (rosbag2 writes an
        # empty record at open as well)
        self.file.add_metadata('rosbag2', {'serialized_metadata': rosbag2.serialized_metadata(
            rosbag2.bagfile_information(
                version=version, storage='mcap', files=[], topics=[], start_ns=0, end_ns=0,
                count=0, custom_data=custom_data, distro=distro))})

    def add_topic(self, topic, msgtype, msgdef, digest, qos, encoding):
        return self.file.add_channel(topic, msgtype, msgdef, type_hash=digest,
                                     qos_text=rosbag2.qos_text(qos, 9), encoding=encoding)

    def write(self, handle, t_ns, data):
        self.file.write(handle, t_ns, data)

    def flush(self):
        self.file.flush()

    def close(self, info):
        self.file.add_metadata('rosbag2',
                               {'serialized_metadata': rosbag2.serialized_metadata(info)})
        self.file.close()

    def abort(self):
        self.file.abort()


class _Sqlite3Storage:
    """sqlite3 through rosbags' Writer; rosbag2's distro and metadata set after closing."""

    def __init__(self, folder, *, version):
        self.writer = Writer(folder, version=min(version, 9), storage_plugin=StoragePlugin.SQLITE3)
        try:
            self.writer.open()
        except Exception as exc:  # noqa: B902  (rosbags raises several kinds)
            raise BagError('%s: cannot create bag (%s)' % (folder, exc)) from None
        self.db = os.path.join(folder, os.path.basename(folder) + '.db3')

    def add_topic(self, topic, msgtype, msgdef, digest, qos, encoding):
        return self.writer.add_connection(topic, msgtype, msgdef=msgdef, rihs01=digest,
                                          serialization_format='cdr',
                                          offered_qos_profiles=qos)

    def write(self, handle, t_ns, data):
        self.writer.write(handle, t_ns, data)

    def flush(self):
        # rosbags' Writer commits only on close; its sqlite3 storage keeps the connection
        # as ``storage.conn`` (rosbags 0.10 to 0.11, the versions pinned)
        self.writer.storage.conn.commit()

    def close(self, info):
        self.writer.close()

    def abort(self):
        self.writer.close()


class BagWriter:
    """
    One bag folder: its storage file, then metadata.yaml as rosbag2 writes it, on close.

    ``folder`` must not exist.  Topics are registered with their message definition, type
    hash and QoS profiles; messages are CDR bytes with a log time [ns].
    """

    def __init__(self, folder, storage, *, distro, custom_data=None, compress=False,
                 chunk_bytes=CHUNK_BYTES):
        if storage not in STORAGES:
            raise BagError('%s: unknown storage %r (expected %s)'
                           % (folder, storage, ' or '.join(STORAGES)))
        self.folder = os.fspath(folder).rstrip('/')
        self.storage = storage
        self.distro = distro
        self.version = rosbag2.bag_version(distro)
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self.file = os.path.join(self.folder, os.path.basename(self.folder)
                                 + EXTENSIONS[storage])
        self.topics = []
        self.count = 0
        self.first_ns = None
        self.last_ns = None
        if storage == 'mcap':
            os.mkdir(self.folder)
            self._storage = _McapStorage(self.file, compress=compress, chunk_bytes=chunk_bytes,
                                         custom_data=self.custom_data, distro=distro,
                                         version=self.version)
        else:
            self._storage = _Sqlite3Storage(self.folder, version=self.version)
            # what a killed recording keeps: distro and custom data, as rosbag2 writes
            # them at open (before the writer's first transaction)
            rosbag2.set_sqlite3_metadata(self.file, self.information(), distro)

    def add_topic(self, name, msgtype, msgdef, digest, qos, encoding='ros2msg'):
        """Register a topic; return its handle for ``write``."""
        info = rosbag2.TopicInfo(name, msgtype, qos, digest)
        handle = (self._storage.add_topic(name, msgtype, msgdef, digest, list(qos), encoding),
                  info)
        self.topics.append(info)
        return handle

    def write(self, handle, t_ns, data):
        """Write one serialized message at log time ``t_ns``."""
        self._storage.write(handle[0], t_ns, data)
        handle[1].count += 1
        self.count += 1
        if self.first_ns is None or t_ns < self.first_ns:
            self.first_ns = t_ns
        if self.last_ns is None or t_ns > self.last_ns:
            self.last_ns = t_ns

    def flush(self):
        """Hand what was written to the file (MCAP: close the chunk; sqlite3: commit)."""
        self._storage.flush()

    def information(self):
        """Return the bag's metadata (metadata.yaml's mapping) as written so far."""
        first = self.first_ns or 0
        last = self.last_ns or 0
        return rosbag2.bagfile_information(
            version=self.version, storage=self.storage,
            files=[(os.path.basename(self.file), first, last, self.count)],
            topics=self.topics, start_ns=first, end_ns=last, count=self.count,
            custom_data=self.custom_data, distro=self.distro)

    def close(self):
        """Finish the storage file, then write the metadata as rosbag2 does."""
        storage, self._storage = self._storage, None
        if storage is None:
            return
        info = self.information()
        storage.close(info)
        if self.storage == 'sqlite3':
            rosbag2.set_sqlite3_metadata(self.file, info, self.distro)
        rosbag2.write_metadata_yaml(self.folder, info)

    def abort(self):
        """Close the storage file as it is, without metadata."""
        storage, self._storage = self._storage, None
        if storage is not None:
            storage.abort()


def _library_id():
    try:
        mcap_version = importlib.metadata.version('mcap')
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover
        mcap_version = '?'
    return '%s; mcap python %s' % (LIBRARY, mcap_version)


class BagRecorder:
    """
    Stream the node's inputs and outputs into a rosbag2 bag; use it as a context manager.

    Times passed in are seconds on the caller's clock; ``epoch_offset_s`` is added for the
    header stamps and the bag's log times.
    """

    def __init__(self, path, *, storage=DEFAULT_STORAGE, distro=None,
                 atmospheric_pa=101325.0, epoch_offset_s=0.0, metadata=None, topics=None,
                 compress=False, names=None, frame_id=DEFAULT_FRAME_ID, battery=None,
                 flush_period_s=None, chunk_bytes=CHUNK_BYTES):
        """
        Prepare a recorder; nothing is written before ``open``.

        Parameters
        ----------
        path : str
            Bag folder to create; it must not exist.
        storage : {'mcap', 'sqlite3'}
            Storage plugin.
        distro : str, optional
            ROS 2 distribution the bag says it was written by, and whose type store
            (message definitions and hashes) and metadata version it uses (default: the
            one that runs here, ``rosbag2.ros_distro``).
        atmospheric_pa : float
            Added to the model's gauge pressures: FluidPressure is absolute [Pa].
        epoch_offset_s : float
            Added to every time [s].
        metadata : dict of str, optional
            The bag's custom_data (metadata.yaml and the MCAP rosbag2 metadata record).
        topics : iterable of str, optional
            Topic keys to record (default: topics.RECORDED_KEYS, all but diagnostics).
        compress : bool
            zstd chunk compression (MCAP only).
        names : dict, optional
            Topic key -> bag topic name, for remapped names.
        frame_id : str
            Header frame of every stamped message (the node's ``frame_id`` parameter).
        battery : BatteryParams, optional
            The pack, for the ``battery`` topic (not written without it).
        flush_period_s : float, optional
            Flush what was written to the file at least this often [s of wall time]
            (None: only on close, for bags written at once).
        chunk_bytes : int
            MCAP chunk size threshold [bytes].

        """
        if storage not in STORAGES:
            raise BagError('%s: unknown storage %r (expected %s)'
                           % (path, storage, ' or '.join(STORAGES)))
        self.path = os.fspath(path).rstrip('/')
        self.partial = partial_path(self.path)
        self.inner = os.path.join(self.partial, os.path.basename(self.path))
        self.storage = storage
        self.distro = distro or rosbag2.ros_distro()
        self.version = rosbag2.bag_version(self.distro)
        self.factory = convert.MessageFactory(convert.typestore(self.distro), frame_id=frame_id)
        self.battery = battery
        self.atmospheric_pa = float(atmospheric_pa)
        self.epoch_ns = convert.to_ns(epoch_offset_s)
        self.metadata = {str(k): str(v) for k, v in (metadata or {}).items()}
        keys = list(RECORDED_KEYS) if topics is None else list(topics)
        unknown = [k for k in keys if k not in BY_KEY]
        if unknown:
            raise BagError('%s: unknown topic key(s) %s' % (self.path, ', '.join(unknown)))
        self.keys = keys
        self.names = dict(names or {})
        self.compress = compress
        self.chunk_bytes = chunk_bytes
        self.flush_period_s = flush_period_s
        self._flush_due = math.inf
        self._storage = None
        self._conns = {}
        self._last_state = None
        self.closed = False
        self.incomplete = False
        self.count = 0

    # -- lifecycle -------------------------------------------------------------------------

    def open(self):  # noqa: A003  (the Writer and file idiom)
        """Create ``DIR.partial`` and register the topics."""
        for p in (self.path, self.partial):
            if os.path.lexists(p):
                raise BagError('%s: exists already, not overwriting%s'
                               % (p, ' (an interrupted recording: remove it)'
                                  if p == self.partial else ''))
        parent = os.path.dirname(os.path.abspath(self.path))
        if not os.path.isdir(parent):
            raise BagError('%s: folder %s does not exist' % (self.path, parent))
        try:
            os.mkdir(self.partial)
            self._write_note('recording started at %s and not (yet) closed: if no process '
                             'is writing it, it was killed; the bag %s was not moved to %s'
                             % (time.strftime('%Y-%m-%d %H:%M:%S %z'), self.inner,
                                self.path), create=True)
            self._storage = BagWriter(self.inner, self.storage, distro=self.distro,
                                      custom_data=self.metadata, compress=self.compress,
                                      chunk_bytes=self.chunk_bytes)
        except OSError as exc:
            raise BagError('%s: cannot create (%s)' % (self.partial, exc.strerror)) from None
        store = self.factory.store
        for key in self.keys:
            top = BY_KEY[key]
            msgdef, _ = store.generate_msgdef(top.msgtype, ros_version=2)
            self._conns[key] = self._storage.add_topic(
                self.names.get(key, top.name), top.msgtype, msgdef,
                store.hash_rihs01(top.msgtype), [top.qos])
        if self.flush_period_s is not None:
            self._flush_due = time.monotonic()  # the first message goes to disk at once
        return self

    def flush(self):
        """
        Put everything written so far into the file, readable after a kill.

        MCAP: close the open chunk (schemas, channels and messages, with its message
        index) and write it to the file; sqlite3: commit the open transaction.
        """
        if self._storage is None:
            return
        self._storage.flush()
        if self.flush_period_s is not None:
            self._flush_due = time.monotonic() + self.flush_period_s

    def close(self):
        """Finish the bag and move it to its final name; return that path."""
        if self.closed:
            return self.path
        storage, self._storage = self._storage, None
        storage.close()
        os.replace(self.inner, self.path)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(os.path.join(self.partial, INCOMPLETE_NOTE))
        os.rmdir(self.partial)
        self.closed = True
        return self.path

    def abort(self, reason='interrupted'):
        """Close what can be closed and leave the bag under ``DIR.partial``, marked."""
        self.incomplete = True
        storage, self._storage = self._storage, None
        if storage is not None:
            try:
                storage.close()  # readable up to the last message written
            except BaseException:  # noqa: B902  (best effort while failing)
                with contextlib.suppress(BaseException):
                    storage.abort()
        if os.path.isdir(self.partial):
            with contextlib.suppress(OSError):
                self._write_note('incomplete recording (%s): %d messages were written; '
                                 'the bag %s was not moved to %s'
                                 % (reason, self.count, self.inner, self.path))
        print('bag: recording %s; incomplete bag left at %s' % (reason, self.inner),
              file=sys.stderr)
        self.closed = True

    def _write_note(self, text, create=False):
        """Write ``text`` as DIR.partial/INCOMPLETE.txt, rewriting the existing note in place."""
        data = (' '.join(text.split()) + '\n').encode('utf-8', 'replace')
        if len(data) > NOTE_MAX_BYTES:
            data = data[:NOTE_MAX_BYTES - 5] + b' ...\n'
        flags = os.O_WRONLY | (os.O_CREAT | os.O_EXCL if create else 0)
        fd = os.open(os.path.join(self.partial, INCOMPLETE_NOTE), flags, 0o644)
        try:
            # in place: no O_TRUNC, which would free the block a full disk cannot give back
            written = os.pwrite(fd, data, 0)
            if written != len(data):
                raise OSError('short write of %s' % INCOMPLETE_NOTE)
            os.ftruncate(fd, len(data))
            if create:
                os.fsync(fd)  # the block is the disk's before any message is written
        finally:
            os.close(fd)

    def __enter__(self):
        return self.open()

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            try:
                self.close()
            except BaseException as err:
                self.abort('failed to close: %s' % err)
                raise
        elif not self.closed:
            reason = ('interrupted' if issubclass(exc_type, KeyboardInterrupt)
                      else 'failed: %s' % (str(exc).splitlines() or [exc_type.__name__])[0])
            self.abort(reason)
        return False

    # -- writing ---------------------------------------------------------------------------

    def write(self, key, t_s, msg):
        """Serialize and write one message of topic ``key`` at time ``t_s`` [s]."""
        if key in self._conns:
            self.write_serialized(key, t_s, self.factory.serialize(msg, BY_KEY[key].msgtype))

    def write_serialized(self, key, t_s, data):
        """Write one CDR-serialized message of topic ``key`` (e.g. from rclpy) at ``t_s``."""
        conn = self._conns.get(key)
        if conn is None:
            return
        self._storage.write(conn, convert.to_ns(t_s) + self.epoch_ns, data)
        self.count += 1
        if time.monotonic() >= self._flush_due:
            self.flush()

    def metadata_text(self):
        """Return the metadata as 'key: value' lines."""
        return '\n'.join('%s: %s' % kv for kv in sorted(self.metadata.items()))

    def write_fault_truth(self, t_s, truth):
        """Write the ground truth of injected faults (JSON-able) on ``fault_truth``."""
        self.write('fault_truth', t_s, self.factory.string(
            json.dumps(truth, sort_keys=True, allow_nan=False)))

    def write_inputs(self, t_s, *, trigger=None, retract=None, voltage_v=None):
        """Write the inputs given (None: not written)."""
        f = self.factory
        if trigger is not None:
            self.write('trigger', t_s, f.boolean(trigger))
        if retract is not None:
            self.write('retract', t_s, f.boolean(retract))
        if voltage_v is not None:
            self.write('battery_voltage', t_s, f.float64(voltage_v))

    def write_outputs(self, t_s, out, stamp_s=None):
        """
        Write one sample of every output topic from a ``Stepper.outputs()``-like dict.

        Keys used: pump_pressure_pa, cylinder_pressure_pa, sensor_pa (gauge Pa),
        ram_position_m, ram_velocity_m_s, ram_force_n, motor_angle_rad, motor_speed_rad_s,
        motor_torque_nm, motor_current_a, energy_j, voltage_v, and tool_state (a string) or
        the flags motor_on, latched, retract.  tool_state is written when it changes.  ``stamp_s``:
        header stamp if it differs from the log time ``t_s`` (e.g. the node clock).
        """
        f = self.factory
        t_ns = convert.to_ns(t_s if stamp_s is None else stamp_s) + self.epoch_ns
        atm = self.atmospheric_pa
        c = self._conns
        if 'pump_pressure' in c:
            self.write('pump_pressure', t_s, f.fluid_pressure(t_ns, out['pump_pressure_pa'] + atm))
        if 'cylinder_pressure' in c:
            self.write('cylinder_pressure', t_s,
                       f.fluid_pressure(t_ns, out['cylinder_pressure_pa'] + atm))
        if 'pressure_sensor' in c:
            self.write('pressure_sensor', t_s, f.fluid_pressure(t_ns, out['sensor_pa'] + atm))
        if 'ram' in c:
            self.write('ram', t_s, f.joint_state(t_ns, 'ram', out['ram_position_m'],
                                                 out['ram_velocity_m_s'], out['ram_force_n']))
        if 'motor' in c:
            self.write('motor', t_s, f.joint_state(t_ns, 'motor', out['motor_angle_rad'],
                                                   out['motor_speed_rad_s'],
                                                   out['motor_torque_nm']))
        if 'motor_current' in c:
            self.write('motor_current', t_s, f.float64(out['motor_current_a']))
        if 'energy' in c:
            self.write('energy', t_s, f.float64(out['energy_j']))
        if 'battery' in c and self.battery is not None:
            self.write('battery', t_s, f.battery_state(t_ns, battery_fields(out, self.battery)))
        if 'joint_states' in c:
            self.write('joint_states', t_s, f.joint_states(t_ns, joint_fields(out)))
        for key, name in TEMPERATURE_KEYS:
            if key in c and name in out:
                self.write(key, t_s, f.temperature(t_ns, out[name]))
        if 'tool_state' in c:
            self.write_state(t_s, out.get('tool_state') or convert.tool_state(
                out.get('motor_on', False), out.get('latched', False), out.get('retract', False)))
        # (last: the order of topics.TOPICS, in which the topics are registered)
        if 'motor_current_stamped' in c:
            self.write('motor_current_stamped', t_s,
                       f.float64_stamped(t_ns, out['motor_current_a']))
        if 'energy_stamped' in c:
            self.write('energy_stamped', t_s, f.float64_stamped(t_ns, out['energy_j']))

    def write_state(self, t_s, state):
        """Write the tool state string if it differs from the last one written."""
        if 'tool_state' in self._conns and state != self._last_state:
            self._last_state = state
            self.write('tool_state', t_s, self.factory.string(state))


def result_rows(result, tool, rate_hz=None):
    """Return the SimResult rows to record at ``rate_hz`` (default: every row)."""
    n = result.t.size
    if n == 0:
        return np.arange(0)
    if rate_hz is None:
        return np.arange(n)
    if not rate_hz > 0:
        raise BagError('rate must be > 0 Hz, got %r' % (rate_hz,))
    period = float(np.median(np.diff(result.t))) if n > 1 else 1.0
    every = max(1, int(round(1.0 / (rate_hz * period))))
    idx = np.arange(0, n, every)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def result_outputs(result, i):
    """Row ``i`` of a SimResult as a ``Stepper.outputs()``-like dict."""
    x, y = result.x[i], result.y[i]
    return {
        'pump_pressure_pa': x[S.P_PUMP], 'cylinder_pressure_pa': x[S.P_CYL],
        'sensor_pa': result.sensor_pa[i], 'ram_position_m': x[S.X_RAM],
        'ram_velocity_m_s': x[S.V_RAM], 'ram_force_n': y[Y.RAM_FORCE],
        'motor_angle_rad': x[S.THETA_M], 'motor_speed_rad_s': x[S.OMEGA_M],
        'motor_torque_nm': y[Y.LOAD_TORQUE], 'motor_current_a': y[Y.CURRENT],
        'energy_j': x[S.ENERGY], 'voltage_v': float(result.voltage_v[i]),
        'motor_on': result.motor_on[i] > 0.5,
        'latched': result.latched[i] > 0.5, 'retract': result.retract[i] > 0.5,
    }


def write_result_bag(result, tool, path, *, storage=DEFAULT_STORAGE, rate_hz=None,
                     distro=None, epoch_offset_s=0.0, metadata=None,
                     topics=None, compress=False, names=None,
                     fault_truth=None):
    """
    Write a whole SimResult as a bag of the node's topics; return the bag path.

    Parameters
    ----------
    result : SimResult
        The run (``simulate`` or ``run_crimp``).
    tool : ToolParams
        Its parameters (for the atmospheric pressure).
    path : str
        Bag folder to create (written as ``path.partial`` first).
    storage : {'mcap', 'sqlite3'}
        Storage plugin.
    rate_hz : float, optional
        Output rate (default: every row of the result, 1 kHz).
    distro : str, optional
        ROS 2 distribution (default: the one that runs here).
    epoch_offset_s : float
        Added to all stamps [s] (0: stamps are the run's time from 0).
    metadata : dict of str, optional
        custom_data of the bag.
    topics : iterable of str, optional
        Topic keys (default: all).
    compress : bool
        zstd chunk compression (MCAP only).
    names : dict, optional
        Topic key -> bag topic name (default: the node's names in the root namespace).
    fault_truth : object, optional
        Ground truth of the run's injected faults (JSON-able, faults.truth): written once,
        at the first stamp, on the latched ``fault_truth`` topic (added to ``topics``).

    Returns
    -------
    str

    """
    if fault_truth is not None:
        keys = list(RECORDED_KEYS) if topics is None else list(topics)
        topics = keys + ([] if 'fault_truth' in keys else ['fault_truth'])
    meta = {'source': 'crimp_twin offline simulation'}
    meta.update(metadata or {})
    rec = BagRecorder(path, storage=storage, distro=distro,
                      atmospheric_pa=tool.fluid.atmospheric_pressure_pa,
                      epoch_offset_s=epoch_offset_s, metadata=meta, topics=topics,
                      compress=compress, battery=tool.battery, names=names)
    last = (None, None, None)
    selected = np.zeros(result.t.size, dtype=bool)
    selected[result_rows(result, tool, rate_hz)] = True
    with rec:
        if fault_truth is not None:
            rec.write_fault_truth(float(result.t[0]), fault_truth)
        for i in range(result.t.size):
            t = float(result.t[i])
            now = (result.trigger[i] > 0.5, result.retract[i] > 0.5, float(result.voltage_v[i]))
            if now != last:
                rec.write_inputs(t, trigger=now[0] if now[0] != last[0] else None,
                                 retract=now[1] if now[1] != last[1] else None,
                                 voltage_v=now[2] if now[2] != last[2] else None)
                last = now
            if selected[i]:
                rec.write_outputs(t, result_outputs(result, i))
    return rec.path
