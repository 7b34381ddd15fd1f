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
The monitor's diagnosis (crimp_twin/monitor/diagnosis.py) and the labelled fault fleet.

Fleets from scripts/fault_fleet.py (the fleet writer's full model through the emulated
instruments).  The small fleet reproduces its tools' rows of docs/fault_fleet.json; the sensor's
curves meet their analytic limits; the not-separable logic on hand-made curves; the
issue's done-when cases (air drift, voltage, connector, warm motor, stuck sensor) run
whole (24 crimps each, about half a minute).
"""

import argparse
import csv
import json
import math
import re

from helpers import script_module
import numpy as np
import pytest


@pytest.fixture(scope='module')
def ff():
    return script_module('fault_fleet')


@pytest.fixture(scope='module')
def fleet(ff):
    return ff.Fleet()


@pytest.fixture(scope='module')
def followers(ff, fleet):
    return ff.Followers(fleet)


@pytest.fixture(scope='module')
def monitor(followers):
    return followers.get(False)


def _index(dg, name):
    return dg.FEATURES.index(name)


def test_the_sensor_curves_are_their_analytic_limits(monitor):
    """A reading p + o reads offset o, gain 1, zero o; a reading s p reads gain s, offset 0."""
    from crimp_twin.monitor import diagnosis as dg
    d = monitor.diagnoser
    off = d.curve('sensor_offset', [10.0, 30.0])
    for row, o in zip(off, (10.0, 30.0)):
        assert row[_index(dg, 'offset_bar')] == pytest.approx(o, abs=1e-6)
        assert row[_index(dg, 'gain')] == pytest.approx(0.0, abs=1e-9)
        assert row[_index(dg, 'zero_bar')] == pytest.approx(o, abs=1e-3)
    sc = d.curve('sensor_scale', [1.04, 1.08])
    for row, s in zip(sc, (1.04, 1.08)):
        assert row[_index(dg, 'gain')] == pytest.approx(s - 1.0, abs=1e-9)
        assert row[_index(dg, 'offset_bar')] == pytest.approx(0.0, abs=1e-6)
    # the twin's own reading against its own curve
    assert d.f0[_index(dg, 'gain')] == pytest.approx(1.0, abs=1e-12)
    assert d.f0[_index(dg, 'offset_bar')] == pytest.approx(0.0, abs=1e-9)
    # a sensor reading high by o cuts the crimp off at (p_cut - o): the ram stops earlier
    assert off[0][_index(dg, 'x_cut_mm')] < 0.0


def _hand_made(dg, same):
    """Return a Diagnoser on hand-made curves: leakage, check valve (equal if ``same``)."""
    d = dg.Diagnoser.__new__(dg.Diagnoser)
    n = len(dg.FEATURES)
    a = np.zeros(n)
    a[:4] = [1.0, 2.0, 3.0, -1.0]
    b = a.copy() if same else np.array([3.0, -1.0, 0.5, 2.0] + [0.0] * (n - 4))
    c = np.zeros(n)
    c[0], c[_index(dg, 'offset_bar')] = 5.0, -8.0
    d.causes = tuple(dg.BY_KEY[k] for k in ('leakage', 'check_valve', 'connector'))
    grid = {'leakage': (1.0, 2.0), 'check_valve': (0.0, 0.004), 'connector': (0.0, 0.5)}
    cols = {'leakage': a, 'check_valve': b / 0.004, 'connector': c / 0.5}
    d.curves = {k: (np.array(grid[k]),
                    np.vstack([np.zeros(n), cols[k] * (grid[k][1] - grid[k][0])]))
                for k in grid}
    d.columns = cols
    d.f0 = np.zeros(n)
    d.noise, d.systematic = np.full(n, 0.05), np.full(n, 0.01)
    d.used = np.ones(n, dtype=bool)
    d.scale = np.hypot(d.noise, d.systematic)
    d.window, d.connector, d.count = 5, 'test', 0
    d.residuals = [a * 1.0] * 5       # leakage at 2x (one unit above healthy)
    return d


@pytest.mark.parametrize('same, named', [
    (True, ['leakage', 'check valve']),
    (False, ['leakage']),
])
def test_causes_with_one_signature_are_named_together(same, named):
    from crimp_twin.monitor import diagnosis as dg
    d = _hand_made(dg, same)
    out = d._decide({})
    assert out.status == 'alarm'
    assert out.causes == named
    if same:
        assert 'not separable' in out.message
        cos = d.identifiability()[('leakage', 'check_valve')]
        assert cos == pytest.approx(1.0, abs=1e-12)
    lk = next(e for e in out.estimates if e.key == 'leakage')
    assert lk.ci95[0] <= 2.0 <= lk.ci95[1]
    assert lk.value == pytest.approx(2.0, abs=0.01)


def test_a_healthy_window_names_nothing():
    from crimp_twin.monitor import diagnosis as dg
    d = _hand_made(dg, False)
    d.residuals = [np.zeros(len(dg.FEATURES))] * 5
    out = d._decide({})
    assert out.status == 'ok' and out.causes == []


def _diagnosis(dg, status, causes=()):
    return dg.Diagnosis(status, status, list(causes), [], None, math.nan, 5, {})


def test_the_alarms_are_the_diagnosis_s_and_the_wear_filter_s_apart():
    """Record.alarms with a Diagnoser: its causes; unexplained; a crimp unused keeps them."""
    from crimp_twin.monitor import core, diagnosis as dg
    m = core.Monitor.__new__(core.Monitor)
    m.records = []
    assert m.diagnosed_alarms(_diagnosis(dg, 'ok')) == []
    named = m.diagnosed_alarms(_diagnosis(dg, 'alarm', ['leakage', 'air']))
    assert named == ['leakage', 'air']
    m.records = [argparse.Namespace(alarms=named)]
    assert m.diagnosed_alarms(_diagnosis(dg, 'unused')) == ['leakage', 'air']
    assert m.diagnosed_alarms(_diagnosis(dg, 'notice')) == []
    assert m.diagnosed_alarms(_diagnosis(dg, 'alarm')) == [core.UNEXPLAINED]


def test_the_clopper_pearson_bound_is_the_exact_one(ff):
    # no event in n: the bound solves (1 - p)^n = 0.05
    assert ff.clopper_pearson_upper(0, 240) == pytest.approx(1 - 0.05 ** (1 / 240), rel=1e-9)
    assert ff.clopper_pearson_upper(0, 240) < 3.0 / 240     # below the rule of three
    # one in ten: I_p(2, 9) = 0.95
    from scipy.special import betainc
    assert betainc(2, 9, ff.clopper_pearson_upper(1, 10)) == pytest.approx(0.95, rel=1e-9)


NUMBER = re.compile(r'[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?')


def test_the_small_fleet_reproduces_its_rows_of_the_doc(ff, fleet, followers):
    doc = json.loads(open(ff.JSON, encoding='utf-8').read())
    full = {(r['spec'], r['seed']): r for r in doc['faults']}
    rows = ff.confusion(fleet, followers, ff.SMALL_FAULTS, 1)
    assert len(rows) == 2
    for r in rows:
        old = full[(r['spec'], r['seed'])]
        for key in ('named_last', 'delay', 'delay_right', 'status_last'):
            assert r[key] == old[key], key
        # the message's words, and its numbers to their printed precision
        assert NUMBER.sub('#', r['message_last']) == NUMBER.sub('#', old['message_last'])
        new = [float(x) for x in NUMBER.findall(r['message_last'])]
        assert new == pytest.approx([float(x) for x in NUMBER.findall(old['message_last'])],
                                    rel=0.02, abs=0.02)
    # the leakage is named, alone and within its interval of the truth
    lk = rows[0]
    assert lk['named_last'] == ['leakage']
    health = ff.healthy(fleet, followers, 1, 8)
    assert health[0]['in_alarm'] == 0


def test_the_doc_block_is_the_scripts(ff):
    doc = json.loads(open(ff.JSON, encoding='utf-8').read())
    text = open(ff.DOC, encoding='utf-8').read()
    a = text.index(ff.BEGIN) + len(ff.BEGIN)
    block = text[a:text.index(ff.END, a)].strip('\n').splitlines()
    assert block == ff.lines(doc)
    # the healthy tools: at least 6 x 40 crimps, the bound from the counts
    k = sum(r['in_alarm'] for r in doc['healthy'])
    n = sum(r['crimps'] for r in doc['healthy'])
    assert n >= 240 and len(doc['healthy']) >= 6
    assert ff.clopper_pearson_upper(k, n) >= k / n


def test_a_stuck_sensor_is_named(ff, fleet, monitor):
    crimps = ff.fault_tool_crimps(fleet, 'sensor:stuck:0', False, 424242, 1, 1)
    recs = ff.follow(monitor, crimps)
    assert recs[0].diagnosis.status != 'alarm'
    d = recs[1].diagnosis
    assert d.status == 'alarm' and d.causes == ['pressure sensor']
    assert 'stuck at 0.0 bar' in d.message
    assert recs[1].verdict == 'fail'


def _healthy_crimps(ff, fleet, solved, n, seed, temps=None):
    return [(fleet.crimp(solved, seed + k, k, temps), []) for k in range(n)]


def _coverage(recs, truth):
    hit = tot = 0
    for r in recs:
        for e in r.diagnosis.estimates:
            if e.key != 'connector':
                tot += 1
                hit += e.ci95[0] <= truth(e.key) <= e.ci95[1]
    return hit / tot


def test_a_different_connector_is_recognised_not_read_as_wear(ff, fleet, monitor):
    import dataclasses
    tool = fleet.tool
    ld = tool.connectors[ff.CONNECTOR]
    moved = dataclasses.replace(tool, connectors=dict(tool.connectors, **{
        ff.CONNECTOR: dataclasses.replace(ld, contact_position_m=ld.contact_position_m
                                          + 0.8e-3)}))
    solved = fleet.solve(tool=moved, key='test connector +0.8 mm')
    recs = ff.follow(monitor, _healthy_crimps(ff, fleet, solved, 6, 515151))
    assert not any(r.diagnosis.status == 'alarm' for r in recs)
    last = recs[-1].diagnosis
    assert last.status == 'notice' and 'different connector' in last.message
    lo, hi = last.connector_mm[1:]
    assert lo <= 0.8 <= hi
    # the wear filter does not take a crimp the diagnosis reads as another connector
    assert not recs[-1].used and 'different connector' in recs[-1].detail
    assert all(r.used == (not r.diagnosis.connector_differs) for r in recs)
    assert _coverage(recs, monitor.diagnoser.healthy_value) >= 0.9


def test_an_air_drift_is_never_leakage_alone(ff, fleet, followers):
    out = ff.confounders(fleet, followers)
    air = out['air_1_to_3_pct']
    assert air['leakage_alone'] == 0
    assert 'air' in air['named']
    # the monitor's alarms are the diagnosis's: air, never the wear filter's leakage,
    # which alarms on its own (kept as wear_alarms)
    assert air['monitor_alarms'] == ['air'] and air['monitor_alarm_crimps'] > 0
    assert air['wear_filter_alarm_crimps'] > 0
    for name in ('voltage_16_to_20_v', 'connector_0_8_mm', 'warm_motor'):
        c = out[name]
        assert c['alarm_crimps'] == 0, (name, c)
        assert c['monitor_alarm_crimps'] == 0 and c['monitor_alarms'] == [], (name, c)
        assert c['coverage'] >= 0.9, (name, c)
    assert out['sensor_stuck']['named'][-1] == ['pressure sensor']
    assert math.isfinite(out['connector_0_8_mm']['connector_last'][0])


def test_monitor_diagnose_names_the_part_from_bags(ff, tmp_path, capsys):
    """The offline monitor on a fleet writer's bags (a seal blowing by 3x): leakage named."""
    from crimp_twin.cli import monitor as cli
    from crimp_twin.model.faults import parse
    bags = str(tmp_path / 'fleet')
    ff.fleet.write_fleet(bags, 6, rtol=ff.RTOL, faults=(parse('piston_seal:blowby:3'),),
                         seed=ff.SEED_EVAL + 12_000_000)
    out = tmp_path / 'out'
    rc = cli.main([bags, '--out', str(out), '--diagnose'])
    with open(out / 'monitor.csv') as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 6
    assert rows[-1]['diagnosis'].startswith('leakage: ')
    doc = json.loads((out / 'monitor.json').read_text())
    assert rc == (1 if doc['state'] == 'alarm' else 0)    # the wear filter's alarm
    last = doc['records'][-1]['diagnosis']
    assert last['status'] == 'alarm' and last['causes'] == ['leakage']
    lk = next(e for e in last['estimates'] if e['key'] == 'leakage')
    assert lk['ci95'][0] <= 3.0 <= lk['ci95'][1]
    assert 'DIAGNOSIS leakage: ' in capsys.readouterr().out
