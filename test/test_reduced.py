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

"""The reduced-order model against the full model, the pump rig and its own CLI keys."""

import json
import math

from crimp_twin.cli import crimp as crimp_cli
from crimp_twin.config import apply_overrides, default_params_file, read_yaml
from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR
from crimp_twin.model import reduced, rigs
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.params import pack, ToolParams
from crimp_twin.sweep import design_overrides, run_sweep
import numpy as np
import pytest


def _doc():
    return read_yaml(default_params_file())


def _tool(over=()):
    return ToolParams.from_mapping(apply_overrides(_doc(), list(over)))


RECOMMENDED = {'gear.ratio': 25.0, 'gear.efficiency': 0.90, 'pump.piston_diameter_m': 10.287e-3}


@pytest.mark.parametrize('name,over', [
    ('as is', []),
    ('Table 2 sim 9, paper scaling', design_overrides(_doc(), RECOMMENDED, 'paper')),
    ('Table 2 sim 9, physical scaling', design_overrides(_doc(), RECOMMENDED, 'physical')),
    ('eccentric +20 %', [('pump.eccentric_m', 0.002588 * 1.2)]),
    ('battery -20 %', [('battery.nominal_voltage_v', 18.0 * 0.8)]),
])
def test_reduced_model_is_within_2_percent_of_the_full_model(name, over):
    tool = _tool(over)
    full, _ = run_crimp(tool, CONNECTOR)
    red = reduced.run_crimp_reduced(tool, CONNECTOR)
    assert full.completed and red.completed
    assert red.energy_j == pytest.approx(full.energy_j, rel=0.02), name
    assert red.crimp_time_s == pytest.approx(full.crimp_time_s, rel=0.02), name
    assert red.ram_travel_m == pytest.approx(full.ram_travel_m, rel=0.02)
    assert red.mean_motor_torque_nm == pytest.approx(full.mean_motor_torque_nm, rel=0.03)
    assert 'validity' not in red.reason


@pytest.mark.parametrize('pressure_bar', [50.0, 300.0, 690.0])
def test_mean_flow_matches_the_pump_open_rig_of_the_full_model(pressure_bar):
    """The efficiencies come from the physics, and the full model's rig agrees."""
    tool = _tool()
    prm = pack(tool, CONNECTOR)
    p_hi, w_hi, _, _, table = reduced.tables(tool, prm)
    rig = rigs.pump_open(tool, [pressure_bar * 1e5], cam_speed_rad_s=190.0).rows[0]
    avg = np.zeros(reduced.N_TABLE)
    reduced.lookup(table, p_hi, w_hi, pressure_bar * 1e5, rig['cam_speed_rad_s'], avg,
                   reduced.N_TABLE)
    ideal = rigs.displacement_m3(tool) * rig['cam_speed_rad_s'] / (2.0 * math.pi)
    assert avg[reduced.T_FLOW] / ideal == pytest.approx(rig['volumetric_efficiency'], abs=0.01)
    # the dead volume and leakage cost more at higher pressure
    assert avg[reduced.T_FLOW] < ideal


def test_averages_have_the_physical_limits():
    tool = _tool()
    prm = pack(tool, CONNECTOR)
    p_hi, w_hi, _, _, table = reduced.tables(tool, prm)
    avg = np.zeros(reduced.N_TABLE)
    reduced.lookup(table, p_hi, w_hi, 0.0, 0.0, avg, reduced.N_TABLE)
    # at rest: no flow; the current is the standby current plus the valve springs' torque
    assert avg[reduced.T_FLOW] == pytest.approx(0.0, abs=1e-9)
    assert tool.motor.current_offset_a < avg[reduced.T_CURRENT] < tool.motor.current_offset_a + 0.1
    # at load the torque exceeds the ideal pump torque p V / (2 pi) / R_GT (losses)
    p, w = 400e5, 150.0
    reduced.lookup(table, p_hi, w_hi, p, w, avg, reduced.N_TABLE)
    ideal = p * rigs.displacement_m3(tool) / (2.0 * math.pi) / tool.gear.ratio
    assert ideal < avg[reduced.T_LOAD] < 1.3 * ideal
    # every loss power is positive
    for col in (reduced.T_GEAR, reduced.T_PISTON, reduced.T_SEAL, reduced.T_LEAK):
        assert avg[col] > 0.0


def test_low_gear_ratio_is_flagged_outside_validity():
    red = reduced.run_crimp_reduced(_tool([('gear.ratio', 5.0)]), CONNECTOR)
    assert 'outside the reduced model' in red.reason


def test_crimp_and_sweep_keys_are_unchanged(capsys):
    assert crimp_cli.main(['--json', '-', '--time-limit', '0.5']) == 0
    full = json.loads(capsys.readouterr().out)
    assert crimp_cli.main(['--json', '-', '--model', 'reduced']) == 0
    red = json.loads(capsys.readouterr().out)
    assert sorted(red) == sorted(full) and sorted(red['losses_j']) == sorted(full['losses_j'])
    assert red['completed'] and red['real_time_factor'] > 1.0
    doc = _doc()
    design = [{'name': 'as is', 'overrides': []}]
    doc['solver']['time_limit_s']['value'] = 0.5
    f = run_sweep(doc, CONNECTOR, design, jobs=1)[0]
    r = run_sweep(doc, CONNECTOR, design, jobs=1, model='reduced')[0]
    assert sorted(f) == sorted(r)


def test_plot_needs_the_full_model(capsys):
    assert crimp_cli.main(['--model', 'reduced', '--plot', 'x.png']) == 2
    assert 'use --model full' in capsys.readouterr().err


def test_the_reduced_model_has_the_same_horizon_bound(capsys):
    assert crimp_cli.main(['--model', 'reduced', '--time-limit', '1e9']) == 2
    err = capsys.readouterr().err.strip()
    assert 'longer than the 600 s' in err and len(err.splitlines()) == 1
