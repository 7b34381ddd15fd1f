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

"""Bag writing and reading: round trip, QoS metadata, distros, interrupted recordings."""

import os
import subprocess
import sys

from crimp_twin.bag import BagError
from crimp_twin.bag.reader import read_bag
from crimp_twin.bag.writer import BagRecorder, partial_path, write_result_bag
from crimp_twin.model.states import S, Y
import numpy as np
import pytest
import yaml

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data')
ALL_OUTPUTS = ('pump_pressure', 'cylinder_pressure', 'pressure_sensor', 'ram', 'motor',
               'motor_current', 'energy', 'tool_state')


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_result_round_trip(tool, short_run, tmp_path, storage):
    path = write_result_bag(short_run, tool, str(tmp_path / 'run'), storage=storage,
                            epoch_offset_s=100.0)
    assert path == str(tmp_path / 'run')
    assert not os.path.exists(partial_path(path))
    rec = read_bag(path)
    assert rec.storage == storage
    n = short_run.t.size
    atm = tool.fluid.atmospheric_pressure_pa
    for key in ALL_OUTPUTS[:-1]:
        assert rec.series[key].size == n
    np.testing.assert_allclose(rec.series['cylinder_pressure'].columns['value'],
                               short_run.x[:, S.P_CYL] + atm)
    np.testing.assert_allclose(rec.series['pressure_sensor'].columns['value'],
                               short_run.sensor_pa + atm)
    np.testing.assert_allclose(rec.series['ram'].columns['effort'],
                               short_run.y[:, Y.RAM_FORCE])
    np.testing.assert_allclose(rec.series['motor_current'].columns['value'],
                               short_run.y[:, Y.CURRENT])
    # header stamps = sample time + epoch offset
    t = rec.series['ram'].t_ns
    np.testing.assert_array_equal(t, np.round((short_run.t + 100.0) * 1e9).astype(np.int64))
    # inputs on change: trigger off at 0, on at 0.1 s
    trig = rec.series['trigger']
    assert list(trig.columns['value']) == [0.0, 1.0]
    assert trig.t_ns[1] == pytest.approx(100.1e9, abs=1.5e6)
    assert rec.series['tool_state'].text[:2] == ['IDLE', 'ADVANCING']
    assert rec.topics['/ram'] == 'sensor_msgs/msg/JointState'
    assert rec.topics['/battery_voltage'] == 'std_msgs/msg/Float64'


def test_qos_metadata(tool, short_run, tmp_path):
    path = write_result_bag(short_run, tool, str(tmp_path / 'q'), rate_hz=100.0)
    with open(os.path.join(path, 'metadata.yaml'), encoding='utf-8') as fh:
        info = yaml.safe_load(fh)['rosbag2_bagfile_information']
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
           for t in info['topics_with_message_count']}
    # version 9 writes the profiles as a list of mappings with names
    assert qos['/ram'][0]['reliability'] == 'reliable'        # streams: REP 2003
    assert qos['/ram'][0]['depth'] == 10
    assert qos['/trigger'][0]['reliability'] == 'reliable'    # commands
    assert qos['/tool_state'][0]['durability'] == 'transient_local'
    assert info['custom_data']['source'] == 'crimp_twin offline simulation'
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    assert counts['/ram'] == 101  # 1 s at 100 Hz, both ends


@pytest.mark.parametrize('distro,version', [('humble', 8), ('jazzy', 9), ('kilted', 9)])
def test_distro_bags_are_read(distro, version):
    path = os.path.join(DATA, 'twin_%s' % distro)
    with open(os.path.join(path, 'metadata.yaml'), encoding='utf-8') as fh:
        info = yaml.safe_load(fh)['rosbag2_bagfile_information']
    assert info['version'] == version
    assert info['custom_data']['distro'] == distro
    rec = read_bag(path)
    assert info['ros_distro'] == distro
    assert '/metadata' not in [t['topic_metadata']['name']
                               for t in info['topics_with_message_count']]
    for key in ALL_OUTPUTS + ('trigger', 'battery_voltage'):
        assert key in rec.series, key
    ram = rec.series['ram'].columns['position']
    assert ram[-1] > ram[0] + 1e-3  # the ram advanced
    p = rec.series['cylinder_pressure'].columns['value']
    assert np.all(p > 0.9e5)  # absolute pressure
    assert np.all(np.diff(rec.series['energy'].columns['value']) >= 0.0)


def test_reference_is_labelled_synthetic():
    for name in ('reference_750mcm', 'reference_750mcm_sqlite3'):
        rec = read_bag(os.path.join(DATA, name))
        assert rec.custom_data['synthetic'] == 'true'
        assert 'SYNTHETIC' in rec.custom_data['description']
        assert 'synthetic: true' in rec.metadata_text()


def test_fixtures_are_small():
    total = sum(os.path.getsize(os.path.join(root, f))
                for root, _, files in os.walk(DATA) for f in files)
    assert total < 2e6


def test_interrupted_recording_is_left_incomplete(tool, tmp_path, capsys):
    path = str(tmp_path / 'live')
    rec = BagRecorder(path, atmospheric_pa=101325.0)
    with pytest.raises(KeyboardInterrupt):
        with rec:
            rec.write_inputs(0.0, trigger=True, voltage_v=18.0)
            rec.write_outputs(0.001, {'pump_pressure_pa': 1.0, 'cylinder_pressure_pa': 1.0,
                                      'sensor_pa': 0.0, 'ram_position_m': 0.0,
                                      'ram_velocity_m_s': 0.0, 'ram_force_n': 0.0,
                                      'motor_angle_rad': 0.0, 'motor_speed_rad_s': 0.0,
                                      'motor_torque_nm': 0.0, 'motor_current_a': 0.0,
                                      'energy_j': 0.0, 'tool_state': 'ADVANCING'})
            raise KeyboardInterrupt
    assert not os.path.exists(path)
    assert rec.incomplete
    partial = partial_path(path)
    assert os.path.isfile(os.path.join(partial, 'INCOMPLETE.txt'))
    assert 'incomplete bag left at' in capsys.readouterr().err
    # what was written up to the interruption is still readable
    got = read_bag(os.path.join(partial, 'live'))
    assert got.series['trigger'].size == 1
    # and a new recording under the same name is refused until it is dealt with
    with pytest.raises(BagError, match='interrupted recording'):
        BagRecorder(path).open()


def test_failed_write_never_completes(tool, short_run, tmp_path, monkeypatch):
    from crimp_twin.bag import writer
    calls = {'n': 0}
    real = writer.BagRecorder.write_outputs

    def failing(self, t, out):
        calls['n'] += 1
        if calls['n'] > 5:
            raise RuntimeError('disk full')
        real(self, t, out)

    monkeypatch.setattr(writer.BagRecorder, 'write_outputs', failing)
    path = str(tmp_path / 'fail')
    with pytest.raises(RuntimeError, match='disk full'):
        write_result_bag(short_run, tool, path)
    assert not os.path.exists(path)
    assert os.path.isdir(partial_path(path))


def test_existing_bag_is_not_overwritten(tool, short_run, tmp_path):
    path = str(tmp_path / 'x')
    os.mkdir(path)
    with pytest.raises(BagError, match='exists already'):
        write_result_bag(short_run, tool, path)


def test_bag_package_needs_no_rclpy():
    code = ('import sys; sys.modules["rclpy"] = None; '
            'import crimp_twin.bag.reader, crimp_twin.bag.writer, crimp_twin.bag.compare, '
            'crimp_twin.bag.report, crimp_twin.cli.validate; print("ok")')
    out = subprocess.run([sys.executable, '-c', code], cwd=os.path.dirname(os.path.dirname(DATA)),
                         capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == 'ok'


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_bags_carry_type_hashes_and_the_ros_distro_as_rosbag2_writes_them(
        tool, short_run, tmp_path, storage):
    import sqlite3
    from crimp_twin.bag.convert import typestore
    path = write_result_bag(short_run, tool, str(tmp_path / storage), rate_hz=100.0,
                            storage=storage, distro='kilted')
    with open(os.path.join(path, 'metadata.yaml'), encoding='utf-8') as fh:
        info = yaml.safe_load(fh)['rosbag2_bagfile_information']
    assert info['ros_distro'] == 'kilted'
    (name,) = info['relative_file_paths']
    if storage == 'mcap':
        raw = open(os.path.join(path, name), 'rb').read()
        ram_hash = typestore('kilted').hash_rihs01('sensor_msgs/msg/JointState').encode()
        # in every channel record: the chunk's and the summary's copy
        assert raw.count(b'topic_type_hash') == 2 * len(info['topics_with_message_count'])
        assert ram_hash in raw
    else:
        with sqlite3.connect(os.path.join(path, name)) as db:
            assert db.execute('SELECT ros_distro FROM schema').fetchall() == [('kilted',)]
    # and the bag still reads
    assert read_bag(path, required=['ram']).series['ram'].size == 101


def test_crimp_bag_epoch_is_a_real_date_by_default_and_settable(tmp_path):
    from crimp_twin.cli import crimp as crimp_cli
    import time
    before = time.time()
    base = ['--voltage', '18', '--time-limit', '0.2', '--quiet']
    assert crimp_cli.main(base + ['--bag', str(tmp_path / 'now')]) == 0
    start = read_bag(str(tmp_path / 'now'), required=['ram']).series['ram'].t_ns[0] * 1e-9
    assert before - 1.0 <= start <= time.time()
    assert crimp_cli.main(base + ['--bag', str(tmp_path / 'fixed'),
                                  '--epoch', '2026-01-01T00:00:00Z']) == 0
    start = read_bag(str(tmp_path / 'fixed'), required=['ram']).series['ram'].t_ns[0]
    assert start == 1767225600 * 10**9
    assert crimp_cli.main(base + ['--bag', str(tmp_path / 'bad'), '--epoch', 'soon']) == 2


@pytest.fixture
def small_disk(tmp_path):
    """Mount a 256 KiB tmpfs (a disk that fills up), or skip where mounting is not allowed."""
    mnt = tmp_path / 'small_disk'
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(
            ['mount', '-t', 'tmpfs', '-o', 'size=256k', 'tmpfs', str(mnt)],
            capture_output=True).returncode != 0:
        pytest.skip('a full disk needs a small tmpfs (root and mount)')
    try:
        yield mnt
    finally:
        subprocess.run(['umount', '-l', str(mnt)], capture_output=True)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_a_full_disk_still_leaves_a_filled_incomplete_note(small_disk, storage, capsys):
    path = str(small_disk / 'full')
    rec = BagRecorder(path, storage=storage, atmospheric_pa=101325.0).open()
    note = os.path.join(partial_path(path), 'INCOMPLETE.txt')
    assert 'not (yet) closed' in open(note, encoding='utf-8').read()  # a kill says so too
    with open(str(small_disk / 'filler'), 'wb', buffering=0) as fh:  # to the last block
        with pytest.raises(OSError):
            while True:
                fh.write(b'\0' * 4096)
    import sqlite3
    with pytest.raises((OSError, sqlite3.Error)):  # sqlite3: 'database or disk is full'
        for i in range(10**6):
            rec.write_inputs(i * 1e-3, trigger=bool(i % 2), voltage_v=18.0)
            if i % 50 == 0:
                rec.flush()
    rec.abort('failed: [Errno 28] No space left on device')
    text = open(note, encoding='utf-8').read()
    assert text.startswith('incomplete recording (failed: [Errno 28] No space left on device)')
    assert 'was not moved to %s' % path in text and text.endswith('\n')
    assert 'incomplete bag left at' in capsys.readouterr().err
