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

"""The reduced model's validity check against the full model, and what the commands do."""

import json
import os

from crimp_twin.cli import crimp as crimp_cli
from crimp_twin.config import apply_overrides, default_params_file, read_yaml
from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR
from crimp_twin.model import reduced
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.params import ToolParams
from crimp_twin.monitor.core import Monitor
from crimp_twin.sweep import random_designs, run_sweep
from helpers import script_module
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STUDY = os.path.join(ROOT, 'docs', 'reduced_validity.json')
# a stiff-winding tool on a nearly flat pack: the peak torque of each stroke stalls it
NEAR_STALL = [('motor.resistance_ohm', 0.4), ('battery.nominal_voltage_v', 15.0)]


def _doc():
    return read_yaml(default_params_file())


def _study():
    with open(STUDY, encoding='utf-8') as fh:
        return json.load(fh)


def _wrong(r, limit):
    return max(abs(r['energy_error_pct']), abs(r['time_error_pct'])) > limit


def _pick():
    """Designs of the committed study on both sides of each limit, nearest to it first."""
    rows = _study()['rows']
    limit = _study()['summary']['wrong_pct']
    valid = [r for r in rows if r['validity']['valid']]
    stall = [r for r in rows if not r['validity']['valid'] and _wrong(r, limit)
             and r['validity']['speed_dip'] <= reduced.MIN_SPEED_DIP]
    filling = [r for r in rows if not r['validity']['valid'] and _wrong(r, limit)
               and r['validity']['speed_dip'] > reduced.MIN_SPEED_DIP]

    def err(r):
        return max(abs(r['energy_error_pct']), abs(r['time_error_pct']))
    return [max(valid, key=err), max(valid, key=lambda r: -r['validity']['speed_dip']),
            min(stall, key=err), min(filling, key=err)]


@pytest.mark.parametrize('row', _pick(), ids=lambda r: r['name'])
def test_the_check_classifies_designs_as_the_full_models_error_says(row):
    """Both sides of the boundary, rerun with both models: valid exactly where right."""
    limit = _study()['summary']['wrong_pct']
    tool = ToolParams.from_mapping(apply_overrides(_doc(), list(row['overrides'].items())))
    full, _ = run_crimp(tool, CONNECTOR)
    red, check = reduced.reduced_crimp(tool, CONNECTOR)
    de = 100.0 * (red.energy_j / full.energy_j - 1.0)
    dt = 100.0 * (red.crimp_time_s / full.crimp_time_s - 1.0)
    assert check.valid == (max(abs(de), abs(dt)) <= limit)
    assert ("outside the reduced model's validity" in red.reason) == (not check.valid)
    # the committed study is what the code computes
    assert de == pytest.approx(row['energy_error_pct'], abs=1e-6)
    assert dt == pytest.approx(row['time_error_pct'], abs=1e-6)
    got = check.as_dict()
    assert got.pop('reasons') == row['validity']['reasons']
    assert got == pytest.approx({k: v for k, v in row['validity'].items() if k != 'reasons'})


def test_the_study_covers_thirty_designs_near_stall_included_and_no_valid_one_is_wrong():
    study = _study()
    s = study['summary']
    rv = script_module('reduced_validity')
    assert s == rv.summarise(study['rows'])
    assert s['designs'] >= 30 and s['valid_but_wrong'] == []
    assert s['causes'].get('near stall', 0) >= 3
    assert max(abs(s['worst_valid_energy_pct']), abs(s['worst_valid_time_pct'])) <= s['wrong_pct']
    # the draw is the seeded one of the script, inside every bound
    designs = random_designs(_doc(), 3, study['seed'])
    assert [d['name'] for d in designs] == [r['name'] for r in study['rows'][:3]]
    for d, r in zip(designs, study['rows']):
        assert dict(d['overrides']) == pytest.approx(r['overrides'])


def test_docs_reduced_holds_the_studys_table():
    make_docs = script_module('make_docs')
    with open(os.path.join(ROOT, 'docs', 'reduced.md'), encoding='utf-8') as fh:
        text = fh.read()
    block = text.split(make_docs.BEGIN, 1)[1].split(make_docs.END, 1)[0]
    assert block.strip() == '\n'.join(make_docs.reduced_validity_lines(_study())).strip()


def test_near_stall_is_named_and_the_stall_torque_is_the_motors():
    tool = ToolParams.from_mapping(apply_overrides(_doc(), NEAR_STALL))
    _, check = reduced.reduced_crimp(tool, CONNECTOR)
    assert not check.valid and check.reason.startswith('near stall')
    m = tool.motor
    stall = m.torque_constant_n_m_per_a * 15.0 / m.resistance_ohm
    eq22 = (tool.pump.piston_area_m2 * tool.electronics.cutoff_pressure_pa
            * tool.pump.eccentric_m / tool.gear.ratio / tool.gear.efficiency)
    assert check.eq22_torque_ratio == pytest.approx(eq22 / stall, rel=1e-9)
    # the peak load torque exceeds the Eq. 22 pressure torque (friction, damping)
    assert check.peak_torque_ratio > check.eq22_torque_ratio > 1.0


def test_crimp_falls_back_to_the_full_model_and_says_why_in_one_line(capsys):
    sets = sum((['--set', '%s=%g' % kv] for kv in NEAR_STALL[:1]), [])
    assert crimp_cli.main(['--model', 'reduced', '--voltage', '15', '--json', '-'] + sets) == 0
    out = capsys.readouterr()
    data = json.loads(out.out)
    err = out.err.strip().splitlines()
    assert len(err) == 1 and 'near stall' in err[0] and 'running the full model' in err[0]
    assert data['model'] == 'full' and data['fallback'].startswith('outside the reduced')
    tool = ToolParams.from_mapping(apply_overrides(_doc(), NEAR_STALL[:1]))
    full, _ = run_crimp(tool, CONNECTOR, voltage_v=15.0)
    assert data['energy_j'] == pytest.approx(full.energy_j, rel=1e-12)
    assert crimp_cli.main(['--model', 'reduced', '--json', '-']) == 0
    out = capsys.readouterr()
    data = json.loads(out.out)
    assert data['model'] == 'reduced' and data['fallback'] is None and out.err == ''


def test_a_reduced_sweep_falls_back_per_design_and_counts_them():
    doc = _doc()
    designs = [{'name': 'as is', 'overrides': []},
               {'name': 'near stall', 'overrides': NEAR_STALL}]
    notes = []
    rows = run_sweep(doc, CONNECTOR, designs, jobs=1, model='reduced', note=notes.append)
    assert [r['model'] for r in rows] == ['reduced', 'full']
    assert rows[0]['fallback'] is None and 'near stall' in rows[1]['fallback']
    assert any('1 of 2 designs outside' in n for n in notes)
    full = run_sweep(doc, CONNECTOR, designs[1:], jobs=1, model='full')[0]
    assert rows[1]['energy_j'] == full['energy_j']


def test_the_monitor_refuses_a_baseline_outside_the_validity():
    tool = ToolParams.from_mapping(apply_overrides(_doc(), NEAR_STALL))
    with pytest.raises(ValueError, match="outside the reduced model's validity"):
        Monitor(tool, CONNECTOR)
