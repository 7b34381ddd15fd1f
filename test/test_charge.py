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

"""A whole charge: the division's count for an ideal pack, rests, outputs, bad input."""

import copy
import csv
import json
import math

from crimp_twin import charge as ch
from crimp_twin.cli import charge as charge_cli
from crimp_twin.config import config_dir, load_pack, load_tool, PACK_FILES, read_yaml
from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR
from crimp_twin.model import pack as pk
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.params import pack as pack_params, ParamError
from crimp_twin.model.reduced import run_crimp_reduced
from crimp_twin.model.states import PS
import numpy as np
import pytest
from scipy.integrate import trapezoid
import yaml

CELL_V = 3.6     # the ideal cell: flat within 1 mV at 3.6 V, 18.0 V for five


def ideal_pack_doc(capacity_ah):
    """Return a pack of (nearly) no resistance and a flat OCV: an ideal 18 V source."""
    d = copy.deepcopy(read_yaml('%s/%s' % (config_dir(), PACK_FILES['cp2.0'])))
    c, p = d['cell'], d['pack']
    n = len(c['soc_grid']['value'])
    c['capacity_ah'] = dict(c['capacity_ah'], value=capacity_ah)
    c['ocv_v']['value'] = [CELL_V + 1e-3 * j / (n - 1) for j in range(n)]
    c['r0_ohm']['value'] = [1e-7] * n
    c['r1_ohm'] = dict(c['r1_ohm'], value=1e-7)
    c['discharge_cutoff_v'] = dict(c['discharge_cutoff_v'], value=2.5)
    p['contact_resistance_ohm'] = dict(p['contact_resistance_ohm'], value=0.0)
    p['drive_draw_a'] = dict(p['drive_draw_a'], value=0.0)
    return d


def ideal_pack(tmp_path, capacity_ah, soc=1.0):
    path = tmp_path / 'ideal.yaml'
    path.write_text(yaml.safe_dump(ideal_pack_doc(capacity_ah)))
    return load_pack(str(path), soc=soc)


def condition(battery, model, **kw):
    kw.setdefault('cadence', ch.Cadence(rest_s=5.0, idle_draw_a=0.0))
    return ch.Condition(name='test', tool=load_tool(), battery=battery,
                        thermal=ch.load_thermal(), model=model, **kw)


@pytest.mark.parametrize('model, q_ah', [('reduced', 0.25), ('full', 0.25), ('reduced', 2.0)])
def test_ideal_pack_gives_the_division_count(tmp_path, model, q_ah):
    """
    No pack resistance, a flat 18 V, winding and oil at the calibration: the division.

    The reference is the crimp of the ideal source of the other path (run_crimp with the
    physical current, or the reduced model's own crimp, at 18 V), and the pack's energy
    5 x 3.6 V x Q; the charge must count floor(pack / crimp) within one crimp.
    """
    # 0.25 A h: about six crimps, short enough for the full model in the suite; 2.0 A h:
    # the CP2.0's capacity, about fifty
    battery = ideal_pack(tmp_path, q_ah)
    res = ch.run_charge(condition(battery, model, hold_temperatures=True))
    tool = load_tool()
    if model == 'full':
        one, _ = run_crimp(tool, CONNECTOR, voltage_v=5 * CELL_V, current='physical')
    else:
        one = run_crimp_reduced(tool, CONNECTOR, voltage_v=5 * CELL_V)
    division = 5 * (CELL_V + 5e-4) * q_ah * 3600.0 / one.energy_j
    assert 4 < division * 0.25 / q_ah < 10
    count = res['totals']['crimps_per_charge']
    assert abs(count - math.floor(division)) <= 1, (count, division)
    last = res['rows'][-1]
    assert not last['completed'] and 'empty' in last['reason']
    assert all(r['completed'] for r in res['rows'][:-1])
    # no resistance: the cells' energy is the tool's, and the pack does not warm
    first = res['rows'][0]
    assert first['energy_cells_j'] == pytest.approx(first['energy_tool_j'], rel=1e-4)
    assert first['pack_heat_j'] < 1e-3 * first['energy_cells_j']


def test_full_and_reduced_charges_agree_within_one_crimp():
    """A charge from 20 % with the real CP2.0 pack, to its cutoff, with heat."""
    counts = {}
    for model in ('reduced', 'full'):
        battery = load_pack('cp2.0', soc=0.2)
        res = ch.run_charge(condition(battery, model))
        counts[model] = res['totals']['crimps_per_charge']
        rows = res['rows']
        assert not rows[-1]['completed'] and rows[-1]['reason']
        # the pack sags, so the crimps slow and the winding warms over the charge
        assert rows[-2]['crimp_time_s'] > rows[0]['crimp_time_s']
        assert rows[-2]['min_terminal_v'] < rows[0]['min_terminal_v']
        assert rows[-1]['winding_c'] > rows[0]['winding_c'] > 25.0
        t = res['totals']
        # the books: what the cells gave up (sum OCV q) is the OCV integral between
        # the start's and the end's charge
        assert (t['energy_used_j'] + t['energy_left_j']
                == pytest.approx(t['energy_at_start_j'], rel=2e-3))
    assert counts['reduced'] > 3
    assert abs(counts['full'] - counts['reduced']) <= 1, counts


def test_a_rest_is_the_exact_relaxation_of_the_pack():
    """One sample of a whole rest equals a thousand 1 ms-like samples of it."""
    battery = load_pack('cp2.0', soc=0.6)
    prm = pack_params(load_tool(), CONNECTOR)
    battery.pack_into(prm)
    pst = battery.initial_state(prm)
    pst[PS.V1:PS.V1 + 5] = 0.05      # as after a crimp
    one, many = pst.copy(), pst.copy()
    rest, idle = 30.0, 0.02
    ch._move_pack(one, prm, rest, idle * rest, idle * idle * rest, idle)
    dt = rest / 1000
    for _ in range(1000):
        ch._move_pack(many, prm, dt, idle * dt, idle * idle * dt, idle)
    assert np.allclose(one[PS.V1:PS.V1 + 5], many[PS.V1:PS.V1 + 5], rtol=1e-6, atol=1e-9)
    assert np.allclose(one[PS.SOC:PS.SOC + 5], many[PS.SOC:PS.SOC + 5], atol=1e-12)
    # the RC pairs relax by exp(-rest / tau): the analytic limit with the small idle
    v_inf = battery.cell.r1_at(25.0) * idle
    want = v_inf + (0.05 - v_inf) * math.exp(-rest / battery.cell.tau1_s)
    assert one[PS.V1] == pytest.approx(want, rel=1e-9)


def test_interrupt_keeps_the_crimps_done_marked_incomplete():
    battery = load_pack('cp2.0', soc=0.5)
    seen = []

    def progress(row):
        seen.append(row['crimp'])
        if len(seen) == 2:
            raise KeyboardInterrupt
    res = ch.run_charge(condition(battery, 'reduced'), progress=progress)
    t = res['totals']
    assert t['ended_by'] == 'interrupted' and not t['complete']
    assert [r['crimp'] for r in res['rows']] == [1, 2]


def test_cli_writes_json_csv_png_and_the_counts_agree(tmp_path, capsys):
    js, cs, png = tmp_path / 'c.json', tmp_path / 'c.csv', tmp_path / 'c.png'
    rc = charge_cli.main(['--model', 'reduced', '--soc', '0.15', '--rest', '10',
                          '--json', str(js), '--csv', str(cs), '--plot', str(png)])
    assert rc == 0
    data = json.loads(js.read_text())['charges'][0]
    rows = list(csv.DictReader(cs.open()))
    assert len(rows) == len(data['rows'])
    counted = sum(1 for r in rows if r['completed'] == 'True')
    assert counted == data['totals']['crimps_per_charge'] == len(rows) - 1
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    out = capsys.readouterr().out
    assert '%d crimps per charge' % counted in out
    assert 'cutoff' in data['condition']['cutoff_rule']


def test_cli_interrupt_writes_what_it_has(tmp_path, monkeypatch, capsys):
    calls = []
    real = ch._reduced_crimp

    def stop_on_third(*a):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*a)
    monkeypatch.setattr(ch, '_reduced_crimp', stop_on_third)
    js = tmp_path / 'c.json'
    assert charge_cli.main(['--model', 'reduced', '--soc', '0.5', '--json', str(js),
                            '--quiet']) == 130
    data = json.loads(js.read_text())['charges'][0]
    assert data['totals']['complete'] is False and len(data['rows']) == 2
    assert 'interrupted' in capsys.readouterr().err


@pytest.mark.parametrize('argv, match', [
    (['--rest', '1'], 'shorter than the retract'),
    (['--cadence', '1.5'], 'overlaps crimps'),
    (['--max-crimps', '5000'], 'max crimps: must be a whole number from 1 to 1000'),
    (['--max-hours', '100'], 'max hours: must be above 0 and at most 24'),
    (['--oil', '95'], 'oil temperature: 95.0 degC is outside the oil data'),
    (['--winding', '-40'], 'winding temperature: -40.0 degC is outside'),
    (['--cell-temperature', '70'], 'outside the cell data'),
    (['--soc', '1.5'], 'must be in [0, 1]'),
    (['--pack', 'nope.yaml'], 'nope.yaml'),
    (['--connector', 'x'], "unknown connector 'x'"),
])
def test_bad_input_is_one_line_with_the_reason(argv, match, capsys):
    assert charge_cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0], err


def test_a_cadence_that_a_crimp_overlaps_is_refused_with_the_crimp():
    cond = condition(load_pack('cp2.0', soc=0.9), 'reduced',
                     cadence=ch.Cadence(cadence_s=10.0))
    with pytest.raises(ParamError, match='cadence: 10 s overlaps crimp 1'):
        ch.run_charge(cond)


def test_energy_left_is_the_integral_of_the_ocv():
    battery = load_pack('cp2.0', soc=1.0)
    pst = np.zeros(pk.N_PACK_STATE)
    pst[PS.SOC:PS.SOC + 5] = 1.0
    full = ch.energy_left_j(battery, pst, 5, 25.0)
    grid, ocv = np.array(battery.cell.soc_grid), np.array(battery.cell.ocv_v)
    want = 5 * battery.cell.capacity_ah * 3600.0 * trapezoid(ocv, grid)
    assert full == pytest.approx(want, rel=1e-9)


def test_an_aged_pack_keeps_the_motor_resistance_of_the_fit():
    tool = load_tool()
    new = load_pack('cp2.0', soc=0.8)
    old, own = ch.aged(new, tool)
    assert old.pack.resistance_factor == (2.0,) * 5 and old.pack.capacity_factor == (0.8,) * 5
    assert old.capacity_ah() == pytest.approx(0.8 * new.capacity_ah())
    assert old.resistance_ohm() > 1.5 * new.resistance_ohm()
    thermal = ch.load_thermal()
    t_cal = thermal.motor.calibration_temperature_c
    prm = {}
    for key, battery, own_ohm in (('new', new, None), ('aged', old, own)):
        tk = ch.th.adjusted(tool, thermal, t_cal, thermal.oil.calibration_temperature_c,
                            battery.lumped_share_ohm(), own_ohm)
        prm[key] = pack_params(tk, CONNECTOR)
        battery.pack_into(prm[key])
    from crimp_twin.model.states import P
    assert prm['aged'][P.R_F] == pytest.approx(prm['new'][P.R_F], rel=1e-12)


def test_several_charges_on_a_local_dask_cluster_equal_the_ones_here():
    from crimp_twin.sweep import have_dask
    if not have_dask():
        pytest.skip('dask (the optional extra crimp_twin[dask]) is not installed')
    conds = [condition(load_pack(name, soc=0.08), 'reduced') for name in ('cp2.0', 'xc5.0')]
    here = ch.run_charges(conds, jobs=1)
    there = ch.run_charges(conds, jobs=2)
    for a, b in zip(here, there):
        assert a['condition'] == b['condition']
        assert [r['crimp_time_s'] for r in a['rows']] == [r['crimp_time_s'] for r in b['rows']]
        assert a['totals']['crimps_per_charge'] == b['totals']['crimps_per_charge']


def test_interrupt_between_charges_returns_the_done_and_marks_the_rest(monkeypatch):
    conds = [condition(load_pack('cp2.0', soc=0.08), 'reduced') for _ in range(3)]
    real = ch.run_charge
    calls = []

    def second_interrupted(cond, progress=None):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(cond, progress)
    monkeypatch.setattr(ch, 'run_charge', second_interrupted)
    out = ch.run_charges(conds)
    assert out[0]['totals']['complete'] and out[0]['rows']
    assert [o['totals']['ended_by'] for o in out[1:]] == ['interrupted'] * 2
    assert out[1]['rows'] == [] and out[1]['condition'] == out[0]['condition']


@pytest.mark.slow
def test_a_whole_cp2_charge_full_and_reduced_within_one_crimp():
    """The headline's CP2.0 charge from full, 25 degC: the models agree within one crimp."""
    counts = {}
    for model in ('reduced', 'full'):
        res = ch.run_charge(ch.Condition(name=model, tool=load_tool(),
                                         battery=load_pack('cp2.0', soc=1.0),
                                         thermal=ch.load_thermal(), model=model))
        counts[model] = res['totals']['crimps_per_charge']
        assert 'under-voltage cutoff' in res['totals']['ended_by']
    assert abs(counts['full'] - counts['reduced']) <= 1, counts
