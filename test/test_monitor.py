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
The condition monitor (crimp_twin/monitor, cli/monitor.py) on synthetic fleets.

The fleets come from scripts/make_reference_bag.py (the full model through the emulated
instruments), built once per session and kept in memory as the Recordings the bag reader
would return (``recording``; one test checks that a bag gives the same crimp).  The
60-crimp drift scenario runs here up to 8 crimps past its 1.5x crossing (crimps 0-23 of
60); ``make bench`` (bench/monitor_bench.py) runs it whole, from bags.
"""

import csv
import dataclasses
import json
import math
import os
import re

from crimp_twin.cli import monitor as cli
from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR, load_tool
from crimp_twin.monitor import crimps as cr
from crimp_twin.monitor import service
from crimp_twin.monitor.core import Monitor
from helpers import script_module
import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
LEAK = 'pump.leakage_conductance_per_circumference_m2_per_pa_s'
N = 60
RTOL = 3e-3   # the fleets' true tool: looser than the reference bags, same physics
DRIFT = ((LEAK, ('linear', 1.0, 3.0)),)


@pytest.fixture(scope='session')
def fleet():
    return script_module('make_reference_bag')


@pytest.fixture(scope='session')
def tool():
    return load_tool()


@pytest.fixture(scope='session')
def monitor(tool):
    return Monitor(tool, CONNECTOR)


def _crimps(fleet, tool, n, drifts=(), indices=None, **kw):
    out = []
    for c in fleet.fleet_crimps(n, drifts, rtol=RTOL, indices=indices, **kw):
        rec = fleet.recording(c['res'], c['tool'], c['meas'],
                              epoch_s=fleet.EPOCH_S + 15.0 * c['index'],
                              path='crimp_%03d' % c['index'])
        (crimp,) = cr.crimps_of(rec, tool.fluid.atmospheric_pressure_pa)
        out.append((c, crimp))
    return out


@pytest.fixture(scope='session')
def unchanged(fleet, tool):
    return _crimps(fleet, tool, N)   # one solve, 60 noise draws


@pytest.fixture(scope='session')
def drifting(fleet, tool):
    return _crimps(fleet, tool, N, DRIFT, indices=range(24))


def _run(monitor, crimps):
    monitor.reset_baseline()
    return [monitor.process(c) for _, c in crimps]


def test_an_unchanged_tool_raises_no_alarm_in_60_crimps(monitor, unchanged):
    records = _run(monitor, unchanged)
    assert len(records) == N
    assert all(r.verdict == 'pass' for r in records)
    assert not any(r.alarms for r in records)
    assert all(r.used and not r.outlier for r in records)
    for p in records[-1].parameters:  # the estimate stays at the baseline, interval covers 1
        assert p.ci95[0] < 1.0 < p.ci95[1]
        assert p.multiplier == pytest.approx(1.0, abs=0.05)
        assert not math.isfinite(p.crimps_left)   # no credible drift


def test_rising_leakage_is_flagged_within_8_crimps_of_crossing_1_5x(monitor, drifting):
    records = _run(monitor, drifting)
    truth = [c['multipliers'][LEAK] for c, _ in drifting]
    crossing = next(k for k, m in enumerate(truth) if m >= 1.5)
    leak = [r.parameters[0] for r in records]
    first = leak[-1].first_credible_crimp      # 1-based crimp count
    assert first is not None, 'no alarm by crimp %d' % len(records)
    assert first - 1 <= crossing + 8
    # not while the tool was still credibly healthy
    assert truth[first - 1] > 1.4
    assert records[first - 1].new_alarms == ['leakage']
    assert all(r.alarms == ['leakage'] for r in records[first - 1:])   # held, and only it
    # the estimate follows the truth, and the resistance is left alone
    for r, m in zip(records[5:], truth[5:]):
        assert r.parameters[0].multiplier == pytest.approx(m, rel=0.06)
        assert r.parameters[1].multiplier == pytest.approx(1.0, abs=0.02)
    # a credible drift: crimps left before the cutoff is unreachable (about 16x leakage)
    left = leak[-1].crimps_left
    assert math.isfinite(left) and left > 10


def test_one_odd_crimp_cannot_raise_an_alarm(monitor, unchanged, fleet, tool):
    odd = _crimps(fleet, tool, N, ((LEAK, ('step', 0, 2.5, 2.5)),), indices=[30])
    crimps = unchanged[:30] + odd + unchanged[31:40]
    records = _run(monitor, crimps)
    assert records[30].outlier and not records[30].used
    assert not any(r.alarms for r in records)


def test_a_step_in_the_leakage_is_taken_after_the_gate_run(monitor, unchanged, fleet, tool):
    stepped = _crimps(fleet, tool, N, ((LEAK, ('step', 0, 2.5, 2.5)),), indices=[40])
    crimps = unchanged[:10] + stepped * 4
    records = _run(monitor, crimps)
    assert [r.outlier for r in records[10:13]] == [True, True, True]
    assert records[12].restarted and records[12].used
    assert records[-1].parameters[0].multiplier == pytest.approx(2.5, rel=0.06)
    assert records[-1].alarms == ['leakage']
    monitor.reset_baseline()   # the service: cleared
    assert monitor.parameter_states()[0].status == 'cleared'
    after = monitor.process(unchanged[0][1])
    assert after.alarms == [] and after.crimp == 1


def test_the_bag_and_the_in_memory_recording_give_the_same_crimp(
        fleet, tool, monitor, tmp_path, unchanged):
    from crimp_twin.bag.reader import read_bag
    c = next(fleet.fleet_crimps(N, rtol=RTOL, indices=[0]))
    path = fleet.write_reference(c['res'], c['tool'], c['meas'], str(tmp_path / 'b'), 'mcap')
    rec = read_bag(path, required=['trigger', 'battery_voltage'])
    (from_bag,) = cr.crimps_of(rec, tool.fluid.atmospheric_pressure_pa)
    in_memory = unchanged[0][1]
    a = cr.judge(from_bag, monitor.reference.expectation)
    b = cr.judge(in_memory, monitor.reference.expectation)
    assert a.verdict == b.verdict == 'pass'
    assert a.features == b.features
    assert a.cutoff_s == b.cutoff_s and a.voltage_v == b.voltage_v


@pytest.mark.parametrize('missing, words', [
    ('battery_voltage', 'topic /battery_voltage: no samples (the monitor replays each crimp '
                        'at the recorded battery voltage, or at a constant one given with '
                        '--voltage V)'),
    ('trigger', 'topic /trigger: no samples (the monitor finds each crimp by its trigger '
                'press)'),
])
def test_a_missing_series_is_named_not_a_bare_key(fleet, tool, missing, words):
    from crimp_twin.bag.errors import BagError
    c = next(fleet.fleet_crimps(N, rtol=RTOL, indices=[0]))
    rec = fleet.recording(c['res'], c['tool'], c['meas'], epoch_s=fleet.EPOCH_S, path='live')
    del rec.series[missing]  # (what the live monitor had before any voltage arrived)
    with pytest.raises(BagError, match='^live: ' + re.escape(words) + '$'):
        cr.crimps_of(rec, tool.fluid.atmospheric_pressure_pa)
    if missing == 'battery_voltage':  # a constant voltage needs none
        (crimp,) = cr.crimps_of(rec, tool.fluid.atmospheric_pressure_pa, voltage_v=18.0)
        assert crimp.constant_voltage_v == 18.0


@pytest.fixture(scope='session')
def released_bag(fleet, tmp_path_factory):
    out = str(tmp_path_factory.mktemp('released'))
    (path,) = fleet.write_fleet(out, N, rtol=RTOL, indices=[7], released={7: 4.0})
    return path


def test_a_released_trigger_is_a_fail_with_that_reason(released_bag, tmp_path, capsys):
    out = tmp_path / 'out'
    assert cli.main([released_bag, '--out', str(out)]) == 0
    with open(out / 'monitor.csv') as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 1
    assert rows[0]['verdict'] == 'fail'
    assert rows[0]['reason'] == cr.RELEASED
    assert rows[0]['used'] == '0'          # a failed crimp does not move the wear state
    doc = json.loads((out / 'monitor.json').read_text())
    assert doc['failed'] == {cr.RELEASED: 1}
    assert 'released 4.00 s after the press' in doc['records'][0]['detail']
    assert (out / 'trend.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert 'fail: trigger released early' in capsys.readouterr().out
    assert not [n for n in os.listdir(out) if n.endswith('.part')]


def test_verdicts_of_the_failure_modes(monitor):
    exp = monitor.reference.expectation
    t = np.arange(0.0, 20.0, 0.005)
    held = (t, t >= 0.0)
    # stall: the pressure stands at 400 bar for the last seconds, trigger held
    p = np.minimum(t * 80e5, 400e5)
    j = cr.judge(cr.Crimp(1, 'x', held, (t, p), constant_voltage_v=18.0), exp)
    assert (j.verdict, j.reason) == ('fail', cr.STALL)
    # still rising when the recording ends: the cutoff never reached
    p = t * 20e5
    j = cr.judge(cr.Crimp(1, 'x', held, (t, p), constant_voltage_v=18.0), exp)
    assert (j.verdict, j.reason) == ('fail', cr.NO_CUTOFF)
    # released before the cutoff, and the pressure reached only after the release
    rel = (t, (t >= 0.0) & (t < 5.0))
    j = cr.judge(cr.Crimp(1, 'x', rel, (t, t * 60e5), constant_voltage_v=18.0), exp)
    assert (j.verdict, j.reason) == ('fail', cr.RELEASED)
    assert j.release_s == pytest.approx(5.0)


def test_ram_window_and_band_on_the_twins_own_curve(monitor):
    exp = monitor.reference.expectation
    # the curve, and the pressure held at the set point after it
    x = np.concatenate([exp.curve_x_m, np.full(5, exp.curve_x_m[-1])])
    p = np.concatenate([exp.curve_p_pa, np.full(5, exp.cutoff_pa)])
    t = np.linspace(0.0, 10.0, x.size)
    held = (t, np.ones(t.size, dtype=bool))
    good = cr.judge(cr.Crimp(1, 'x', held, (t, p), ram=(t, x), constant_voltage_v=18.0), exp)
    assert good.verdict == 'pass' and good.band_rms_fraction < 1e-6
    short = cr.judge(cr.Crimp(1, 'x', held, (t, p), ram=(t, x - 3e-3),
                              constant_voltage_v=18.0), exp)
    assert short.reason == cr.RAM_WINDOW
    # the same travel and cutoff, but the pressure 12 % of the set point low mid-crimp
    bent = p - np.where((t > 4.0) & (t < 7.0), 0.12 * exp.cutoff_pa, 0.0)
    bad = cr.judge(cr.Crimp(1, 'x', held, (t, bent), ram=(t, x), constant_voltage_v=18.0), exp)
    assert bad.reason == cr.BAND


def test_the_stroke_counter_counts_pulses():
    t = np.arange(0.0, 8.0, 0.005)
    f = 28.7
    current = 0.5 + 40.0 * np.maximum(np.sin(2 * np.pi * f * t), 0.0) ** 2
    rate, n = cr.stroke_rate(t, current, 1.0, 7.0)
    assert rate == pytest.approx(f, rel=2e-3)
    assert n == pytest.approx(6.0 * f, abs=1.5)
    assert math.isnan(cr.stroke_rate(t, np.full(t.size, 0.7), 1.0, 7.0)[0])


def test_a_baseline_file_moves_the_reference(tool, tmp_path, drifting, fleet):
    # serviced at 2x leakage: the same crimps, from 1.5x to 1.78x, are healthy against it
    from crimp_twin.config import read_yaml
    import yaml
    doc = read_yaml(os.path.join(os.path.dirname(HERE), 'config', 'm18_force_logic_12t.yaml'))
    doc['pump'][LEAK.split('.')[1]]['value'] *= 1.6
    path = tmp_path / 'serviced.yaml'
    path.write_text(yaml.safe_dump(doc))
    mon = service.build_monitor(_args(baseline=str(path)))
    records = [mon.process(c) for _, c in drifting[15:]]
    assert not any(r.alarms for r in records)
    assert records[0].parameters[0].status == 'ok'
    assert records[-1].parameters[0].multiplier == pytest.approx(
        drifting[-1][0]['multipliers'][LEAK] / 1.6, rel=0.06)
    assert mon.baseline_label == str(path)


def test_the_service_reset_reads_the_baseline_again(tool, tmp_path, fleet):
    """~/reset_baseline (monitor.service.service_reset): a serviced file, a bad one, no reload."""
    from crimp_twin.config import read_yaml
    import yaml
    doc = read_yaml(os.path.join(os.path.dirname(HERE), 'config', 'm18_force_logic_12t.yaml'))
    doc['pump'][LEAK.split('.')[1]]['value'] *= 1.6
    serviced = tmp_path / 'serviced.yaml'
    serviced.write_text(yaml.safe_dump(doc))
    (crimp,) = [c for _, c in _crimps(fleet, tool, N, indices=[0])]
    mon = service.build_monitor(_args())
    mon.process(crimp)
    assert [p.status for p in mon.records[-1].parameters] == ['ok', 'ok']

    def reload(path):
        return service.build_monitor(_args(), baseline=path)

    kept, ok, message = service.service_reset(mon, reload, str(tmp_path / 'missing.yaml'))
    assert kept is mon and not ok and len(mon.records) == 1
    assert 'missing.yaml' in message and 'kept' in message and '\n' not in message
    new, ok, message = service.service_reset(mon, reload, str(serviced))
    assert ok and new is not mon and new.baseline_label == str(serviced) in message
    assert new.records == [] and [p.status for p in new.parameter_states()] == \
        ['cleared', 'cleared']
    assert new.baselines[0] == pytest.approx(1.6 * mon.baselines[0], rel=1e-12)
    assert new.reference.cutoff_s > mon.reference.cutoff_s   # more leakage: a slower press
    after = new.process(crimp)   # the packaged tool's crimp against the serviced baseline
    assert after.crimp == 1 and after.verdict == 'pass'
    assert after.features['press_s'] < new.reference.features['press_s']
    back, ok, message = service.service_reset(new, reload, '')   # '': the packaged file
    assert ok and back.baseline_label == 'packaged M18 parameters'
    assert back.baselines == mon.baselines
    same, ok, message = service.service_reset(new)   # no reload: its own baseline, cleared
    assert same is new and ok and new.records == [] and str(serviced) in message


def _args(**kw):
    import argparse
    parser = argparse.ArgumentParser()
    cli.add_monitor_arguments(parser)
    ns = parser.parse_args([])
    for k, v in kw.items():
        setattr(ns, k, v)
    return ns


@pytest.mark.parametrize('argv, message', [
    (['nowhere', '--out', 'o'], 'nowhere: no such bag or folder'),
    (['BAG', '--out', 'o', '--band', 'seal=2'], '--band seal=2: unknown parameter'),
    (['BAG', '--out', 'o', '--wear-sigma', 'leakage=-1'], 'expected a number > 0'),
    (['BAG', '--out', 'o', '--connector', 'nope'], "unknown connector 'nope'"),
    (['BAG', '--out', 'o', '--pack', 'nosuch.yaml'], '--pack nosuch.yaml: '),
])
def test_user_errors_are_one_line_and_exit_2(argv, message, released_bag, tmp_path, capsys):
    argv = [released_bag if a == 'BAG' else str(tmp_path / a) if a == 'o' else a
            for a in argv]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_out_must_be_a_folder(released_bag, tmp_path, capsys):
    target = tmp_path / 'file'
    target.write_text('x')
    assert cli.main([released_bag, '--out', str(target)]) == 2
    assert 'exists and is not a folder' in capsys.readouterr().err


def test_parameters_are_tracked_as_multipliers(tool):
    from crimp_twin.monitor.estimator import with_multipliers, WEAR
    keys = [p.key for p in WEAR]
    changed = with_multipliers(tool, keys, [2.0, 0.5])
    assert changed.pump.leakage_conductance_per_circumference_m2_per_pa_s == \
        2.0 * tool.pump.leakage_conductance_per_circumference_m2_per_pa_s
    assert changed.motor.resistance_ohm == 0.5 * tool.motor.resistance_ohm
    assert dataclasses.replace(changed.pump) == changed.pump


PROBE = """
import sys

class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('rclpy', 'std_msgs', 'sensor_msgs', 'diagnostic_msgs'):
            raise ImportError('blocked: ' + name)
        return None

sys.meta_path.insert(0, Block())
import numpy as np
from crimp_twin.monitor import core, crimps, estimator, report
t = np.arange(0.0, 5.0, 0.01)
exp = crimps.Expectation(cutoff_pa=690e5, ram_at_cutoff_m=0.036, curve_x_m=np.array([0.0, 0.04]),
                         curve_p_pa=np.array([0.0, 700e5]))
j = crimps.judge(crimps.Crimp(1, 'x', (t, (t >= 0) & (t < 2)), (t, t * 10e5),
                              constant_voltage_v=18.0), exp)
assert j.reason == crimps.RELEASED, j
f = estimator.TrendFilter(estimator.WEAR)
f.predict()
print('ok', sorted(m for m in sys.modules if m.split('.')[0] == 'rclpy'))
"""


def test_the_monitor_core_runs_without_ros():
    import subprocess
    import sys
    env = dict(os.environ, PYTHONPATH=os.path.dirname(HERE))
    out = subprocess.run([sys.executable, '-c', PROBE], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == 'ok []'


def test_pack_reads_the_voltage_as_terminal_and_leaves_the_share_out(tool):
    from crimp_twin.config import load_pack
    share = load_pack('xc5.0').lumped_share_ohm()
    mon = service.build_monitor(_args(pack='xc5.0'))
    assert mon.terminal and mon.pack_share_ohm == pytest.approx(share)
    assert mon.tool.motor.resistance_ohm == tool.motor.resistance_ohm   # the fit, whole
    assert mon.summary()['terminal_voltage'] is True


@pytest.mark.parametrize('argv, offline', [
    (['--out', 'DIR'], False),   # the live node writing into DIR (it was taken for a bag)
    (['--out=DIR', '--baseline', 'serviced.yaml', '--band', 'leakage=2'], False),
    (['--map', 'trigger=/t', '--voltage', '18'], False),
    ([], False),
    (['BAG', '--out', 'DIR'], True),
    (['--out', 'DIR', 'BAG'], True),
    (['--out', 'DIR', '--voltage', 'abc'], True),   # unparsable: the offline verb says why
])
def test_option_values_are_not_bags(argv, offline):
    """``monitor --out DIR`` runs the live node; bags, however placed, the offline verb."""
    assert cli.names_bags(argv) == offline
