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
The twin's bags against rosbag2's own (test/data/rosbag2) and the official readers.

validate, calibrate and recover read bags rosbag2 wrote; metadata.yaml has rosbag2's keys,
types, nesting and order for the same format version; the mcap library's reader (with
mcap-ros2-support) and rosbags' AnyReader decode every message of every bag the twin writes
or recovers.
"""

import os
import shutil

from crimp_twin.bag.recover import recover
from crimp_twin.bag.writer import write_result_bag
from crimp_twin.cli import calibrate, validate
from crimp_twin.cli import recover as recover_cli
import pytest
import yaml

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data')
ROSBAG2 = os.path.join(DATA, 'rosbag2')
THEIRS = ['talker_mcap', 'talker_sqlite3', 'services_mcap', 'services_sqlite3']
OURS = ['reference_750mcm', 'reference_750mcm_sqlite3', 'twin_humble', 'twin_jazzy',
        'twin_kilted']
# rosbag2's QoS mapping (rosbag2_storage/src/rosbag2_storage/qos.cpp, encode)
QOS_KEYS = ['history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
            'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions']


def info_of(path):
    with open(os.path.join(path, 'metadata.yaml'), encoding='utf-8') as fh:
        return yaml.safe_load(fh)['rosbag2_bagfile_information']


def one_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in err, err
    return lines[0]


@pytest.mark.parametrize('name', THEIRS)
def test_validate_reads_rosbag2s_bags_and_answers_in_one_line(name, tmp_path, capsys):
    path = os.path.join(ROSBAG2, name)
    assert validate.main([path, '--quiet', '--out', str(tmp_path / 'v')]) == 2
    line = one_line(capsys.readouterr().err)
    # the bag was read: the answer lists its topics
    assert 'topic /trigger: not in the bag (it has /' in line, line


@pytest.mark.parametrize('name', THEIRS)
def test_calibrate_reads_rosbag2s_bags_and_answers_in_one_line(name, tmp_path, capsys):
    path = os.path.join(ROSBAG2, name)
    assert calibrate.main([path, '--out', str(tmp_path / 'c')]) == 2
    line = one_line(capsys.readouterr().err)
    assert 'not in the bag (it has ' in line, line
    assert not os.path.exists(str(tmp_path / 'c' / 'params.yaml'))


@pytest.mark.parametrize('name', THEIRS)
def test_recover_rewrites_rosbag2s_bags_with_their_topics_hashes_and_qos(name, tmp_path,
                                                                         capsys):
    src = os.path.join(ROSBAG2, name)
    partial = tmp_path / 'x.partial'
    shutil.copytree(src, str(partial / 'x'))
    os.remove(str(partial / 'x' / 'metadata.yaml'))  # what a killed recorder leaves
    assert recover_cli.main([str(partial)]) == 0, capsys.readouterr().err
    out = str(tmp_path / 'x')
    theirs, ours = info_of(src), info_of(out)
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in theirs['topics_with_message_count']}
    got = {t['topic_metadata']['name']: t for t in ours['topics_with_message_count']}
    # every topic with messages, each message
    assert {n: t['message_count'] for n, t in got.items()} == \
        {n: c for n, c in counts.items() if c}
    assert ours['message_count'] == theirs['message_count']
    for t in theirs['topics_with_message_count']:
        meta = t['topic_metadata']
        if not t['message_count']:
            continue
        mine = got[meta['name']]['topic_metadata']
        assert mine['type'] == meta['type']
        if meta.get('type_description_hash'):
            assert mine['type_description_hash'] == meta['type_description_hash']
        assert [q['durability'] for q in mine['offered_qos_profiles']] == [
            {1: 'transient_local', 2: 'volatile'}[q['durability']]
            for q in yaml.safe_load(meta['offered_qos_profiles'])]
    assert raw_messages(out) == raw_messages(src)  # the same bytes at the same times


def raw_messages(path):
    """Sorted (topic, log time, bytes) of a bag, read without decoding."""
    import sqlite3

    from mcap.reader import make_reader
    info = info_of(path)
    out = []
    for name in info['relative_file_paths']:
        file = os.path.join(path, name)
        if name.endswith('.mcap'):
            with open(file, 'rb') as fh:
                for _s, ch, msg in make_reader(fh).iter_messages():
                    out.append((ch.topic, msg.log_time, bytes(msg.data)))
        else:
            db = sqlite3.connect(file)
            out += [(t, int(s), bytes(d)) for t, s, d in db.execute(
                'SELECT topics.name, timestamp, data FROM messages '
                'JOIN topics ON topics.id = topic_id')]
            db.close()
    return sorted(out)


def keys_types(node):
    """Return the shape of a YAML document: keys in order, list item shape, leaf types."""
    if isinstance(node, dict):
        return [(k, keys_types(v)) for k, v in node.items()]
    if isinstance(node, list):
        return ['list', keys_types(node[0]) if node else None]
    return type(node).__name__


def test_metadata_yaml_has_rosbag2s_keys_types_and_order_for_the_same_version(
        tool, short_run, tmp_path):
    theirs = info_of(os.path.join(ROSBAG2, 'services_mcap'))
    assert theirs['version'] == 8
    # version 8 (what the twin writes for Humble), without custom data: rosbag2 writes ~
    path = write_result_bag(short_run, tool, str(tmp_path / 'v8'), distro='humble',
                            rate_hz=100.0)
    ours = info_of(path)
    ours['custom_data'] = None if ours['custom_data'] == {
        'source': 'crimp_twin offline simulation'} else ours['custom_data']
    assert keys_types(ours) == keys_types(theirs)
    assert ours['ros_distro'] == 'humble'
    # version 9 (Jazzy, Kilted): the same but offered_qos_profiles, now a list of mappings
    # (rosbag2_storage/yaml.hpp, version >= 9)
    path = write_result_bag(short_run, tool, str(tmp_path / 'v9'), distro='kilted',
                            rate_hz=100.0)
    ours = info_of(path)
    assert ours['version'] == 9 and ours['ros_distro'] == 'kilted'
    expected = keys_types(dict(theirs, version=9, custom_data={'a': 'b'}))
    topic = ours['topics_with_message_count'][0]['topic_metadata']
    assert list(topic) == ['name', 'type', 'serialization_format',
                           'offered_qos_profiles', 'type_description_hash']
    assert list(topic['offered_qos_profiles'][0]) == QOS_KEYS
    for t in ours['topics_with_message_count']:
        t['topic_metadata']['offered_qos_profiles'] = 'text'
    assert keys_types(dict(ours, custom_data={'a': 'b'})) == expected


def test_the_mcap_metadata_record_and_channels_are_rosbag2s(tool, short_run, tmp_path):
    from mcap.reader import make_reader
    path = write_result_bag(short_run, tool, str(tmp_path / 'm'), distro='kilted',
                            rate_hz=100.0, metadata={'k': 'v'})
    with open(os.path.join(path, 'm.mcap'), 'rb') as fh:
        reader = make_reader(fh)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.chunk_indexes and summary.statistics.message_count > 0
        for ch in summary.channels.values():
            assert set(ch.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
            assert ch.metadata['topic_type_hash'].startswith('RIHS01_')
            assert yaml.safe_load(ch.metadata['offered_qos_profiles'])[0]['history'] == \
                'keep_last'
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        records = [m for m in reader.iter_metadata() if m.name == 'rosbag2']
    doc = yaml.safe_load(records[-1].metadata['serialized_metadata'])
    assert doc['ros_distro'] == 'kilted' and doc['custom_data']['k'] == 'v'
    assert doc['message_count'] == summary.statistics.message_count
    assert doc == info_of(path)


def decode_everything(path):
    """Decode every message of a bag with the mcap library and with rosbags' AnyReader."""
    from pathlib import Path

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    info = info_of(path)
    n = 0
    with AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_KILTED)) as r:
        for conn, _t, data in r.messages():
            r.deserialize(data, conn.msgtype)
            n += 1
    assert n == info['message_count']
    if info['storage_identifier'] == 'mcap':
        from mcap.reader import make_reader
        from mcap_ros2.decoder import DecoderFactory
        m = 0
        for name in info['relative_file_paths']:
            with open(os.path.join(path, name), 'rb') as fh:
                reader = make_reader(fh, decoder_factories=[DecoderFactory()])
                for _s, _c, _m, decoded in reader.iter_decoded_messages():
                    assert decoded is not None
                    m += 1
        assert m == info['message_count']


@pytest.mark.parametrize('name', OURS)
def test_the_official_readers_decode_every_message_of_the_shipped_bags(name):
    decode_everything(os.path.join(DATA, name))


def test_a_recovered_twin_bag_decodes_everywhere_and_keeps_distro_and_custom_data(
        tool, short_run, tmp_path):
    path = write_result_bag(short_run, tool, str(tmp_path / 'r'), distro='jazzy',
                            rate_hz=100.0, metadata={'k': 'v'})
    partial = tmp_path / 'q.partial'
    shutil.copytree(path, str(partial / 'q'))
    os.rename(str(partial / 'q' / 'r.mcap'), str(partial / 'q' / 'q.mcap'))
    os.remove(str(partial / 'q' / 'metadata.yaml'))
    report = recover(str(partial))
    info = info_of(report.out)
    assert info['ros_distro'] == 'jazzy' and info['custom_data']['k'] == 'v'
    assert info['message_count'] == info_of(path)['message_count'] == report.count
    assert [t['topic_metadata']['type_description_hash']
            for t in info['topics_with_message_count']] == \
        [t['topic_metadata']['type_description_hash']
         for t in info_of(path)['topics_with_message_count']]
    # the recovered MCAP's channels carry rosbag2's metadata, as the original's did
    (recovered,) = mcap_channels(report.out).values()
    assert recovered, 'no channel in the recovered MCAP'
    for topic, meta in recovered.items():
        assert meta['topic_type_hash'].startswith('RIHS01_'), (topic, meta)
        assert yaml.safe_load(meta['offered_qos_profiles']), (topic, meta)
    assert recovered == list(mcap_channels(path).values())[0]
    decode_everything(report.out)


def mcap_channels(path):
    """Return {MCAP file: {topic: channel metadata}} of a bag's storage files."""
    from mcap.reader import make_reader
    found = {}
    for name in info_of(path)['relative_file_paths']:
        with open(os.path.join(path, name), 'rb') as fh:
            channels = make_reader(fh).get_summary().channels.values()
        found[name] = {ch.topic: dict(ch.metadata) for ch in channels}
    return found
