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
types, nesting and order for the same format version (8: a bag of rosbag2 at 25304dd; 9: the
metadata.yaml of two bags of rosbag2 at 92b5beb, whose storage files are not here, see
test/data/rosbag2/README.md); the mcap library's reader (with mcap-ros2-support) and rosbags'
AnyReader decode every message of every bag the twin writes or recovers.
"""

import os
import shutil

from crimp_twin.bag import rosbag2
from crimp_twin.bag.recover import recover
from crimp_twin.bag.writer import write_result_bag
from crimp_twin.cli import calibrate, validate
from crimp_twin.cli import recover as recover_cli
import pytest
import yaml

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data')
ROSBAG2 = os.path.join(DATA, 'rosbag2')
THEIRS = ['talker_mcap', 'talker_sqlite3', 'services_mcap', 'services_sqlite3']
# format version 9, metadata.yaml only (ros2/rosbag2 92b5beb, rosbag2_tests/resources/
# {mcap,sqlite3}/bag_with_topics_and_service_events_and_action)
THEIRS_V9 = {'mcap': 'services_actions_mcap', 'sqlite3': 'services_actions_sqlite3'}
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
        shapes = [keys_types(item) for item in node]
        assert all(s == shapes[0] for s in shapes), 'items of different shapes: %r' % node
        return ['list', shapes[0] if shapes else None]
    return type(node).__name__


def test_metadata_yaml_has_rosbag2s_keys_types_and_order_for_version_8(tool, short_run,
                                                                       tmp_path):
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


def load_doc(path):
    with open(os.path.join(path, 'metadata.yaml'), encoding='utf-8') as fh:
        return yaml.safe_load(fh)


@pytest.mark.parametrize('storage', sorted(THEIRS_V9))
def test_metadata_yaml_has_the_keys_types_nesting_and_order_of_rosbag2s_version_9(
        storage, tool, short_run, tmp_path):
    theirs_doc = load_doc(os.path.join(ROSBAG2, THEIRS_V9[storage]))
    theirs = theirs_doc['rosbag2_bagfile_information']
    assert theirs['version'] == 9 and theirs['storage_identifier'] == storage
    assert rosbag2.bag_version('kilted') == rosbag2.bag_version('jazzy') == 9
    for distro in ('jazzy', 'kilted'):
        path = write_result_bag(short_run, tool, str(tmp_path / distro), storage=storage,
                                distro=distro, rate_hz=100.0, metadata={'k': 'v'})
        ours_doc = load_doc(path)
        assert list(ours_doc) == list(theirs_doc) == ['rosbag2_bagfile_information']
        ours = ours_doc['rosbag2_bagfile_information']
        assert ours['version'] == 9 and ours['storage_identifier'] == storage
        assert ours['ros_distro'] == distro
        # custom_data: a map of strings (rosbag2 writes ~ for none, as these bags have)
        assert ours['custom_data']['k'] == 'v'
        assert all(isinstance(k, str) and isinstance(v, str)
                   for k, v in ours['custom_data'].items())
        ours['custom_data'] = None
        assert keys_types(ours) == keys_types(theirs)
        # every QoS policy in rosbag2's words (rmw_qos_*_policy_to_str or 'unknown')
        for t in ours['topics_with_message_count']:
            for q in t['topic_metadata']['offered_qos_profiles']:
                assert q['history'] in ('system_default', 'keep_last', 'keep_all', 'unknown')
                assert q['reliability'] in ('system_default', 'reliable', 'best_effort',
                                            'unknown', 'best_available')
                assert q['durability'] in ('system_default', 'transient_local', 'volatile',
                                           'unknown', 'best_available')
                assert q['liveliness'] in ('system_default', 'automatic', 'manual_by_topic',
                                           'unknown', 'best_available')
    assert list(theirs['topics_with_message_count'][0]['topic_metadata'][
        'offered_qos_profiles'][0]) == QOS_KEYS


@pytest.mark.parametrize('storage', sorted(THEIRS_V9))
def test_rosbag2s_version_9_qos_profiles_read_and_encode_back_unchanged(storage):
    theirs = info_of(os.path.join(ROSBAG2, THEIRS_V9[storage]))
    seen = 0
    for t in theirs['topics_with_message_count']:
        profiles = t['topic_metadata']['offered_qos_profiles']
        parsed = rosbag2.parse_qos(profiles)
        assert len(parsed) == len(profiles)
        assert [rosbag2.qos_mapping(q, 9) for q in parsed] == profiles
        # and as the text of an MCAP channel's offered_qos_profiles
        assert rosbag2.parse_qos(rosbag2.qos_text(parsed, 9)) == parsed
        seen += len(profiles)
    assert seen > len(theirs['topics_with_message_count'])  # /parameter_events has several
    rosout = rosbag2.parse_qos([t['topic_metadata']['offered_qos_profiles']
                                for t in theirs['topics_with_message_count']
                                if t['topic_metadata']['name'] == '/rosout'][0])[0]
    assert (rosout.lifespan.sec, rosout.lifespan.nsec) == (10, 0)
    assert (rosout.deadline.sec, rosout.deadline.nsec) == (9223372036, 854775807)


@pytest.mark.parametrize('storage', sorted(THEIRS_V9))
def test_a_version_9_bag_without_its_storage_file_gets_one_line(storage, tmp_path, capsys):
    path = os.path.join(ROSBAG2, THEIRS_V9[storage])
    # the file its metadata.yaml names (relative_file_paths), said by name
    named = 'bag_with_topics_and_service_events_and_action.%s' % (
        'mcap' if storage == 'mcap' else 'db3')
    said = 'metadata.yaml names %s, which is not in %s' % (named, path)
    assert validate.main([path, '--quiet', '--out', str(tmp_path / 'v')]) == 2
    line = one_line(capsys.readouterr().err)
    assert line.startswith('validate: error: %s: ' % path) and line.endswith(said), line
    assert calibrate.main([path, '--out', str(tmp_path / 'c')]) == 2
    line = one_line(capsys.readouterr().err)
    assert line.startswith('calibrate: error: %s: ' % path) and line.endswith(said), line
    partial = tmp_path / 'x.partial'
    shutil.copytree(path, str(partial / 'x'))
    assert recover_cli.main([str(partial)]) == 2
    line = one_line(capsys.readouterr().err)
    assert line == 'recover: error: %s: metadata.yaml names %s, which is not in %s' % (
        partial, named, partial / 'x'), line
    assert not os.path.exists(str(tmp_path / 'x'))
    assert os.listdir(path) == ['metadata.yaml']  # nothing was created beside it


@pytest.mark.parametrize('listed, said', [
    (['a.mcap', 'b.mcap'], 'metadata.yaml names b.mcap, which is not in DIR'),
    (['b.db3', 'c.db3'], 'metadata.yaml names b.db3, c.db3, which are not in DIR'),
    (['old/a.mcap'], None),  # a folder prefix (rosbag2 before version 4): the file name
    (['a.mcap'], None),
    ([], None),
    ('b.mcap', None),  # not a list: nothing named
])
def test_missing_storage_names_the_listed_files_a_folder_lacks(tmp_path, listed, said):
    (tmp_path / 'a.mcap').write_bytes(b'')
    got = rosbag2.missing_storage(str(tmp_path), {'relative_file_paths': listed})
    assert got == (said and said.replace('DIR', str(tmp_path)))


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
