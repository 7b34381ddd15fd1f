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

"""A recording survives its recorder being killed: flush, kill -9, ``recover``, read."""

import os
import re
import shutil
import signal
import subprocess
import sys
import time

from crimp_twin.bag import reader, rosbag2
from crimp_twin.bag.errors import BagError
from crimp_twin.bag.recover import recover
from crimp_twin.bag.writer import BagRecorder
from crimp_twin.cli import recover as recover_cli
from crimp_twin.cli import validate
import pytest
import yaml

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KILL_AFTER_S = 13.0   # into the crimp, as in issue 11 (an MCAP chunk of 1 MiB holds ~18 s)


def outputs(i):
    return {'pump_pressure_pa': 1e5 * i, 'cylinder_pressure_pa': 1e5 * i, 'sensor_pa': 0.0,
            'ram_position_m': 1e-4 * i, 'ram_velocity_m_s': 0.0, 'ram_force_n': 0.0,
            'motor_angle_rad': 0.0, 'motor_speed_rad_s': 0.0, 'motor_torque_nm': 0.0,
            'motor_current_a': 1.0, 'energy_j': float(i), 'tool_state': 'ADVANCING'}


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_what_was_flushed_is_recovered_and_nothing_else(tmp_path, storage):
    bag = str(tmp_path / 'run')
    rec = BagRecorder(bag, storage=storage, metadata={'real_time_factor': '1'},
                      flush_period_s=3600.0)
    rec.open()
    for i in range(300):
        rec.write_outputs(0.01 * i, outputs(i))
    rec.flush()
    flushed = rec.count
    for i in range(300, 400):  # written, never flushed: lost with the process
        rec.write_outputs(0.01 * i, outputs(i))
    # what a kill leaves on disk: the files as they are now (the writer never closes)
    killed = tmp_path / 'killed.partial'
    shutil.copytree(bag + '.partial', str(killed))
    os.rename(str(killed / 'run'), str(killed / 'killed'))
    for name in os.listdir(str(killed / 'killed')):  # run.mcap, run.db3, run.db3-journal
        os.rename(str(killed / 'killed' / name),
                  str(killed / 'killed' / name.replace('run', 'killed')))
    rec.close()
    # what a kill leaves beside the recording: the note written at open (docs/node.md)
    with open(str(killed / 'INCOMPLETE.txt'), encoding='utf-8') as fh:
        assert 'and not (yet) closed' in fh.read()
    with open(os.path.join(REPO, 'docs', 'node.md'), encoding='utf-8') as fh:
        doc = ' '.join(fh.read().split())
    assert ('A `kill -9` leaves `DIR.partial/DIR` too, with the note as the recorder wrote it '
            'at open ("recording started at ... and not (yet) closed")') in doc
    report = recover(str(tmp_path / 'killed.partial'))
    out, last_ns = report.out, report.last_ns
    assert out == str(tmp_path / 'killed')
    assert report.count == flushed and not report.skipped
    got = reader.read_bag(out, required=['ram', 'energy'])
    assert list(got.series['energy'].columns['value']) == [float(i) for i in range(300)]
    assert got.series['ram'].t_ns.tolist() == [10**7 * i for i in range(300)]
    assert got.custom_data == {'real_time_factor': '1'}
    assert last_ns == 10**7 * 299
    with pytest.raises(BagError, match='exists already'):
        recover(str(tmp_path / 'killed.partial'))


def test_the_ros_distro_is_the_one_that_runs(monkeypatch):
    assert rosbag2.ros_distro({'ROS_DISTRO': 'jazzy'}) == 'jazzy'
    monkeypatch.setattr(rosbag2, '_rclpy_version', lambda: '9.1.2')
    assert rosbag2.ros_distro({}) == 'kilted'
    monkeypatch.setattr(rosbag2, '_rclpy_version', lambda: '7.1.5')
    assert rosbag2.ros_distro({}) == 'jazzy'
    monkeypatch.setattr(rosbag2, '_rclpy_version', lambda: None)
    assert rosbag2.ros_distro({}) == rosbag2.DEFAULT_DISTRO


def test_recover_refuses_what_is_not_a_recording(tmp_path, capsys):
    (tmp_path / 'empty').mkdir()
    assert recover_cli.main([str(tmp_path / 'empty')]) == 2
    assert 'no .mcap or .db3 storage file inside' in capsys.readouterr().err
    (tmp_path / 'x.partial').mkdir()
    assert recover_cli.main([str(tmp_path / 'x.partial')]) == 2
    assert 'no .mcap or .db3 storage file inside' in capsys.readouterr().err
    assert recover_cli.main([str(tmp_path / 'nothing')]) == 2
    assert 'no such folder' in capsys.readouterr().err


def _truncated_bag(root):
    """Write a closed MCAP bag (metadata.yaml and all), then cut it inside its fourth chunk."""
    import helpers_bag_attacks as attacks
    bag = attacks.good_bag(os.path.join(str(root), 'cut'), chunks=5, per_chunk=50)
    file = attacks.mcap_file(bag)
    start, length = attacks.chunk_offsets(file)[4]
    with open(file, 'r+b') as fh:
        fh.truncate(start + length // 2)
    return bag


def test_a_truncated_bag_is_refused_with_the_way_forward_and_recover_takes_it(
        tmp_path, capsys):
    from crimp_twin.cli import calibrate, monitor
    bag = _truncated_bag(tmp_path)
    # issue 29 item 8: each refusal names recover, with the bag's own path
    for main, extra in ((validate.main, ['--quiet']), (calibrate.main, []),
                        (monitor.main, ['--quiet'])):
        assert main([bag, '--out', str(tmp_path / 'out')] + extra) == 2
        err = capsys.readouterr().err
        assert err.count('\n') == 1 and 'Traceback' not in err, err
        assert 'truncated or corrupt' in err, err
        assert '`python -m crimp_twin recover %s` salvages what reads whole' % bag in err, err
    # recover takes the bag by its own name (it refused anything not named DIR.partial) ...
    assert recover_cli.main([bag]) == 0, capsys.readouterr().err
    said = re.search(r'recovered (\d+) messages into %s\.recovered' % re.escape(bag),
                     capsys.readouterr().out)
    # (the count the recovered bag holds, read by rosbags: the writer's topics per sample
    # times the samples of the whole chunks, and the inputs)
    from rosbags.rosbag2 import Reader
    with Reader(bag + '.recovered') as held:
        assert said and int(said.group(1)) == held.message_count > 0
    got = reader.read_bag(bag + '.recovered', required=['energy'])
    # ... and salvages what it salvages when the bag is renamed DIR.partial: three whole chunks
    renamed = tmp_path / 'renamed.partial'
    shutil.copytree(bag, str(renamed / 'renamed'))
    os.rename(str(renamed / 'renamed' / 'cut.mcap'), str(renamed / 'renamed' / 'renamed.mcap'))
    os.unlink(str(renamed / 'renamed' / 'metadata.yaml'))
    assert recover(str(renamed)).count == int(said.group(1))
    again = reader.read_bag(str(tmp_path / 'renamed'), required=['energy'])
    assert got.series['energy'].columns['value'].tolist() == \
        again.series['energy'].columns['value'].tolist() == [float(i) for i in range(150)]
    assert got.custom_data == again.custom_data == {'k': 'v'}


def test_monitor_says_a_partial_folder_is_an_interrupted_recording(tmp_path, capsys):
    from crimp_twin.cli import monitor
    bag = _truncated_bag(tmp_path)
    partial = tmp_path / 'p.partial'
    shutil.copytree(bag, str(partial / 'p'))
    os.unlink(str(partial / 'p' / 'metadata.yaml'))
    for path in (partial, partial / 'p'):
        assert monitor.main([str(path), '--out', str(tmp_path / 'out')]) == 2
        err = capsys.readouterr().err
        assert 'no bags in it' not in err, err
        assert ('%s: an interrupted recording (no metadata.yaml): make it a bag with '
                '`python -m crimp_twin recover %s`' % (path, partial)) in err, err


# each storage at one rate in the suite; the other two cases are long (make bench runs them)
@pytest.mark.parametrize('storage,rate_hz', [
    ('mcap', 1000), ('sqlite3', 100),
    pytest.param('mcap', 100, marks=pytest.mark.slow),
    pytest.param('sqlite3', 1000, marks=pytest.mark.slow)])
def test_sigkill_of_a_recording_node_then_recover_then_validate(tmp_path, capsys, storage,
                                                                rate_hz):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool, String

    from crimp_twin.node.sim_node import COMMAND_QOS, STATE_QOS

    bag = str(tmp_path / 'run')
    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))
    proc = subprocess.Popen(
        [sys.executable, '-m', 'crimp_twin', 'sim', '--ros-args', '-p', 'record_bag:=' + bag,
         '-p', 'record_storage:=' + storage, '-p', 'publish_rate_hz:=%d.0' % rate_hz,
         '-p', 'record_diagnostics:=%s' % str(rate_hz == 100).lower(),
         # the paper's reading: the as-is crimp (11.4 s), which validate replays from the
         # bag's battery_voltage as the offline model's ideal source
         '-p', 'battery_source:=ideal', '-r', '__ns:=/killed_' + storage],
        cwd=str(tmp_path), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('killer', namespace='/killed_' + storage, context=context)
    seen = {'state': None, 'stamps': []}
    node.create_subscription(String, 'tool_state',
                             lambda m: seen.__setitem__('state', m.data), STATE_QOS)
    # reliable (the node's streams are, REP 2003) and deep enough for the bursts between
    # two spin_once calls: the test sees every message published
    node.create_subscription(
        JointState, 'ram', lambda m: seen['stamps'].append(
            m.header.stamp.sec * 10**9 + m.header.stamp.nanosec), 1000)
    trigger = node.create_publisher(Bool, 'trigger', COMMAND_QOS)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    try:
        end = time.monotonic() + 120.0
        while not (seen['stamps'] and trigger.get_subscription_count()):
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < end, 'the recording node did not come up'
            ex.spin_once(timeout_sec=0.05)
        trigger.publish(Bool(data=True))
        end = time.monotonic() + KILL_AFTER_S
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        proc.send_signal(signal.SIGKILL)  # no handler, no close: the files as they are
        proc.wait(timeout=10.0)
        published = list(seen['stamps'])
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stderr.close()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    assert proc.returncode == -signal.SIGKILL
    assert not os.path.exists(bag) and os.path.isdir(bag + '.partial')

    assert recover_cli.main([bag + '.partial']) == 0
    assert 'recovered' in capsys.readouterr().out
    # the bag says which distribution recorded it (kilted with the wheels here), as rosbag2
    with open(os.path.join(bag, 'metadata.yaml'), encoding='utf-8') as fh:
        info = yaml.safe_load(fh)['rosbag2_bagfile_information']
    assert info['ros_distro'] == rosbag2.ros_distro()
    assert info['custom_data']['real_time_factor'] == '1'
    assert all(t['topic_metadata']['type_description_hash'].startswith('RIHS01_')
               for t in info['topics_with_message_count'])
    diagnostics = [t['message_count'] for t in info['topics_with_message_count']
                   if t['topic_metadata']['name'] == '/diagnostics']
    assert diagnostics == ([] if rate_hz != 100 else [diagnostics[0]])
    assert rate_hz != 100 or diagnostics[0] >= 5  # (1 Hz, 13 s)
    got = reader.read_bag(bag, {'ram': '/killed_%s/ram' % storage},
                          required=['ram'], optional=[])
    ram = set(got.series['ram'].t_ns.tolist())
    # the recovered bag is the stream's prefix, with no hole: every sample published up to
    # the bag's last one is in it (the bag also has the samples from before this test's
    # subscription matched).  What a kill loses is the tail the recorder had not flushed;
    # its length is wall time (the flush period, and how far a busy machine let the bag
    # thread fall behind: 1.4 s once at 1 kHz beside two busy processes and the other DDS
    # tests), so bench/bag_kill_bench.py measures it and this test does not assert it.
    last = max(ram)
    # (not vacuous: the test saw the stream for most of the run, at whatever rate a busy
    # machine let the node keep, and the bag holds most of what it saw)
    assert len(published) >= 50 and max(published) - min(published) > 0.5 * KILL_AFTER_S * 1e9
    assert last - min(published) > 0.5 * (max(published) - min(published)), (
        last, min(published), max(published))
    assert [t for t in published if t <= last and t not in ram] == []
    # (over the span the test saw: the bag starts before discovery lets the test listen)
    seen_span = [t for t in ram if min(published) <= t <= max(published)]
    assert len(seen_span) < len(published) * 1.1
    # and the offline model reads it: the crimp (11.3 s) cut off before the kill at 13 s,
    # under the namespace the bag names (issue 29: it took nine --map flags)
    argv = [bag, '--quiet', '--out', str(tmp_path / 'report')]
    assert validate.main(argv) in (0, 1), capsys.readouterr()
    assert os.path.isfile(str(tmp_path / 'report' / 'validate.json'))
