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
What rosbag2 writes besides the messages: metadata.yaml, the MCAP metadata, QoS text, distro.

Written after rosbag2's own encoders (ros2/rosbag2, ``rosbag2_storage/yaml.hpp``,
``qos.cpp``, the MCAP plugin's ``mcap_storage.cpp``): the keys of
``rosbag2_bagfile_information`` in rosbag2's order and by format version (``files`` from
5, ``custom_data`` from 6, ``type_description_hash`` from 7, ``ros_distro`` from 8; QoS
profiles as a YAML string with numbered policies before 9, as a list of mappings with
named policies from 9), the same document as ``serialized_metadata`` of the MCAP
metadata record ``rosbag2``, and per MCAP channel ``offered_qos_profiles`` (the version-9
YAML text) and ``topic_type_hash``.
"""

import contextlib
import importlib.metadata
import os
import re
import sqlite3
import sys

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
import yaml

from .errors import BagError
from .. import yamlbounds

# the ROS 2 distributions the type stores cover, and what rosbag2 of each writes: format
# version 9 (Jazzy and Kilted).  Humble's rosbag2 writes version 5, which has neither
# custom_data nor ros_distro; the twin writes version 8 for it, the lowest with both, which
# Humble's reader reads (its QoS profiles are text, as in 5).
BAG_VERSION = {'humble': 8, 'jazzy': 9, 'kilted': 9}
DEFAULT_DISTRO = 'kilted'
# rclpy's major version per distribution (rclpy's package.xml on each distro's branch)
RCLPY_MAJOR = {3: 'humble', 4: 'iron', 7: 'jazzy', 9: 'kilted', 10: 'rolling'}
# the closest type store of a distribution rosbags has none of
NEAREST_STORE = {'iron': 'jazzy', 'rolling': 'kilted'}

_HISTORY = {QosHistory.SYSTEM_DEFAULT: 'system_default', QosHistory.KEEP_LAST: 'keep_last',
            QosHistory.KEEP_ALL: 'keep_all', QosHistory.UNKNOWN: 'unknown'}
_RELIABILITY = {QosReliability.SYSTEM_DEFAULT: 'system_default',
                QosReliability.RELIABLE: 'reliable', QosReliability.BEST_EFFORT: 'best_effort',
                QosReliability.UNKNOWN: 'unknown', QosReliability.BEST_AVAILABLE: 'best_available'}
_DURABILITY = {QosDurability.SYSTEM_DEFAULT: 'system_default',
               QosDurability.TRANSIENT_LOCAL: 'transient_local',
               QosDurability.VOLATILE: 'volatile', QosDurability.UNKNOWN: 'unknown',
               QosDurability.BEST_AVAILABLE: 'best_available'}
_LIVELINESS = {QosLiveliness.SYSTEM_DEFAULT: 'system_default',
               QosLiveliness.AUTOMATIC: 'automatic',
               QosLiveliness.MANUAL_BY_NODE: 'manual_by_node',
               QosLiveliness.MANUAL_BY_TOPIC: 'manual_by_topic',
               QosLiveliness.UNKNOWN: 'unknown', QosLiveliness.BEST_AVAILABLE: 'best_available'}
_POLICIES = (('history', QosHistory, _HISTORY), ('reliability', QosReliability, _RELIABILITY),
             ('durability', QosDurability, _DURABILITY),
             ('liveliness', QosLiveliness, _LIVELINESS))


def ros_distro(environ=None):
    """
    Return the ROS 2 distribution that runs here, as rosbag2 records it.

    ``ROS_DISTRO`` (a sourced ROS install sets it), else the distribution of the installed
    rclpy (its version, from the Python package metadata of the ``ros-rclpy`` wheel or
    rclpy itself, or from rclpy's package.xml in the ament index), else DEFAULT_DISTRO.
    """
    env = os.environ if environ is None else environ
    name = env.get('ROS_DISTRO', '').strip().lower()
    if name:
        return name
    version = _rclpy_version()
    if version:
        major = int(version.split('.')[0])
        if major in RCLPY_MAJOR:
            return RCLPY_MAJOR[major]
    return DEFAULT_DISTRO


def _rclpy_version():
    for dist in ('ros-rclpy', 'rclpy'):
        with contextlib.suppress(importlib.metadata.PackageNotFoundError, ValueError):
            version = importlib.metadata.version(dist)
            if re.match(r'\d+\.', version or ''):
                return version
    prefixes = [sys.prefix] + os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
    for prefix in filter(None, prefixes):
        with contextlib.suppress(OSError):
            with open(os.path.join(prefix, 'share', 'rclpy', 'package.xml'),
                      encoding='utf-8') as fh:
                found = re.search(r'<version>\s*(\d+\.\d+\.\d+)\s*</version>', fh.read())
            if found:
                return found.group(1)
    return None


def store_distro(distro):
    """Return the type store (humble, jazzy or kilted) for a distribution name."""
    if distro in BAG_VERSION:
        return distro
    return NEAREST_STORE.get(distro, DEFAULT_DISTRO)


def bag_version(distro):
    """Return the metadata format version rosbag2 of ``distro`` writes (9 if unknown)."""
    return BAG_VERSION.get(distro, 9)


# -- QoS -------------------------------------------------------------------------------------

def _time(t):
    return {'sec': int(t.sec), 'nsec': int(t.nsec)}


def qos_mapping(qos, version):
    """One QoS profile as rosbag2 encodes it (``convert<rclcpp::QoS>::encode``)."""
    def policy(value, names):
        return names[value] if version >= 9 else int(value.value)
    return {
        'history': policy(qos.history, _HISTORY), 'depth': int(qos.depth),
        'reliability': policy(qos.reliability, _RELIABILITY),
        'durability': policy(qos.durability, _DURABILITY),
        'deadline': _time(qos.deadline), 'lifespan': _time(qos.lifespan),
        'liveliness': policy(qos.liveliness, _LIVELINESS),
        'liveliness_lease_duration': _time(qos.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(qos.avoid_ros_namespace_conventions),
    }


def qos_text(profiles, version=9):
    """Return the profiles as rosbag2's ``serialize_rclcpp_qos_vector`` does: YAML text."""
    if not profiles:
        return ''
    return _dump([qos_mapping(q, version) for q in profiles]).rstrip('\n')


def parse_qos(text):
    """
    Parse offered_qos_profiles (YAML text or a list) of any rosbag2 version into Qos objects.

    Numbered policies (versions before 9) and named ones (9) are both read; what cannot be
    read gives no profile (as rosbag2 does for an empty string).
    """
    try:
        doc = load_yaml(text, 'offered_qos_profiles') if isinstance(text, str) else text
    except BagError:
        return []  # (as rosbag2 does for what it cannot read)
    if not isinstance(doc, list):
        return []
    out = []
    for item in doc:
        try:
            out.append(_qos_from(item))
        except (KeyError, TypeError, ValueError, AttributeError):
            continue
    return out


def _qos_from(item):
    kw = {}
    for key, enum, names in _POLICIES:
        value = item[key]
        if isinstance(value, str):
            kw[key] = {v: k for k, v in names.items()}[value]
        else:
            kw[key] = enum(int(value))

    def time(key):
        t = item.get(key) or {}
        return QosTime(int(t.get('sec', 0)), int(t.get('nsec', 0)))
    return Qos(kw['history'], int(item.get('depth', 0)), kw['reliability'], kw['durability'],
               time('deadline'), time('lifespan'), kw['liveliness'],
               time('liveliness_lease_duration'),
               bool(item.get('avoid_ros_namespace_conventions', False)))


# -- metadata --------------------------------------------------------------------------------

class TopicInfo:
    """One topic of a bag as its metadata describes it."""

    def __init__(self, name, msgtype, qos, type_hash='', count=0, serialization='cdr'):
        self.name = name
        self.msgtype = msgtype
        self.qos = list(qos)
        self.type_hash = type_hash or ''
        self.count = int(count)
        self.serialization = serialization


def bagfile_information(*, version, storage, files, topics, start_ns, end_ns, count,
                        custom_data, distro, compression_format='', compression_mode=''):
    """
    Return ``rosbag2_bagfile_information`` with rosbag2's keys for ``version``, in its order.

    ``files``: [(relative path, start ns, end ns, message count)] of the storage files;
    ``topics``: TopicInfo in the order the bag registered them.
    """
    if count == 0:  # rosbag2's values for a bag without messages
        start_ns, end_ns = 2**63 - 1, 2**63 - 1
    info = {'version': int(version), 'storage_identifier': storage,
            'duration': {'nanoseconds': int(end_ns - start_ns)},
            'starting_time': {'nanoseconds_since_epoch': int(start_ns)},
            'message_count': int(count)}
    topic_list = []
    for t in topics:
        meta = {'name': t.name, 'type': t.msgtype, 'serialization_format': t.serialization}
        if version >= 9:
            meta['offered_qos_profiles'] = [qos_mapping(q, version) for q in t.qos]
        else:
            meta['offered_qos_profiles'] = qos_text(t.qos, version)
        if version >= 7:
            meta['type_description_hash'] = t.type_hash
        topic_list.append({'topic_metadata': meta, 'message_count': t.count})
    info['topics_with_message_count'] = topic_list
    info['compression_format'] = compression_format
    info['compression_mode'] = compression_mode
    info['relative_file_paths'] = [f[0] for f in files]
    if version >= 5:
        info['files'] = [{'path': p, 'starting_time': {'nanoseconds_since_epoch': int(s)},
                          'duration': {'nanoseconds': int(e - s)}, 'message_count': int(n)}
                         for p, s, e, n in files]
    if version >= 6:
        info['custom_data'] = {str(k): str(v) for k, v in custom_data.items()} or None
    if version >= 8:
        info['ros_distro'] = distro
    return info


def _dump(doc):
    # (no line folding: yaml-cpp writes each scalar on one line)
    return yaml.safe_dump(doc, default_flow_style=False, sort_keys=False, allow_unicode=True,
                          width=1 << 30)


def serialized_metadata(info):
    """Return the MCAP ``rosbag2`` metadata record's ``serialized_metadata`` text."""
    return _dump(info)


def write_metadata_yaml(folder, info):
    """Write ``folder/metadata.yaml`` atomically (a temporary file renamed)."""
    path = os.path.join(folder, 'metadata.yaml')
    tmp = path + '.part'
    with open(tmp, 'w', encoding='utf-8') as fh:
        fh.write(_dump({'rosbag2_bagfile_information': info}))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


class _BagLoader(yamlbounds.BoundedLoader):
    """The parameter files' YAML loader (no aliases, bounded depth), naming bag metadata."""

    WHAT = 'bag metadata'


def load_yaml(text, what):
    """
    Parse YAML text read from a bag (metadata.yaml, a metadata record, QoS text) with bounds.

    The parameter files' rules (issue 29): at most ``yamlbounds.MAX_YAML_BYTES``, no aliases,
    nesting at most ``yamlbounds.MAX_YAML_DEPTH`` deep, so that an alias bomb or a 50 MB
    document is refused at once.  A BagError names ``what`` and the reason.
    """
    if isinstance(text, bytes):
        try:
            text = text.decode('utf-8')
        except UnicodeDecodeError as exc:
            raise BagError('%s: not UTF-8 text (byte %d)' % (what, exc.start)) from None
    if len(text) > yamlbounds.MAX_YAML_BYTES:
        raise BagError('%s: larger than %d KiB, not rosbag2 metadata'
                       % (what, yamlbounds.MAX_YAML_BYTES >> 10))
    try:
        return yamlbounds.safe_load(text, _BagLoader)
    except yaml.YAMLError as exc:
        raise BagError('%s:%s not valid YAML (%s)' % ((what,) + yamlbounds.problem(exc))) \
            from None
    except RecursionError:  # (the depth bound stops the composer first)
        raise BagError('%s: nested too deeply' % what) from None


def read_metadata_yaml(folder):
    """
    Return ``rosbag2_bagfile_information`` of a bag folder, or None without one.

    Read within ``load_yaml``'s bounds (a larger file is not read past them); a BagError
    says what is wrong with 'metadata.yaml' (the caller names the folder).
    """
    path = os.path.join(folder, 'metadata.yaml')
    if not os.path.isfile(path):
        return None
    try:
        with open(path, 'rb') as fh:
            data = fh.read(yamlbounds.MAX_YAML_BYTES + 1)
    except OSError as exc:
        raise BagError('metadata.yaml: cannot read (%s)' % (exc.strerror or exc)) from None
    doc = load_yaml(data, 'metadata.yaml')
    info = doc.get('rosbag2_bagfile_information') if isinstance(doc, dict) else None
    if not isinstance(info, dict):
        raise BagError('metadata.yaml has no rosbag2_bagfile_information')
    return info


def missing_storage(folder, info):
    """
    Say which storage files ``info`` (``folder``'s metadata.yaml) names that ``folder`` lacks.

    Return 'metadata.yaml names F, which is not in FOLDER', or None when it names none
    missing (or none at all).  A listed path is taken by its file name, as rosbags' Reader
    does (rosbag2 before metadata version 4 prefixed the bag folder's name).
    """
    listed = (info or {}).get('relative_file_paths')
    if not isinstance(listed, list):
        return None
    missing = [name for name in (os.path.basename(str(p).strip()) for p in listed)
               if name and not os.path.isfile(os.path.join(folder, name))]
    if not missing:
        return None
    return 'metadata.yaml names %s, which %s not in %s' % (
        ', '.join(missing), 'is' if len(missing) == 1 else 'are', folder)


def set_sqlite3_metadata(db_path, info, distro):
    """Put ``ros_distro`` in an sqlite3 bag's schema table and ``info`` in its metadata table."""
    with contextlib.closing(sqlite3.connect(db_path)) as db:
        with db:
            with contextlib.suppress(sqlite3.OperationalError):  # an older schema
                db.execute('UPDATE schema SET ros_distro = ?', (distro,))
            with contextlib.suppress(sqlite3.OperationalError):  # (one row, as rosbag2's)
                db.execute('DELETE FROM metadata')
                db.execute('INSERT INTO metadata (metadata_version, metadata) VALUES (?, ?)',
                           (info['version'], serialized_metadata(info)))
