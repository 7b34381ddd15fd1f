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

"""``validate BAG``: the synthetic reference passes, wrong twins fail, bad input exits 2."""

import json
import os
import shutil

from crimp_twin.bag import compare
from crimp_twin.bag.writer import BagRecorder, result_outputs, write_result_bag
from crimp_twin.cli import validate
import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, 'data')


def run(capsys, *argv):
    rc = validate.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def metrics(path):
    with open(path, encoding='utf-8') as fh:
        doc = json.load(fh)
    return {s['name']: s for s in doc['signals']}, doc


@pytest.fixture(scope='module')
def reference_report(tmp_path_factory, references):
    out = tmp_path_factory.mktemp('ref')
    rc = validate.main([references[0], '--report', str(out / 'ref'), '--quiet'])
    return rc, out / 'ref'


def test_reference_within_thresholds(reference_report):
    rc, prefix = reference_report
    assert rc == 0
    sig, doc = metrics(str(prefix) + '.json')
    assert doc['passed'] and doc['synthetic']
    assert set(sig) == {'ram_position', 'cylinder_pressure', 'motor_current', 'energy'}
    assert sig['energy']['derived']  # not recorded: voltage x current
    assert sig['ram_position']['max_pct'] < 2.0
    assert sig['energy']['max_pct'] < 2.0
    assert all(s['twin_gaps'] == 0 for s in sig.values())  # the offline grid is regular
    assert os.path.getsize(str(prefix) + '.png') > 10000
    with open(str(prefix) + '.md', encoding='utf-8') as fh:
        text = fh.read()
    assert 'Synthetic recording' in text and '| Ram position |' in text


def test_sqlite3_and_mcap_agree(reference_report, references, tmp_path, capsys):
    _, prefix = reference_report
    rc, _, _ = run(capsys, references[1], '--report', tmp_path / 'sq', '--quiet')
    assert rc == 0
    a, doc_a = metrics(str(prefix) + '.json')
    b, doc_b = metrics(str(tmp_path / 'sq') + '.json')
    assert doc_a['storage'] == 'mcap' and doc_b['storage'] == 'sqlite3'
    for name in a:
        for field in ('samples', 'max_error', 'max_pct', 'rms_error', 'full_scale'):
            assert a[name][field] == pytest.approx(b[name][field], rel=1e-12), (name, field)


@pytest.mark.parametrize('override,flagged', [
    ('gear.ratio=11.646', 'energy'),                                    # gear ratio +10 %
    ('electronics.cutoff_pressure_pa=65550000', 'cylinder_pressure'),  # cutoff -5 %
])
def test_wrong_parameter_is_flagged(capsys, tmp_path, references, override, flagged):
    rc, out, _ = run(capsys, references[0], '--set', override, '--out', tmp_path)
    assert rc == 1
    assert '**EXCEEDED**' in out
    sig, doc = metrics(str(tmp_path / 'validate.json'))
    assert not doc['passed'] and not sig[flagged]['passed']
    assert doc['overrides'] == [override]


def test_limit_options(capsys, tmp_path, references):
    # a limit tighter than the instrument noise flags the reference itself
    rc, out, _ = run(capsys, references[0], '--max-pct', 'ram_position=0.01', '--quiet')
    assert rc == 1
    rc, _, err = run(capsys, references[0], '--max-pct', 'speed=3')
    assert rc == 2 and 'unknown signal' in err
    bad = tmp_path / 'limits.yaml'
    bad.write_text('thresholds:\n  ram_position: {max_pct: -1}\n')
    rc, _, err = run(capsys, references[0], '--thresholds', bad)
    assert rc == 2 and str(bad) in err and len(err.strip().splitlines()) == 1


# -- small bags for the bad-input cases ------------------------------------------------------

def custom_bag(path, tool, res, *, topics=None, names=None, nan_every=0, backwards_at=None,
               all_nan=False, write=True, voltage_v=18.0, ahead_s=None):
    rec = BagRecorder(str(path), topics=topics, names=names,
                      atmospheric_pa=tool.fluid.atmospheric_pressure_pa)
    with rec:
        if not write:
            return str(path)
        rec.write_inputs(0.0, trigger=False, retract=False, voltage_v=voltage_v)
        rec.write_inputs(0.1, trigger=True)
        for i in range(0, res.t.size, 10):
            out = result_outputs(res, i)
            t = float(res.t[i])
            if all_nan or (nan_every and (i // 10) % nan_every == 1):
                out['ram_position_m'] = float('nan')
            stamp = t - 0.05 if backwards_at is not None and i == backwards_at else None
            rec.write_outputs(t, out, stamp_s=stamp)
        if ahead_s is not None:  # one more sample, far ahead of the others
            rec.write_outputs(float(res.t[-1]) + ahead_s, result_outputs(res, res.t.size - 1))
    return str(path)


def assert_one_line(err, *needles):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert 'Traceback' not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])


def test_twin_bag_matches_twin(capsys, tmp_path, tool, short_run):
    path = write_result_bag(short_run, tool, str(tmp_path / 'twin'), rate_hz=200.0)
    rc, _, _ = run(capsys, path, '--report', tmp_path / 'r', '--quiet')
    assert rc == 0
    sig, _ = metrics(str(tmp_path / 'r.json'))
    assert set(sig) == {'ram_position', 'cylinder_pressure', 'pump_pressure',
                        'sensor_pressure', 'motor_current', 'energy'}
    assert not sig['energy']['derived']
    for s in sig.values():
        assert s['max_pct'] < 0.5, s


@pytest.mark.parametrize('distro', ['humble', 'jazzy', 'kilted'])
def test_distro_bags_validate(capsys, distro):
    # written by an earlier calibration: read and compared (0 or 1), never unusable (2)
    rc, out, err = run(capsys, os.path.join(DATA, 'twin_%s' % distro), '--quiet')
    assert rc in (0, 1), err


def test_missing_topic(capsys, tmp_path, tool, short_run):
    path = custom_bag(tmp_path / 'b', tool, short_run, topics=['battery_voltage', 'ram'])
    rc, _, err = run(capsys, path)
    assert rc == 2
    assert_one_line(err, path, '/trigger', 'not in the bag')
    rc, _, err = run(capsys, os.path.join(DATA, 'twin_jazzy'), '--map', 'ram=/tool/ram')
    assert rc == 2
    assert_one_line(err, 'twin_jazzy', '/tool/ram', 'not in the bag')


def test_map_renamed_topics(capsys, tmp_path, tool, short_run):
    path = custom_bag(tmp_path / 'b', tool, short_run,
                      names={'trigger': '/tool/trigger', 'ram': '/tool/ram'})
    rc, _, err = run(capsys, path, '--quiet')
    assert rc == 2 and '/trigger' in err
    rc, _, err = run(capsys, path, '--map', 'trigger=/tool/trigger', '--map',
                     'ram=tool/ram', '--quiet')
    assert rc == 0, err


def test_wrong_message_type(capsys, tmp_path, tool, short_run):
    path = custom_bag(tmp_path / 'b', tool, short_run,
                      topics=['trigger', 'battery_voltage', 'motor_current'],
                      names={'motor_current': '/ram'})
    rc, _, err = run(capsys, path, '--map', 'ram=/ram')
    assert rc == 2
    assert_one_line(err, path, '/ram', 'std_msgs/msg/Float64', 'sensor_msgs/msg/JointState')


def test_empty_bag(capsys, tmp_path, tool, short_run):
    path = custom_bag(tmp_path / 'b', tool, short_run, write=False)
    rc, _, err = run(capsys, path)
    assert rc == 2
    assert_one_line(err, path, '/trigger', 'empty bag')


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_truncated_file(capsys, tmp_path, tool, short_run, storage):
    path = write_result_bag(short_run, tool, str(tmp_path / 'b'), storage=storage)
    name = os.path.join(path, 'b.' + ('mcap' if storage == 'mcap' else 'db3'))
    size = os.path.getsize(name)
    with open(name, 'r+b') as fh:
        fh.truncate(size // 2)
    rc, _, err = run(capsys, path)
    assert rc == 2
    assert_one_line(err, path, '/trigger', 'truncated or corrupt')


@pytest.mark.parametrize('sql, words', [
    ('ALTER TABLE messages RENAME TO old_messages',
     "not a rosbag2 sqlite3 file: it has no table 'messages' (its tables: "),
    ('ALTER TABLE topics RENAME COLUMN type TO msgtype',
     "not a rosbag2 sqlite3 file: its table 'topics' has no column 'type' (its columns: "),
])
def test_a_renamed_sqlite3_table_is_named(capsys, tmp_path, tool, short_run, sql, words):
    import sqlite3
    path = write_result_bag(short_run, tool, str(tmp_path / 'b'), storage='sqlite3')
    with sqlite3.connect(os.path.join(path, 'b.db3')) as db:
        db.execute(sql)
    rc, _, err = run(capsys, path)
    assert rc == 2
    assert_one_line(err, path, '/trigger', words)


def test_a_namespaced_recording_needs_no_map(capsys, tmp_path, tool, short_run):
    """Issue 29 item 16: the bag names its node; nine --map flags were needed."""
    from crimp_twin.bag import reader
    from crimp_twin.bag.topics import TOPICS
    names = {t.key: '/line_2/t1' + t.name for t in TOPICS if t.role != 'optional'}
    path = write_result_bag(short_run, tool, str(tmp_path / 'ns'), names=names, metadata={
        'source': 'crimp_twin sim node /line_2/t1/crimp_twin'})
    assert reader.recorded_namespace(path) == '/line_2/t1'
    rc, _, err = run(capsys, path, '--quiet', '--out', tmp_path / 'v')
    assert rc in (0, 1), err
    report = json.load(open(str(tmp_path / 'v' / 'validate.json'), encoding='utf-8'))
    assert {s['name'] for s in report['signals']} >= {'ram_position', 'cylinder_pressure'}
    # a bag that does not name its node: --namespace offline
    bare = write_result_bag(short_run, tool, str(tmp_path / 'bare'), names=names)
    assert reader.recorded_namespace(bare) == ''
    rc, _, err = run(capsys, bare, '--quiet', '--out', tmp_path / 'w')
    assert rc == 2
    assert_one_line(err, bare, '/trigger', 'not in the bag')
    rc, _, err = run(capsys, bare, '--quiet', '--out', tmp_path / 'w', '--namespace',
                     'line_2/t1')
    assert rc in (0, 1), err
    # and --map still overrides one topic
    rc, _, err = run(capsys, path, '--quiet', '--out', tmp_path / 'x',
                     '--map', 'trigger=/elsewhere/trigger')
    assert rc == 2
    assert_one_line(err, path, '/elsewhere/trigger', 'not in the bag')


def test_garbage_file(capsys, tmp_path):
    path = tmp_path / 'junk'
    shutil.copytree(os.path.join(DATA, 'twin_jazzy'), path)
    (path / 'twin_jazzy.mcap').write_bytes(b'\x89MCAP0\r\n' + b'\x00' * 100)
    rc, _, err = run(capsys, path)
    assert rc == 2
    assert_one_line(err, str(path), 'truncated or corrupt')


def test_no_such_bag(capsys, tmp_path):
    rc, _, err = run(capsys, tmp_path / 'nope')
    assert rc == 2
    assert_one_line(err, 'nope', 'no such bag')


@pytest.mark.parametrize('volts, words', [
    (1e6, 'above the pack maximum 21 V'), (-1.0, 'negative'), (21.5, 'above the pack')])
def test_voltage_the_node_would_reject_is_unusable(capsys, tmp_path, tool, short_run, volts,
                                                   words):
    # one rule for the node, the CLI and a bag: battery.max_voltage_v of the tool
    path = custom_bag(tmp_path / 'b', tool, short_run, voltage_v=volts)
    rc, _, err = run(capsys, path)
    assert rc == 2
    assert_one_line(err, path, '/battery_voltage', words)
    rc, _, err = run(capsys, path, '--voltage', '25')
    assert rc == 2
    assert_one_line(err, '--voltage: above the pack maximum 21 V, got 25.0 V')


def test_a_stamp_far_ahead_is_refused_not_simulated(capsys, tmp_path, tool, short_run):
    path = custom_bag(tmp_path / 'b', tool, short_run, ahead_s=1e5)
    rc, _, err = run(capsys, path)
    assert rc == 2
    assert_one_line(err, path, 'longer than the 600 s the offline model simulates')


def test_report_targets_are_checked_before_the_run(capsys, tmp_path):
    bag = os.path.join(DATA, 'twin_jazzy')
    (tmp_path / 'r.json').mkdir()
    rc, _, err = run(capsys, bag, '--report', tmp_path / 'r')
    assert rc == 2
    assert_one_line(err, 'r.json: is a folder')
    (tmp_path / 'file').write_text('x')
    rc, _, err = run(capsys, bag, '--out', tmp_path / 'file')
    assert rc == 2
    assert_one_line(err, 'exists and is not a folder')


def test_backwards_timestamps(capsys, tmp_path, tool, short_run):
    path = custom_bag(tmp_path / 'b', tool, short_run, backwards_at=500)
    rc, _, err = run(capsys, path)
    assert rc == 2
    assert_one_line(err, path, 'backwards')
    assert '/ram' in err or '/pump_pressure' in err


def test_nan_samples_are_excluded_and_counted(capsys, tmp_path, tool, short_run):
    path = custom_bag(tmp_path / 'b', tool, short_run, nan_every=4)
    rc, _, err = run(capsys, path, '--report', tmp_path / 'r', '--quiet')
    assert rc == 0, err
    sig, _ = metrics(str(tmp_path / 'r.json'))
    assert sig['ram_position']['nan_excluded'] == 25
    assert sig['ram_position']['samples'] == 101 - 25
    assert sig['cylinder_pressure']['nan_excluded'] == 0


def test_all_nan_is_unusable(capsys, tmp_path, tool, short_run):
    path = custom_bag(tmp_path / 'b', tool, short_run, all_nan=True)
    rc, _, err = run(capsys, path)
    assert rc == 2
    assert_one_line(err, path, '/ram', 'NaN')


def test_trigger_never_pressed(capsys, tmp_path, tool, short_run):
    path = str(tmp_path / 'b')
    rec = BagRecorder(path, topics=['trigger', 'battery_voltage', 'ram'])
    with rec:
        rec.write_inputs(0.0, trigger=False, voltage_v=18.0)
        rec.write_outputs(0.0, result_outputs(short_run, 0))
        rec.write_outputs(0.5, result_outputs(short_run, 1))
    rc, _, err = run(capsys, path)
    assert rc == 2
    assert_one_line(err, path, '/trigger', 'never pressed')


def test_twin_gaps_are_not_interpolated_across():
    t_twin = np.concatenate([np.arange(0.0, 0.0105, 0.001), np.arange(0.015, 0.0205, 0.001)])
    t = np.array([0.0, 0.0005, 0.010, 0.0112, 0.0125, 0.0149, 0.015, 0.0155, 0.020])
    covered = compare.twin_covers(t, t_twin)
    # 10 ms -> 15 ms is a 5-spacing gap: only its end points are compared
    assert covered.tolist() == [True, True, True, False, False, False, True, True, True]
    # one missing sample (a 2 ms gap) is still interpolated at the default factor
    assert compare.twin_covers([0.0045], np.array([0.0, 0.001, 0.002, 0.003, 0.004, 0.006]))[0]
    assert not compare.twin_covers([0.5], np.array([0.0])).any()  # one sample: nothing


def real_tool_bag(src, dst):
    """
    Rewrite a reference bag as a real tool's logger might have written it.

    The ram is joint 1 (``ram_joint``, in mm) of a two-joint JointState on /arm, the
    voltage and current come from a BatteryState on /pack, and the cylinder pressure is
    gauge bar.
    """
    import pathlib
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import Writer
    from crimp_twin.bag.convert import typestore
    store = typestore('jazzy')
    types = store.types
    atm = 101325.0
    with AnyReader([pathlib.Path(src)], default_typestore=store) as bag:
        msgs = [(c.topic, t, bag.deserialize(raw, c.msgtype))
                for c, t, raw in bag.messages()]
    voltage = [m.data for topic, _, m in msgs if topic == '/battery_voltage'][0]
    msgs.sort(key=lambda item: item[1])
    writer = Writer(dst, version=9)
    with writer:
        conns = {}

        def put(topic, msgtype, t, msg):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=store)
            writer.write(conns[topic], t, store.serialize_cdr(msg, msgtype))
        for topic, t, msg in msgs:
            if topic == '/battery_voltage':
                voltage = msg.data  # the pack reports the voltage in force
            elif topic == '/trigger':
                put(topic, 'std_msgs/msg/Bool', t, msg)
            elif topic == '/ram':
                msg.name = ['clamp', 'ram_joint']
                for field in ('position', 'velocity', 'effort'):
                    value = getattr(msg, field)[0] * (1e3 if field != 'effort' else 1.0)
                    setattr(msg, field, np.array([0.0, value]))
                put('/arm', 'sensor_msgs/msg/JointState', t, msg)
            elif topic == '/cylinder_pressure':
                msg.fluid_pressure = (msg.fluid_pressure - atm) / 1e5
                put(topic, 'sensor_msgs/msg/FluidPressure', t, msg)
            elif topic == '/motor_current':
                pack = types['sensor_msgs/msg/BatteryState'](
                    header=types['std_msgs/msg/Header'](
                        stamp=types['builtin_interfaces/msg/Time'](
                            sec=t // 10**9, nanosec=t % 10**9), frame_id='pack'),
                    voltage=voltage, temperature=np.nan, current=-msg.data, charge=np.nan,
                    capacity=np.nan, design_capacity=np.nan, percentage=np.nan,
                    power_supply_status=2, power_supply_health=0, power_supply_technology=2,
                    present=True, cell_voltage=np.array([], dtype=np.float32),
                    cell_temperature=np.array([], dtype=np.float32), location='',
                    serial_number='')
                put('/pack', 'sensor_msgs/msg/BatteryState', t, pack)
    return dst


def test_validate_reads_a_real_tool_bag_through_a_map_file(references, reference_report,
                                                           tmp_path, capsys):
    bag = real_tool_bag(references[0], str(tmp_path / 'tool_bag'))
    mapping = tmp_path / 'map.yaml'
    mapping.write_text('topics:\n  ram: /arm\n  battery_voltage: /pack\n  motor_current: /pack\n'
                       'joints:\n  ram: ram_joint\n'
                       'units:\n  ram: mm\n  cylinder_pressure: bar_gauge\n')
    # without the joint: an error naming the joints, not joint 0 read silently
    rc, _, err = run(capsys, bag, '--map-file', mapping, '--joint', 'ram=ram', '--quiet')
    assert rc == 2 and "no joint 'ram'" in err and 'clamp, ram_joint' in err
    rc, _, err = run(capsys, bag, '--map-file', mapping, '--report', tmp_path / 'tool',
                     '--quiet')
    got, _ = metrics(str(tmp_path / 'tool') + '.json')
    want, _ = metrics(str(reference_report[1]) + '.json')
    assert rc == 0, (err, {k: (v['max_pct'], want.get(k, {}).get('max_pct'))
                           for k, v in got.items()})
    for name in ('ram_position', 'cylinder_pressure', 'motor_current'):
        # (BatteryState's current is a float32)
        assert got[name]['max_pct'] == pytest.approx(want[name]['max_pct'], rel=1e-3), name
    rc, _, err = run(capsys, bag, '--map-file', mapping, '--unit', 'ram=furlong', '--quiet')
    assert rc == 2 and 'expected one of m, mm' in err
