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

"""Fault injection (faults.py), the relief valve and the --fault option of ``crimp``."""

import functools
import json
import math

from crimp_twin.cli import crimp as crimp_cli
from crimp_twin.model import cylinder, electronics, faults
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.faults import FaultError, parse
from crimp_twin.model.states import E, F, P, S, Y
from helpers import as_is_crimp, CONNECTOR, packed, tool, within_paper
import numpy as np
import pytest


# ---------------------------------------------------------------- the text form, bad input

@pytest.mark.parametrize('text, unit, mode, mag, onset, ramp', [
    ('sensor:stuck:0', 'sensor', 'stuck', 0.0, 0.0, 0.0),
    ('sensor:off', 'sensor', 'off', 0.0, 0.0, 0.0),
    ('sensor:off::2.5', 'sensor', 'off', 0.0, 2.5, 0.0),
    ('piston_seal:blowby:3:2:5', 'piston_seal', 'blowby', 3.0, 2.0, 5.0),
    ('OIL:Air:0.05', 'oil', 'air', 0.05, 0.0, 0.0),
    ('cell3:capacity:0.5', 'cell3', 'capacity', 0.5, 0.0, 0.0),
])
def test_parse_reads_the_shared_text_form(text, unit, mode, mag, onset, ramp):
    f = parse(text)
    assert (f.name, f.mode, f.magnitude, f.onset_s, f.ramp_s) == (unit, mode, mag, onset, ramp)
    assert parse(f.spec()) == f      # the recorded spec reads back as the same fault


@pytest.mark.parametrize('text, match', [
    ('pump:stuck:1', r"unit: unknown unit 'pump' \(valid: .*sensor"),
    ('sensor:melted:1', r"sensor: mode: unknown mode 'melted' \(valid: drift, noise, off"),
    ('sensor:stuck:800', r'sensor:stuck: magnitude must be in \[0, 700\] bar'),
    ('oil:air:0.2', r'oil:air: magnitude must be in \[0, 0.1\] fraction'),
    ('motor:winding:0.5', r'motor:winding: magnitude must be in \[1, 3\] factor'),
    ('sensor:stuck', r'sensor:stuck: magnitude: missing'),
    ('sensor:off:3', r'sensor:off: magnitude: this mode takes none'),
    ('sensor:offset:x', r"sensor:offset: magnitude: expected a number, got 'x'"),
    ('sensor:offset:nan', r'magnitude must be finite'),
    ('sensor:offset:1:-1', r'onset_s must be in \[0, 600\] s, got -1'),
    ('sensor:stuck:0:1:2', r'ramp_s must be 0: this mode is a step'),
    ('cell0:capacity:0.5', r'cells count from cell1'),
    ('sensor', r'expected UNIT:MODE'),
    ('a:b:1:2:3:4', r'expected UNIT:MODE'),
])
def test_bad_faults_are_refused_naming_the_field(text, match):
    with pytest.raises(FaultError, match=match):
        parse(text)


def test_a_fault_given_twice_and_a_cell_without_a_pack_are_refused():
    with pytest.raises(FaultError, match='sensor:offset: given twice'):
        faults.check_set([parse('sensor:offset:1'), parse('sensor:offset:2')])
    with pytest.raises(FaultError, match='a cell fault needs a battery pack in the loop'):
        faults.install(packed(), [parse('cell1:capacity:0.5')])


def test_every_mode_has_a_basis_and_a_sane_range():
    for unit, mode, mag_unit, low, high, description, basis in faults.describe():
        assert description and basis, (unit, mode)
        assert low <= high and (mag_unit or low == high == 0.0), (unit, mode)


# ---------------------------------------------------------------- the schedule of a fault

def test_apply_follows_onset_and_ramp():
    prm = packed()
    g0, a0 = prm[P.G_LEAK], prm[P.ALPHA]
    faults.install(prm, [parse('piston_seal:blowby:3:2:4'), parse('oil:air:0.05:1:0'),
                         parse('sensor:offset:10:0:0'), parse('sensor:drift:2:1:0')])
    for t, g, a, off in [(0.0, g0, a0, 10.0), (1.5, g0, 0.05, 11.0),
                         (4.0, 2.0 * g0, 0.05, 16.0), (9.0, 3.0 * g0, 0.05, 26.0)]:
        faults.apply(prm, t)
        assert prm[P.G_LEAK] == pytest.approx(g, rel=1e-12)
        assert prm[P.ALPHA] == pytest.approx(a, rel=1e-12)
        # an offset and a drift on one parameter add up
        assert prm[F.SENS_OFFSET] == pytest.approx(off * 1e5, rel=1e-12)
    # installing no faults restores every target
    faults.install(prm, [])
    assert (prm[P.G_LEAK], prm[P.ALPHA], prm[F.SENS_OFFSET]) == (g0, a0, 0.0)
    assert np.array_equal(prm, packed())


def test_sensor_faults_in_the_reading():
    prm = packed()
    p = 300e5
    healthy = electronics.sensor_reading(p, 0, prm)
    faults.install(prm, [parse('sensor:scale:1.2')])
    step = prm[P.SENS_STEP]
    assert abs(electronics.sensor_reading(p, 0, prm) - 1.2 * p) <= step / 2
    faults.install(prm, [parse('sensor:stuck:100')])
    assert abs(electronics.sensor_reading(p, 0, prm) - 100e5) <= step / 2
    faults.install(prm, [parse('sensor:off')])
    assert math.isnan(electronics.sensor_reading(p, 0, prm))
    faults.install(prm, [])
    assert electronics.sensor_reading(p, 0, prm) == healthy


# ---------------------------------------------------------------- the relief valve

def test_relief_valve_area_is_shut_below_cracking_and_c1_above():
    prm = packed()
    crack, full, area = prm[F.REL_CRACK], prm[F.REL_FULL], prm[F.REL_AREA]
    assert crack > prm[P.P_CUT]       # above the cutoff: shut in a healthy crimp
    assert cylinder.relief_valve_area(crack, prm) == (0.0, 0.0)
    assert cylinder.relief_valve_area(0.99 * crack, prm) == (0.0, 0.0)
    assert cylinder.relief_valve_area(full, prm)[0] == area
    mid = 0.5 * (crack + full)
    assert cylinder.relief_valve_area(mid, prm)[0] == pytest.approx(0.5 * area)
    for pc in np.linspace(crack + 1e3, full - 1e3, 7):
        h = 10.0
        fd = (cylinder.relief_valve_area(pc + h, prm)[0]
              - cylinder.relief_valve_area(pc - h, prm)[0]) / (2 * h)
        assert cylinder.relief_valve_area(pc, prm)[1] == pytest.approx(fd, rel=1e-5)
    # leaking and stuck are parameters of the same valve
    faults.install(prm, [parse('relief_valve:leaking:0.1')])
    assert cylinder.relief_valve_area(0.0, prm)[0] == pytest.approx(0.1e-6)
    faults.install(prm, [parse('relief_valve:stuck:0.5')])
    assert cylinder.relief_valve_area(0.0, prm)[0] == pytest.approx(0.5 * area)
    assert cylinder.relief_valve_area(full, prm)[0] == pytest.approx(0.5 * area)


def test_relief_crack_below_the_cutoff_is_refused():
    from crimp_twin.model.params import ParamError
    with pytest.raises(ParamError, match='relief_cracking_pressure_pa: must be above the '
                                         'cutoff'):
        tool('cylinder.relief_cracking_pressure_pa=6.0e7')


@functools.lru_cache(maxsize=None)
def _crimp(*specs, limit=None):
    return run_crimp(tool(), CONNECTOR, time_limit_s=limit,
                     faults=tuple(parse(s) for s in specs))


def test_healthy_crimp_never_opens_the_relief_valve():
    summary, res = _crimp()
    assert np.all(res.y[:, Y.Q_RELIEF] == 0.0)
    assert res.x[:, S.P_CYL].max() < res.prm[F.REL_CRACK]
    # an independent path: the same tool with its relief valve stuck shut (no relief
    # valve at all) crimps identically, step for step
    shut, _ = _crimp('relief_valve:stuck:0')
    assert (shut.energy_j, shut.crimp_time_s, shut.steps) == (
        summary.energy_j, summary.crimp_time_s, summary.steps)


def test_stuck_sensor_the_relief_valve_opens_at_its_set_pressure_and_bounds_p():
    summary, res = _crimp('sensor:stuck:0', limit=16.0)
    prm = res.prm
    assert not summary.completed            # no cutoff: the sensor reads 0 bar
    opened = res.y[:, Y.Q_RELIEF] > 0.0
    assert opened.any()
    # it opens where the cylinder first passes its cracking pressure
    first = np.nonzero(res.x[:, S.P_CYL] > prm[F.REL_CRACK])[0][0]
    assert np.nonzero(opened)[0][0] == first
    p_peak = res.x[:, S.P_CYL].max()
    assert prm[F.REL_CRACK] < p_peak < prm[F.REL_FULL]
    # mass balance at the end, ram on its stop: what the pump delivers the valve lets out
    tail = res.t > res.t[-1] - 2.0
    q_out = np.trapezoid(res.y[tail, Y.Q_OUTLET], res.t[tail])
    q_rel = np.trapezoid(res.y[tail, Y.Q_RELIEF], res.t[tail])
    assert q_rel == pytest.approx(q_out, rel=0.05)
    # without the valve (stuck shut) the same failure pressurises beyond it
    worse, res2 = _crimp('sensor:stuck:0', 'relief_valve:stuck:0', limit=16.0)
    assert res2.x[:, S.P_CYL].max() > prm[F.REL_FULL]
    assert summary.peak_cylinder_pressure_pa < worse.peak_cylinder_pressure_pa


@pytest.mark.parametrize('spec, factor, offset_bar', [
    ('sensor:offset:20', 1.0, 20.0),
    ('sensor:scale:1.1', 1.1, 0.0),
])
def test_sensor_offset_and_scale_move_the_cutoff_pressure(spec, factor, offset_bar):
    summary, res = _crimp(spec)
    prm = res.prm
    # the cutoff latches when factor p_c + offset reaches the set point: p_c there is
    # (p_cut - offset) / factor, within a reading's quantum and a sample's pressure rise
    expect = (prm[P.P_CUT] - offset_bar * 1e5) / factor
    rise = np.max(np.diff(res.x[:, S.P_CYL]))
    assert summary.completed
    assert abs(summary.cutoff_cylinder_pressure_pa - expect) <= (
        prm[P.SENS_STEP] / factor + rise)


def test_air_and_seal_wear_are_the_same_equations_with_other_parameters():
    # an air fault is the oil's air fraction: the same crimp as the tool set to it
    summary, _ = _crimp('oil:air:0.03')
    other, _ = run_crimp(tool('fluid.air_fraction=0.03'), CONNECTOR)
    assert (summary.energy_j, summary.steps) == (other.energy_j, other.steps)
    worn, _ = _crimp('inlet_valve:wear:0.005')
    assert worn.completed and worn.crimp_time_s > _crimp()[0].crimp_time_s


# ---------------------------------------------------------------- the crimp verb

def test_crimp_fault_option_records_the_truth(tmp_path, capsys):
    out = tmp_path / 'c.json'
    assert crimp_cli.main(['--fault', 'sensor:stuck:0', '--time-limit', '14',
                           '--json', str(out)]) == 0
    text = capsys.readouterr().out
    assert 'fault                   sensor:stuck:0:0:0' in text
    assert 'relief valve            opened at' in text
    data = json.loads(out.read_text())
    assert data['faults'][0]['unit'] == 'sensor' and data['faults'][0]['mode'] == 'stuck'
    assert data['relief_volume_m3'] > 0.0


@pytest.mark.parametrize('argv, match', [
    (['--fault', 'pump:stuck:1'], "unknown unit 'pump'"),
    (['--fault', 'sensor:stuck:900'], 'magnitude must be in [0, 700] bar'),
    (['--fault', 'cell2:capacity:0.5'], 'a cell fault needs a battery pack'),
    (['--fault', 'cell11:capacity:0.5', '--battery', 'cp2.0'],
     'the pack has cells cell1 ... cell5'),
    (['--fault', 'sensor:off', '--fault', 'sensor:off'], 'sensor:off: given twice'),
    (['--fault', 'sensor:off', '--model', 'reduced'], '--fault needs the full model'),
])
def test_crimp_fault_errors_are_one_line_exit_2(argv, match, capsys):
    assert crimp_cli.main(argv + ['--time-limit', '0.5']) == 2
    err = capsys.readouterr().err.strip()
    assert match in err, err
    assert len(err.splitlines()) == 1 and 'Traceback' not in err


# ---------------------------------------------------------------- the pack's cells, the trigger

def test_a_weak_cell_halves_the_crimps_per_charge_of_a_one_string_pack():
    from crimp_twin.config import load_pack
    pack = load_pack('cp2.0')          # 5S1P: every cell is its own series group
    healthy, _ = run_crimp(tool(), CONNECTOR, battery=pack)
    weak, res = run_crimp(tool(), CONNECTOR, battery=pack,
                          faults=(parse('cell2:capacity:0.5'),))
    # coulomb counting on the smallest group: half the capacity, about the same charge
    assert weak.crimps_per_charge == pytest.approx(0.5 * healthy.crimps_per_charge, rel=0.02)
    # a resistive cell sags under load: slower, and at 10x its voltage under load trips
    # the pack's under-voltage cutoff before the pressure does
    aged, _ = run_crimp(tool(), CONNECTOR, battery=pack,
                        faults=(parse('cell1:resistance:2'),))
    assert aged.completed and aged.crimp_time_s > healthy.crimp_time_s
    failing, _ = run_crimp(tool(), CONNECTOR, battery=pack,
                           faults=(parse('cell1:resistance:10'),))
    assert not failing.completed and failing.reason.startswith('under-voltage cutoff')


def test_trigger_bounce_chatters_the_drive_only_for_its_duration():
    _, res = _crimp('trigger:bounce:20')
    on = res.motor_on > 0.5
    early = res.t < 0.020 - 1e-9
    assert 0 < on[early].sum() < early.sum()       # open and closed at random
    run = (res.t >= 0.020) & (res.t < res.cutoff_time_s - 1e-9)
    assert on[run].all()


# ---------------------------------------------------------------- the truth in bags

def _truth_messages(path):
    from rosbags.highlevel import AnyReader
    import pathlib
    with AnyReader([pathlib.Path(path)]) as reader:
        cons = [c for c in reader.connections if c.topic == '/fault_truth']
        msgs = [(c.msgtype, json.loads(reader.deserialize(raw, c.msgtype).data))
                for c, _, raw in reader.messages(connections=cons)]
        n_p = sum(1 for c in reader.connections if c.topic == '/cylinder_pressure'
                  for _ in reader.messages(connections=[c]))
    return msgs, n_p


def test_crimp_bag_carries_the_fault_truth(tmp_path, capsys):
    bag = tmp_path / 'b'
    assert crimp_cli.main(['--fault', 'piston_seal:blowby:2:1:3', '--bag', str(bag),
                           '--quiet']) == 0
    msgs, _ = _truth_messages(bag)
    assert len(msgs) == 1 and msgs[0][0] == 'std_msgs/msg/String'
    (fault,) = msgs[0][1]['faults']
    assert (fault['unit'], fault['mode'], fault['magnitude'], fault['onset_s'],
            fault['ramp_s']) == ('piston_seal', 'blowby', 2.0, 1.0, 3.0)
    assert parse(fault['spec']) == parse('piston_seal:blowby:2:1:3')


def test_fleet_faults_run_on_the_fleets_clock_and_are_recorded(tmp_path):
    from helpers import script_module
    fleet = script_module('make_reference_bag')
    faults_ = (parse('sensor:offset:20:15:15'), parse('sensor:off::40'))
    out = str(tmp_path / 'fleet')
    paths = fleet.write_fleet(out, 4, rtol=5e-4, indices=[0, 2, 3], faults=faults_,
                              interval_s=15.0)
    data = json.loads(open(out + '/fleet.json').read())
    levels = [[f['level'] for f in c['faults']] for c in data['crimps']]
    # crimp k pressed at 15 k s: the offset ramps from 15 s to 30 s, off from 40 s
    assert levels == [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
    for path, c in zip(paths, data['crimps']):
        msgs, n_p = _truth_messages(path)
        assert msgs[0][1]['faults'] == c['faults']
        if c['index'] == 3:
            assert n_p == 0            # no reading: no pressure message
    # the logger reads the tool's sensor: at rest before the press it reads the true
    # pressure plus the offset, still ramping (the logger starts at 29.5 s of the fleet's
    # clock), within the quantum; 500 samples average the noise out
    c2 = next(fleet.fleet_crimps(4, rtol=5e-4, indices=[2], faults=faults_))
    t = c2['res'].t
    rest = t < fleet.PRESS_S
    step = fleet.SENSOR_RANGE_PA / 2 ** fleet.SENSOR_BITS
    offset = 20e5 * np.minimum(1.0, (30.0 - fleet.PRESS_S + t[rest] - 15.0) / 15.0)
    bias = c2['meas']['cylinder_pa'][rest] - c2['res'].x[rest, S.P_CYL] - offset
    assert np.mean(bias) == pytest.approx(0.0, abs=step)


def test_fleet_writer_refuses_bad_faults_in_one_line(tmp_path, capsys):
    from helpers import script_module
    fleet = script_module('make_reference_bag')
    for argv, match in ((['--fault', 'cell1:capacity:0.5'], 'needs a battery pack'),
                        (['--fault', 'sensor:scale:3'], 'magnitude must be in [0.5, 1.5]')):
        with pytest.raises(SystemExit) as info:
            fleet.main(['--fleet', str(tmp_path / 'f'), '--crimps', '1'] + argv)
        assert info.value.code == 2
        err = capsys.readouterr().err
        assert match in err and 'Traceback' not in err
    assert not (tmp_path / 'f').exists()


# ---------------------------------------------------------------- docs/faults.md

@pytest.fixture(scope='module')
def study():
    from helpers import script_module
    return script_module('fault_study')


def _block(text, name, study):
    begin = study.BEGIN % name
    i = text.index(begin) + len(begin)
    return text[i:text.index(study.END, i)].strip('\n').splitlines()


def test_faults_doc_json_and_a_fresh_run_agree(study):
    text = open(study.DOC, encoding='utf-8').read()
    doc = json.loads(open(study.JSON, encoding='utf-8').read())
    assert _block(text, 'units', study) == study.units_lines()
    assert _block(text, 'cases', study) == study.case_lines(doc)
    by_faults = {(tuple(c['faults']), c['battery']): c for c in doc['cases']}
    assert len(by_faults) == len(study.CASES)
    for specs in ((), ('sensor:stuck:0',), ('relief_valve:leaking:0.01',),
                  ('return_valve:leaking:0.01',)):
        fresh = study.run_case(specs)
        old = by_faults[(tuple(fresh['faults']), 'ideal')]
        assert fresh['completed'] == old['completed']
        for key in ('crimp_time_s', 'energy_j', 'peak_cylinder_bar', 'relief_volume_cm3'):
            assert fresh[key] == pytest.approx(old[key], rel=1e-6, abs=1e-9), key
    # the healthy row is the as-is crimp (run without the study, and the paper's figures);
    # the two leaks are one orifice from the cylinder
    healthy = by_faults[((), 'ideal')]
    as_is = as_is_crimp()[0]
    assert healthy['energy_j'] == pytest.approx(as_is.energy_j, rel=1e-9)
    assert healthy['crimp_time_s'] == pytest.approx(as_is.crimp_time_s, rel=1e-9)
    assert healthy['steps'] == as_is.steps
    within_paper('as_is_energy_j', healthy['energy_j'])
    within_paper('as_is_crimp_time_s', healthy['crimp_time_s'])
    relief = by_faults[(('relief_valve:leaking:0.01:0:0',), 'ideal')]
    ret = by_faults[(('return_valve:leaking:0.01:0:0',), 'ideal')]
    assert relief['energy_j'] == pytest.approx(ret['energy_j'], rel=1e-9)
    assert relief['crimp_time_s'] == ret['crimp_time_s']


# ---------------------------------------------------------------- the stepper (the node's model)

def test_stepper_faults_count_from_their_injection():
    from crimp_twin.model.stepper import Stepper
    st = Stepper(tool(), CONNECTOR)
    st.set_input(trigger=False)
    st.step_until(1.0)
    st.inject_faults([parse('sensor:stuck:0:0.5')])   # stuck half a second from now
    assert st.active_faults()['faults'][0]['level'] == 0.0
    st.set_input(trigger=True)
    st.step_until(16.0)
    assert st.active_faults()['faults'][0]['level'] == 1.0
    # no cutoff: the relief valve holds the cylinder in its band
    assert st.prm[F.REL_CRACK] < st.x[S.P_CYL] < st.prm[F.REL_FULL]
    assert st.est[E.CUTOFF_T] < 0.0
    st.inject_faults([])
    assert np.array_equal(st.prm, packed())      # healthy again, every target restored
