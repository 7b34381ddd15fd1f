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

"""The battery pack: Thevenin cells, the pack's split and books, its loader, its cutoff."""

import copy
import math

from crimp_twin.config import config_dir, load_pack, load_tool, PACK_FILES, read_yaml
from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR
from crimp_twin.model import pack as pk
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.params import pack as pack_params, ParamError
from crimp_twin.model.states import N_STATES, P, PS, S, Y
from helpers import as_is_crimp
import numpy as np
import pytest


def doc(name='cp2.0'):
    return read_yaml('%s/%s' % (config_dir(), PACK_FILES[name]))


def prm_of(battery):
    prm = pack_params(load_tool(), CONNECTOR)
    battery.pack_into(prm)
    return prm


def drive(battery, current_a, seconds, dt=1e-3):
    """Step the pack alone by ``current_a`` (a function of t) the way the driver does."""
    prm = prm_of(battery)
    pst = battery.initial_state(prm)
    x = np.zeros(N_STATES)
    t = 0.0
    for _ in range(int(round(seconds / dt))):
        i = current_a(t)
        x[S.CHARGE] += i * dt
        x[S.CHARGE_SQ] += i * i * dt
        t += dt
        pk.sample(pst, x, dt, current_a(t), prm)
    return prm, pst


@pytest.mark.parametrize('name', sorted(PACK_FILES))
def test_the_packaged_packs_load(name):
    battery = load_pack(name)
    assert battery.pack.series == 5
    assert battery.pack.n_cells == 5 * battery.pack.parallel
    # the paper state: 3.60 V per cell, the paper's 18 V as the open-circuit voltage
    st = battery.paper_state
    assert battery.cell.soc_at_ocv(3.60, st.temperature_c) == pytest.approx(st.soc[0])
    assert battery.open_circuit_v(st) == pytest.approx(18.0)


def test_cp20_and_xc50_builds():
    cp, xc = load_pack('cp2.0'), load_pack('xc5.0')
    assert (cp.pack.parallel, xc.pack.parallel) == (1, 2)
    assert cp.capacity_ah() == pytest.approx(2.0)
    assert xc.capacity_ah() == pytest.approx(5.0)
    # two cells in parallel halve the cells' share of the resistance
    rc = cp.pack.contact_resistance_ohm
    cells_xc = xc.resistance_ohm() - xc.pack.contact_resistance_ohm
    r0_xc = xc.cell.r0_at(xc.state.soc[0], xc.state.temperature_c)
    assert cells_xc == pytest.approx(5 * r0_xc / 2)
    assert cp.resistance_ohm() - rc == pytest.approx(
        5 * cp.cell.r0_at(cp.state.soc[0], cp.state.temperature_c))


@pytest.mark.parametrize('path, value, match', [
    (('state', 'soc', 'value'), 1.2, r'state\.soc: must be in \[0, 1\]'),
    (('state', 'soc', 'value'), -0.1, r'state\.soc: must be in \[0, 1\]'),
    (('state', 'temperature_c', 'value'), 70.0, r'state\.temperature_c: 70.0 degC is outside'),
    (('paper_state', 'temperature_c', 'value'), -40.0, r'paper_state\.temperature_c'),
    (('cell', 'ocv_v', 'value'), [3.0, 3.3, 3.42, 3.53, 3.60, 3.65, 3.60, 3.79, 3.88, 3.97,
                                  4.07, 4.2], r'cell\.ocv_v: must increase strictly'),
    (('pack', 'series', 'value'), 4, r'pack\.series: an M18 pack has 5 cells in series'),
    (('pack', 'parallel', 'value'), 1.5, r'pack\.parallel: must be a whole number'),
    (('cell', 'capacity_ah', 'value'), -2.0, r'cell\.capacity_ah: must be > 0'),
    (('cell', 'r1_ohm', 'value'), -0.01, r'cell\.r1_ohm: must be > 0'),
    (('pack', 'contact_resistance_ohm', 'value'), -0.01,
     r'pack\.contact_resistance_ohm: must be >= 0'),
    (('cell', 'r0_ohm', 'value'), [0.04] * 11 + [-0.02], r'cell\.r0_ohm\[11\]: must be > 0'),
    (('pack', 'capacity_factor', 'value'), [1.0] * 4 + [-0.5],
     r'pack\.capacity_factor\[4\]: must be > 0'),
    (('pack', 'resistance_factor', 'value'), [1.0] * 4,
     r'pack\.resistance_factor: needs one value per cell \(5'),
    (('cell', 'soc_grid', 'value'), [0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9,
                                     0.95], r'cell\.soc_grid: must increase strictly from 0'),
    (('cell', 'r1_ohm', 'unit'), 'mohm', r"cell\.r1_ohm: unit must be 'ohm'"),
])
def test_bad_pack_files_are_refused_naming_the_field(tmp_path, path, value, match):
    d = doc()
    node = d
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    import yaml
    f = tmp_path / 'pack.yaml'
    f.write_text(yaml.safe_dump(d))
    with pytest.raises(ParamError, match=match):
        load_pack(str(f))


def test_unknown_and_missing_keys_are_refused():
    d = doc()
    d['cell']['r2_ohm'] = copy.deepcopy(d['cell']['r1_ohm'])
    with pytest.raises(ParamError, match=r'cell\.r2_ohm: unknown key'):
        pk.Pack.from_mapping(d)
    d = doc()
    del d['paper_state']
    with pytest.raises(ParamError, match='paper_state: missing section'):
        pk.Pack.from_mapping(d)


def test_a_bad_state_leaves_the_pack_as_it_was():
    battery = load_pack('cp2.0')
    before = battery.state
    with pytest.raises(ParamError, match=r'state\.soc: must be in \[0, 1\]'):
        battery.with_state(soc=[0.5, 0.5, 0.5, 0.5, 1.5], temperature_c=0.0)
    with pytest.raises(ParamError, match=r'state\.temperature_c'):
        load_pack('cp2.0', soc=0.5, temperature_c=-30.0)
    assert battery.state == before
    cold = battery.with_state(soc=0.8, temperature_c=0.0)
    assert cold.state.soc == (0.8,) * 5 and cold.state.temperature_c == 0.0


def test_arrhenius_law_of_the_resistances():
    battery = load_pack('cp2.0')
    c = battery.cell
    ratio = c.r0_at(0.5, 0.0) / c.r0_at(0.5, 25.0)
    assert ratio == pytest.approx(math.exp(c.activation_temperature_r0_k
                                           * (1 / 273.15 - 1 / 298.15)))
    # the compiled law agrees with the Python one
    cold = battery.with_state(soc=0.5, temperature_c=0.0)
    prm = prm_of(cold)
    assert pk.cell_r0(prm, 0, 0.5) == pytest.approx(c.r0_at(0.5, 0.0), rel=1e-12)
    assert pk.cell_r1(prm, 0) == pytest.approx(c.r1_at(0.0), rel=1e-12)


def test_constant_current_discharge_against_the_analytic_solution():
    """Coulomb counting; v1 = R1 I (1 - exp(-t/tau)); v = OCV - v1 - R0 I."""
    battery = load_pack('cp2.0').with_state(soc=0.8, temperature_c=25.0)
    amps, secs = 10.0, 60.0
    prm, pst = drive(battery, lambda t: amps, secs)
    c = battery.cell
    soc = 0.8 - amps * secs / (3600.0 * c.capacity_ah)
    assert pst[PS.SOC] == pytest.approx(soc, abs=1e-12)
    v1 = c.r1_ohm * amps * (1.0 - math.exp(-secs / c.tau1_s))
    assert pst[PS.V1] == pytest.approx(v1, rel=1e-9)
    v = c.ocv_at(soc, 25.0) - v1 - c.r0_at(soc, 25.0) * amps
    assert pst[PS.CELL_V] == pytest.approx(v, rel=1e-12)
    # the pack: five equal cells in series plus the contacts
    r = 5 * c.r0_at(soc, 25.0) + battery.pack.contact_resistance_ohm
    assert pst[PS.R_EFF] == pytest.approx(r, rel=1e-12)
    assert pst[PS.EMF] == pytest.approx(5 * (c.ocv_at(soc, 25.0) - v1), rel=1e-12)


def test_parallel_cells_share_the_current_by_their_conductance():
    battery = load_pack('xc5.0')
    d = doc('xc5.0')
    d['pack']['resistance_factor']['value'] = [1.0, 2.0] + [1.0] * 8
    d['state']['soc']['value'] = 0.6
    weak = pk.Pack.from_mapping(d)
    prm, pst = drive(weak, lambda t: 12.0, 0.001)
    # equal OCV and (nearly) no polarisation yet: the cell of twice the resistance carries
    # half the current of its partner; each pair carries the whole pack current
    i0, i1 = pst[PS.CELL_I], pst[PS.CELL_I + 1]
    assert i0 + i1 == pytest.approx(12.0, rel=1e-12)
    assert i0 / i1 == pytest.approx(2.0, rel=1e-3)
    assert pst[PS.CELL_I + 2] == pytest.approx(6.0, rel=1e-3)
    # unequal charge: at rest a current circulates and sums to zero
    d['pack']['resistance_factor']['value'] = [1.0] * 10
    d['state']['soc']['value'] = [0.9, 0.5] + [0.6] * 8
    uneven = pk.Pack.from_mapping(d)
    prm, pst = drive(uneven, lambda t: 0.0, 10.0)
    assert pst[PS.CELL_I] > 0.5 and pst[PS.CELL_I] + pst[PS.CELL_I + 1] == pytest.approx(
        0.0, abs=1e-9)
    assert pst[PS.SOC] < 0.9 and pst[PS.SOC + 1] > 0.5
    assert battery.pack.n_cells == 10


def test_pack_books_close_and_the_rc_heat_is_the_exact_one():
    """Chemical energy = terminal + R0 + contact + RC heat + RC stored, pulsed current."""
    battery = load_pack('cp2.0').with_state(soc=0.7, temperature_c=10.0)

    def current(t):
        return 30.0 if int(round(t * 1e3)) % 2000 < 1200 else 0.0

    # terminal energy with the E and R of each sample's start, as the right-hand side
    prm2, pst2 = prm_of(battery), battery.initial_state(prm_of(battery))
    x = np.zeros(N_STATES)
    terminal = 0.0
    dt = 1e-3
    for k in range(20000):
        i = current(k * dt)
        terminal += (pst2[PS.EMF] - pst2[PS.R_EFF] * i) * i * dt
        x[S.CHARGE] += i * dt
        x[S.CHARGE_SQ] += i * i * dt
        pk.sample(pst2, x, dt, current((k + 1) * dt), prm2)
    chem = pst2[PS.CHEM_J]
    assert chem == pytest.approx(terminal + pst2[PS.HEAT_R0_J] + pst2[PS.HEAT_CONTACT_J]
                                 + pst2[PS.RC_IN_J], rel=1e-10)
    stored = pk.stored_rc(pst2, prm2)
    # the RC pair: what it took in is its heat and its store, within the sampling
    assert pst2[PS.RC_IN_J] == pytest.approx(pst2[PS.HEAT_RC_J] + stored, rel=2e-3)
    assert pst2[PS.SOC] == pytest.approx(0.7 - 30.0 * 12.0 / 7200.0, abs=1e-9)


def test_the_ideal_source_is_unchanged_by_the_pack_states():
    tool = load_tool()
    prm = pack_params(tool, CONNECTOR)
    assert prm[P.PHYS_I] == 0.0 and prm[P.PACK_ON] == 0.0 and prm[P.R_SRC] == 0.0


@pytest.fixture(scope='module')
def cp_crimp():
    tool = load_tool()
    battery = load_pack('cp2.0')
    return tool, battery, run_crimp(tool, CONNECTOR, battery=battery)


def test_crimp_with_the_pack_in_the_loop(cp_crimp):
    tool, battery, (summary, res) = cp_crimp
    assert summary.completed
    # the paper: 11.4 s; the lumped fit's share moved into the pack at its paper state,
    # the RC pair's sag the fit did not have: within 3 % (docs/model.md, the pack)
    assert summary.crimp_time_s == pytest.approx(11.4, rel=0.03)
    books = summary.pack
    assert abs(books['residual_pct']) < 0.1
    # the whole chain, cells to connector: the tool's items from its 1 kHz powers
    assert abs(books['closure_with_tool_pct']) < 0.1
    assert books['chemical_j'] > books['terminal_j'] > 0.0
    # coulomb counting: each cell's SoC fell by the charge the integrator counted
    q = res.final_state[S.CHARGE]
    drop = q / (3600.0 * battery.cell.capacity_ah)
    assert res.pack_state[PS.SOC] == pytest.approx(battery.state.soc[0] - drop, rel=1e-12)
    # the energy at the tool is the terminal voltage times the physical current
    on = res.motor_on > 0.5
    assert np.all(res.y[on, Y.TERMINAL_V] < battery.open_circuit_v())
    # the battery voltage of the run (bags, validate): the terminal voltage at the tool
    assert np.array_equal(res.voltage_v, res.y[:, Y.TERMINAL_V])
    assert summary.voltage_v == pytest.approx(battery.open_circuit_v())


def test_under_voltage_cutoff_ends_the_crimp_with_its_reason():
    tool = load_tool()
    d = doc()
    d['state']['soc']['value'] = [0.3, 0.3, 0.3, 0.3, 0.01]
    d['pack']['capacity_factor']['value'] = [1.0, 1.0, 1.0, 1.0, 0.5]
    weak = pk.Pack.from_mapping(d)
    summary, res = run_crimp(tool, CONNECTOR, battery=weak, time_limit_s=20.0)
    assert not summary.completed
    assert summary.reason.startswith('under-voltage cutoff: a cell below 2.50 V')
    assert math.isfinite(res.uv_cutoff_time_s) and math.isnan(res.cutoff_time_s)
    # the drive is off from the cutoff on, and the weak cell was the one below
    k = np.searchsorted(res.t, res.uv_cutoff_time_s)
    assert np.all(res.motor_on[k + 1:] == 0.0) and np.all(res.motor_on[:k - 200] == 1.0)
    assert res.uv_cutoff_time_s > 0.1    # the start-up dip alone is debounced


def test_crimp_cli_with_a_pack_and_its_bad_input(capsys, tmp_path):
    from crimp_twin.cli import crimp as cli
    out = tmp_path / 'c.json'
    assert cli.main(['--battery', 'cp2.0', '--soc', '0.6', '--json', str(out), '--quiet']) == 0
    import json
    data = json.loads(out.read_text())
    assert data['completed'] and data['pack']['residual_pct'] == pytest.approx(0.0, abs=0.1)
    assert cli.main(['--battery', 'cp2.0', '--soc', '1.3']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'state.soc: must be in [0, 1], got 1.3' in err[0]
    assert cli.main(['--battery', 'xc5.0', '--temperature', '80']) == 2
    assert 'state.temperature_c: 80.0 degC is outside' in capsys.readouterr().err
    assert cli.main(['--soc', '0.5']) == 2
    assert '--battery' in capsys.readouterr().err


def test_docs_pack_is_the_study_of_today(cp_crimp):
    """docs/pack.md's generated section renders docs/pack.json, whose crimp is today's."""
    from helpers import script_module
    study = script_module('pack_study')
    import json
    with open(study.DOC_JSON, encoding='utf-8') as fh:
        figs = json.load(fh)
    block = script_module('docblock').read_block(study.DOC_MD, study.BEGIN, study.END)
    assert block == study.doc_lines(figs)
    tool, battery, (summary, res) = cp_crimp
    p = figs['pack']
    assert p['crimp_time_s'] == pytest.approx(summary.crimp_time_s, abs=1e-9)
    assert p['energy_at_tool_j'] == pytest.approx(summary.energy_j, rel=1e-9)
    assert p['energy_from_cells_j'] == pytest.approx(summary.pack['chemical_j'], rel=1e-9)
    assert p['pack_heat_j'] == pytest.approx(summary.pack['pack_heat_j'], rel=1e-9)
    assert p['steps'] == summary.steps
    # its ideal-source crimp is today's as-is crimp
    as_is = as_is_crimp()[0]
    assert figs['ideal']['steps'] == as_is.steps
    assert figs['ideal']['energy_j'] == pytest.approx(as_is.energy_j, rel=1e-9)
    assert figs['ideal']['crimp_time_s'] == pytest.approx(as_is.crimp_time_s, abs=1e-9)


def test_a_recorded_terminal_voltage_drives_the_motor_without_the_pack_twice(cp_crimp):
    """Replay the pack run's terminal voltage (1 kHz): the same crimp, R applied once."""
    from crimp_twin.model.simulate import InputSchedule, simulate
    tool, battery, (summary, res) = cp_crimp
    sched = InputSchedule(res.t, np.ones(res.t.size), res.voltage_v, np.zeros(res.t.size))
    again = simulate(tool, CONNECTOR, sched, res.t_end, stop_after_cutoff=0.1,
                     terminal_of=battery)
    assert again.cutoff_time_s == pytest.approx(res.cutoff_time_s, abs=0.02)
    assert again.final_state[S.ENERGY] == pytest.approx(res.final_state[S.ENERGY], rel=2e-3)
    assert again.final_state[S.CHARGE] == pytest.approx(res.final_state[S.CHARGE], rel=2e-3)
    # read as an ideal source's voltage with the lumped fit, the pack's share would act
    # twice: the crimp slower by far more than the replay's error
    twice = simulate(tool, CONNECTOR, sched, res.t_end + 5.0, stop_after_cutoff=0.1)
    assert twice.cutoff_time_s - res.cutoff_time_s > 0.1 > 10 * abs(again.cutoff_time_s
                                                                    - res.cutoff_time_s)


@pytest.mark.parametrize('on', [1.0, 0.0])
def test_the_jacobian_with_the_pack_matches_finite_differences(on):
    from crimp_twin.model.simulate import packed
    from helpers import assert_jacobian_matches
    prm = packed(load_tool(), CONNECTOR, battery=load_pack('cp2.0'))[0]
    assert prm[P.R_SRC] > 0.1 and prm[P.PHYS_I] == 1.0
    x = np.zeros(N_STATES)
    x[S.I_F], x[S.THETA_M], x[S.OMEGA_M] = 20.0, 3.0, 1500.0
    x[S.P_PUMP], x[S.P_CYL], x[S.X_RAM] = 3.0e7, 2.9e7, 0.01
    x[S.XB_OUT] = 2e-4
    x[S.CHARGE], x[S.CHARGE_SQ] = 50.0, 4000.0
    assert_jacobian_matches(prm, x, np.array([on, 18.0, 0.0]))
