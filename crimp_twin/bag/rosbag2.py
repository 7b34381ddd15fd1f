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
Write what rosbag2 writes and rosbags leaves out: type hashes, the ROS distribution.

rosbag2 puts ``topic_type_hash`` (RIHS01) beside ``offered_qos_profiles`` in each MCAP
channel's metadata, and ``ros_distro`` in metadata.yaml and the sqlite3 schema table;
rosbags writes only the QoS and ``ros_distro: rosbags``.
"""

import contextlib
import io
import os
import sqlite3

import yaml


def add_type_hashes(writer):
    """Make an open rosbags Writer's MCAP storage write topic_type_hash per channel."""
    storage = writer.storage
    try:
        from rosbags.rosbag2 import storage_mcap
    except ImportError:  # pragma: no cover  (a rosbags without the MCAP writer)
        return
    if not isinstance(storage, storage_mcap.McapWriter):
        return

    def add_connection(connection, offered_qos_profiles):
        # storage_mcap.McapWriter.add_connection, with the second metadata entry
        metadata = io.BytesIO()
        for key, value in (('offered_qos_profiles', offered_qos_profiles),
                           ('topic_type_hash', connection.digest)):
            storage_mcap.write_string(metadata, key)
            storage_mcap.write_string(metadata, value)
        storage.channels.append(storage_mcap.Channel(
            connection.id, connection.msgtype, connection.topic,
            connection.ext.serialization_format, metadata.getvalue()))
        storage.channel_stats[connection.id] = 0
        storage_mcap.write_channel(storage.chunk.bio, storage.channels[-1], storage.schemas)
    storage.add_connection = add_connection


def set_ros_distro(folder, distro):
    """Set ros_distro in a closed bag's metadata.yaml and (sqlite3) its schema table."""
    meta = os.path.join(folder, 'metadata.yaml')
    with open(meta, 'r', encoding='utf-8') as fh:
        text = fh.read()
    doc = yaml.safe_load(text)
    info = doc.get('rosbag2_bagfile_information', {})
    if 'ros_distro' in info:
        info['ros_distro'] = distro
        tmp = meta + '.part'
        with open(tmp, 'w', encoding='utf-8') as fh:
            yaml.safe_dump(doc, fh, default_flow_style=False, sort_keys=False)
        os.replace(tmp, meta)
    for name in info.get('relative_file_paths', []):
        if name.endswith('.db3'):
            with contextlib.closing(sqlite3.connect(os.path.join(folder, name))) as db:
                with db:
                    with contextlib.suppress(sqlite3.OperationalError):  # no schema table
                        db.execute('UPDATE schema SET ros_distro = ?', (distro,))
