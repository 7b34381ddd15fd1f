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

"""The paper's published numbers, the ``paper`` command and the design-study scalings."""

import json

from crimp_twin.cli import paper as paper_cli
from crimp_twin.config import apply_overrides, default_params_file, read_yaml
from crimp_twin.model.params import pack, ParamError, ToolParams
from crimp_twin.model.states import P
from crimp_twin.paper import (CONNECTOR, measure_as_is, PUBLISHED, Published, RECOMMENDED,
                              residual, rows, within)
from crimp_twin.sweep import (design_overrides, PER_AREA, PER_CIRCUMFERENCE, reading_slip,
                              READINGS, table2)
import numpy as np
import pytest

DOC = read_yaml(default_params_file())
BIG = {'gear.ratio': 25.0, 'gear.efficiency': 0.9, 'pump.piston_diameter_m': 10.287e-3}


def test_published_table_has_both_roles_and_the_headline_numbers():
    keys = {p.key: p for p in PUBLISHED}
    assert keys['as_is_energy_j'].paper == 2625.0 and keys['as_is_energy_j'].role == 'fitted'
    assert keys['recommended_energy_j'].paper == 1850.0
    # the other designs are predictions, never calibration inputs
    for key in ('recommended_energy_j', 'recommended_crimp_time_s', 'sim8_mean_motor_torque_nm',
                'table2_energy_falls'):
        assert keys[key].role == 'predicted'
    assert {p.role for p in PUBLISHED} == {'fitted', 'predicted'}


def test_residual_and_within_for_values_and_upper_bounds():
    value = Published('k', 'q', 'J', 100.0, 'fitted', 5.0, 's')
    assert residual(value, 105.0) == pytest.approx(1.0)
    assert within(value, 104.9) and not within(value, 106.0)
    bound = Published('k', 'q', 'bar', 7.0, 'fitted', None, 's', kind='max')
    assert residual(bound, 3.0) == 0.0 and within(bound, 3.0)
    assert residual(bound, 14.0) == pytest.approx(1.0) and not within(bound, 14.0)
    assert not within(value, float('nan'))


def test_as_is_figures_of_the_packaged_tool():
    m = measure_as_is(DOC)
    table = {r['key']: r for r in rows(m)}
    # the calibrated tool meets its crimp figures (docs/calibration.md)
    for key in ('as_is_energy_j', 'as_is_crimp_time_s', 'as_is_ram_force_kn',
                'as_is_ram_travel_mm', 'as_is_mean_motor_torque_nm', 'as_is_crimps_per_charge',
                'cylinder_no_load_pressure_bar'):
        assert table[key]['within'], (key, table[key]['twin'])
    assert table['as_is_crimps_per_charge']['twin'] == pytest.approx(
        129600.0 / table['as_is_energy_j']['twin'])


# the suite's short version runs Table 2 on three of its simulations: 8 (its mean motor
# torque is a published figure), 9 (the recommended design) and 2 (the trend's start).
# Simulation 1 (ratio 0.5, outside the trend) runs to the 60 s time limit: three quarters
# of the whole command's time.
SHORT_TABLE2 = ('simulation 2', 'simulation 8', 'simulation 9')


@pytest.mark.parametrize('full', [pytest.param(True, marks=pytest.mark.slow), False],
                         ids=['whole_table2', 'short_table2'])
def test_paper_command_json_rows(tmp_path, monkeypatch, full):
    """Every design-study row under the three readings; every miss with its verdict."""
    if not full:
        import crimp_twin.paper
        import crimp_twin.sweep

        def short(*args, **kwargs):
            connector, designs, rest = table2(*args, **kwargs)
            return connector, [d for d in designs if d['name'] in SHORT_TABLE2], rest
        monkeypatch.setattr(crimp_twin.sweep, 'table2', short)
        monkeypatch.setattr(crimp_twin.paper, 'table2', short)   # the study's own name
    out = tmp_path / 'paper.json'
    assert paper_cli.main(['--json', str(out), '--quiet', '--jobs', '2']) == 0
    data = json.loads(out.read_text())
    assert len(data['rows']) == len(PUBLISHED)
    assert data['readings'] == ['physical', 'paper', 'as-computed']
    for row in data['rows']:
        assert {'quantity', 'unit', 'paper', 'twin', 'role', 'tolerance_pct',
                'within', 'verdict'} <= set(row)
        assert row['role'] in ('fitted', 'predicted')
        assert isinstance(row['within'], bool)
        within = [row['within']]
        if row['role'] == 'predicted':
            assert set(row['readings']) == set(data['readings'])
            within = [v['within'] for v in row['readings'].values()]
        if all(within):
            assert row['verdict'] is None
        else:  # one sentence with its arithmetic
            assert isinstance(row['verdict'], str) and any(c.isdigit() for c in row['verdict'])
            assert '\n' not in row['verdict']
    by_key = {r['key']: r for r in data['rows']}
    # the as-computed reading is a prediction from the as-is calibration: the tool as is
    # is the same under every reading, the recommended design is not
    rec = by_key['recommended_energy_j']['readings']
    assert rec['as-computed']['twin'] < rec['paper']['twin'] < rec['physical']['twin']
    assert by_key['table2_energy_falls']['readings']['as-computed']['twin'] == 1.0
    whole = len(table2(doc=DOC)[1])
    assert len(data['design_study']['paper']['table2_rows']) == (whole if full else 3)
    study = data['design_study']
    for reading in data['readings']:
        budget = study[reading]['recommended_energy_budget']
        assert abs(budget['closure_pct']) < 0.5
        assert (budget['as_computed_slip_j'] < 0.0) == (reading == 'as-computed')
    assert data['as_is_energy_budget']['as_computed_slip_j'] == 0.0


def test_paper_command_user_errors(capsys):
    assert paper_cli.main(['--set', 'gear.nonsense=1']) == 2
    assert 'unknown parameter path' in capsys.readouterr().err
    assert paper_cli.main(['--scaling', 'magic']) == 2
    assert paper_cli.main(['--reading', 'magic']) == 2


def _value(doc, key):
    node = doc
    for part in key.split('.'):
        node = node[part]
    return node['value']


def test_paper_scaling_keeps_every_absolute_loss_of_the_as_is_tool():
    base = ToolParams.from_mapping(DOC)
    big = ToolParams.from_mapping(apply_overrides(DOC, design_overrides(DOC, BIG, 'paper')))
    assert big.pump.piston_diameter_m == 10.287e-3 and big.gear.ratio == 25.0
    assert big.pump.seal_coulomb_friction_n == pytest.approx(base.pump.seal_coulomb_friction_n)
    assert big.pump.seal_pressure_friction_m2 == pytest.approx(base.pump.seal_pressure_friction_m2)
    assert big.pump.leakage_conductance_m3_per_pa_s == pytest.approx(
        base.pump.leakage_conductance_m3_per_pa_s)
    assert big.pump.piston_damping_n_s_per_m == pytest.approx(base.pump.piston_damping_n_s_per_m)
    assert big.pump.piston_mass_kg == base.pump.piston_mass_kg
    assert big.pump.dead_volume_m3 == base.pump.dead_volume_m3


def test_physical_scaling_follows_circumference_and_area():
    base = ToolParams.from_mapping(DOC)
    big = ToolParams.from_mapping(apply_overrides(DOC, design_overrides(DOC, BIG, 'physical')))
    k = 10.287 / 6.693
    assert big.pump.seal_coulomb_friction_n == pytest.approx(k * base.pump.seal_coulomb_friction_n)
    assert big.pump.leakage_conductance_m3_per_pa_s == pytest.approx(
        k * base.pump.leakage_conductance_m3_per_pa_s)
    assert big.pump.piston_mass_kg == pytest.approx(k * k * base.pump.piston_mass_kg)
    assert big.pump.dead_volume_m3 == pytest.approx(k * k * base.pump.dead_volume_m3)
    for key in PER_CIRCUMFERENCE + PER_AREA:
        assert _value(DOC, key) > 0.0, key


def _reading_designs(name):
    """Return {reading: overrides} of the recommended design or a Table 2 row, as swept."""
    if name == 'recommended':
        return {r: design_overrides(DOC, RECOMMENDED, r) for r in READINGS}
    return {r: [d for d in table2(doc=DOC, reading=r)[1] if d['name'] == name][0]['overrides']
            for r in READINGS}


@pytest.mark.parametrize('name', ['recommended', 'simulation 8'])
def test_the_as_computed_reading_moves_no_parameter_only_its_slip(name):
    """The as-computed design is the paper reading's, its packed vector only the slip apart."""
    over = _reading_designs(name)
    assert over['as-computed'] == over['paper']
    packed = {}
    for reading, overrides in over.items():
        prm = pack(ToolParams.from_mapping(apply_overrides(DOC, overrides)), CONNECTOR)
        slip = reading_slip(DOC, reading)
        packed[reading] = slip.apply(prm) if slip is not None else prm
    differ = np.flatnonzero(packed['as-computed'] != packed['paper'])
    assert differ.tolist() == [P.SLIP_CAM_AREA]
    assert packed['paper'][P.SLIP_CAM_AREA] == 0.0
    # the cam torque keeps the piston of the tool as it is: the design's piston area is
    # (d / 6.693 mm)^2 times it (Table 2: 9.195 mm for simulation 8, 10.287 mm recommended)
    assert packed['as-computed'][P.SLIP_CAM_AREA] == pytest.approx(
        ToolParams.from_mapping(DOC).pump.piston_area_m2, rel=1e-12)
    diameter_m = dict(over['as-computed'])['pump.piston_diameter_m']
    assert diameter_m == {'recommended': 10.287e-3, 'simulation 8': 9.195e-3}[name]
    assert packed['as-computed'][P.A_P] == pytest.approx(
        (diameter_m / 6.693e-3) ** 2 * packed['as-computed'][P.SLIP_CAM_AREA], rel=1e-12)
    # the physical reading moves the losses: more than the flag apart
    assert np.count_nonzero(packed['physical'] != packed['paper']) > 1


def test_table2_designs_and_bad_scaling():
    _, designs, _ = table2(doc=DOC, reading='paper')
    assert len(designs) == 11
    with pytest.raises(ParamError, match='reading must be one of'):
        design_overrides(DOC, BIG, 'other')
