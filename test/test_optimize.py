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

"""optimize: constraints, the Pareto front, its outputs and its user errors."""

import csv
import json
import math

from crimp_twin.cli import optimize as optimize_cli
from crimp_twin.config import default_params_file, read_yaml
from crimp_twin.model.params import ToolParams
from crimp_twin.optimize import (Budget, efficiency_of_ratio, motor_torque_nm, PAPER_DESIGN,
                                 pareto, parse_vary, TORQUE_TOLERANCE)
import pytest


def test_pareto_keeps_exactly_the_non_dominated_designs():
    rows = [{'energy_j': e, 'crimp_time_s': t} for e, t in
            [(3.0, 1.0), (1.0, 3.0), (2.0, 2.0), (2.5, 2.5), (1.5, 3.5), (3.0, 0.5)]]
    front = [rows[i] for i in pareto(rows)]
    pairs = [(r['energy_j'], r['crimp_time_s']) for r in front]
    assert pairs == [(1.0, 3.0), (2.0, 2.0), (3.0, 0.5)]


def test_eq22_torque_budget_and_efficiency_of_the_paper_design():
    tool = ToolParams.from_mapping(read_yaml(default_params_file()))
    # Eq. 22 as is: pi d^2 p e / (4 R)
    d, e, r = 6.693e-3, tool.pump.eccentric_m, 10.587
    assert motor_torque_nm(tool) == pytest.approx(math.pi * d * d * 690e5 * e / (4 * r))
    budget = Budget(r, d)
    assert budget.extra(r, d) == (0.0, 0.0)
    length, mass = budget.extra(PAPER_DESIGN['gear.ratio'], PAPER_DESIGN['pump.piston_diameter_m'])
    assert length == pytest.approx(10.0) and mass == pytest.approx(0.15)
    assert efficiency_of_ratio(25.0) == pytest.approx(0.90)
    assert efficiency_of_ratio(10.587) == pytest.approx(0.96)
    assert 0.92 > efficiency_of_ratio(22.5) > 0.90


def test_optimize_front_is_confirmed_by_the_full_model_and_meets_the_constraints(tmp_path):
    js, cs, png = tmp_path / 'o.json', tmp_path / 'o.csv', tmp_path / 'o.png'
    rc = optimize_cli.main(['--points', '4', '--jobs', '1', '--vary', 'gear.ratio=10:14',
                            '--vary', 'pump.piston_diameter_m=0.0066:0.0080',
                            '--json', str(js), '--csv', str(cs), '--plot', str(png), '--quiet'])
    res = json.loads(js.read_text())
    assert rc == 0 and res['front'] and res['best_energy'] is not None
    limit = res['constraints']
    for r in res['front'] + [res['best_energy']]:
        assert set(r['parameters']) >= {'gear.ratio', 'pump.piston_diameter_m'}
        assert r['completed'] and not r['violates']
        assert r['crimp_time_s'] <= res['as_is']['crimp_time_s']
        assert r['motor_torque_nm'] <= res['as_is']['motor_torque_nm'] * (1 + TORQUE_TOLERANCE)
        assert r['extra_length_mm'] <= limit['extra_length_mm'] + 1e-9
        # the full model's figures, with the screening's beside them
        assert r['reduced']['energy_j'] == pytest.approx(r['energy_j'], rel=0.02)
    # the front is non-dominated and sorted by energy; best_energy is its first point
    es = [r['energy_j'] for r in res['front']]
    ts = [r['crimp_time_s'] for r in res['front']]
    assert es == sorted(es) and ts == sorted(ts, reverse=True)
    assert res['best_energy']['energy_j'] == es[0]
    # the paper's design is reported with the constraints it violates
    assert res['paper_design']['parameters']['gear.ratio'] == 25.0
    assert isinstance(res['paper_design']['violates'], list)
    with open(cs, newline='') as fh:
        assert len(list(csv.DictReader(fh))) == len(res['front'])
    assert png.stat().st_size > 1000


@pytest.mark.parametrize('argv,match', [
    (['--vary', 'gear.ratio'], 'expected KEY=LO:HI'),
    (['--vary', 'gear.ratio=3:1'], 'LO < HI'),
    (['--vary', 'gear.nope=1:2'], "unknown parameter path 'gear.nope'"),
    (['--connector', 'nope'], "unknown connector 'nope'"),
    (['--points', '1'], 'at least 2'),
    # refused at once, before any design runs (issue 19)
    (['--points', '1000000'], '--points 1000000 on 2 parameters (1000000^2): 1000000000000 '
     'designs, '
     'more than the 10000 a sweep allows'),
    (['--points', '101'], '10201 designs, more than the 10000'),
    (['--vary', 'gear.ratio=0:1e308'], '--vary gear.ratio=0:1e+308: gear.ratio: must be > 0'),
    (['--vary', 'pump.piston_diameter_m=0.005:1e308'],
     '--vary pump.piston_diameter_m=0.005:1e+308: pump.piston_diameter_m: must be 0 or of '
     'magnitude 1e-30 to 1e+30'),
])
def test_optimize_user_errors(argv, match, capsys):
    assert optimize_cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1


def test_parse_vary_defaults_to_the_papers_pair():
    assert [k for k, _, _ in parse_vary([])] == ['gear.ratio', 'pump.piston_diameter_m']


def test_screened_designs_outside_the_reduced_validity_are_screened_with_the_full_model(capsys):
    """A weak motor on a nearly flat pack stalls on each stroke: the full model screens it."""
    assert optimize_cli.main(['--points', '3', '--jobs', '1', '--set',
                              'battery.nominal_voltage_v=15', '--vary',
                              'motor.resistance_ohm=0.15:0.4', '--json', '-']) == 0
    res = json.loads(capsys.readouterr().out)
    by_name = {r['name']: r for r in res['screened']}
    assert res['screened_full'] and 'near stall' in res['screened_full_reason']
    for name, r in by_name.items():
        assert (r['model'] == 'full') == (name in res['screened_full'])
        assert (r['fallback'] is None) == (r['model'] == 'reduced')
    line = optimize_cli.format_result(res).splitlines()[-1]
    assert "outside the reduced model's validity were screened with the full model" in line
