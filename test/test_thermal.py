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

"""The thermal model: Walther viscosity, the tool at a temperature, the exact network."""

import copy
import math

from crimp_twin.config import (config_dir, DEFAULT_THERMAL_FILE, load_pack, load_thermal,
                               load_tool, read_yaml)
from crimp_twin.model import thermal as th
from crimp_twin.model.params import ParamError
import numpy as np
import pytest
from scipy.integrate import solve_ivp

# ISO VG 32 (the table, ASTM D341 data of the grade)
VG32 = {0.0: 336.0, 20.0: 86.0, 40.0: 32.0, 60.0: 15.0}


def thermal_doc():
    return read_yaml('%s/%s' % (config_dir(), DEFAULT_THERMAL_FILE))


def test_walther_law_through_the_grade_table_and_the_calibration_viscosity():
    oil = load_thermal().oil
    for t_c, nu in VG32.items():
        assert oil.viscosity_cst(t_c) == pytest.approx(nu, rel=0.01)
    # the calibration's oil sits inside the leakage bound's basis, 0.02-0.05 Pa s
    mu = oil.viscosity_pa_s(oil.calibration_temperature_c)
    assert 0.02 < mu < 0.05
    # warming from 25 to 60 degC multiplies laminar leakage by about four (the issue)
    assert 3.5 < oil.viscosity_cst(25.0) / oil.viscosity_cst(60.0) < 4.5
    # Walther is monotone: colder is thicker everywhere in the range
    ts = np.linspace(oil.temperature_min_c, oil.temperature_max_c, 50)
    assert np.all(np.diff([oil.viscosity_cst(t) for t in ts]) < 0)


def test_the_tool_at_its_calibration_temperatures_is_the_packaged_tool():
    tool, thermal = load_tool(), load_thermal()
    share = load_pack('cp2.0').lumped_share_ohm()
    same = th.adjusted(tool, thermal, thermal.motor.calibration_temperature_c,
                       thermal.oil.calibration_temperature_c, share)
    assert same.motor.resistance_ohm == pytest.approx(tool.motor.resistance_ohm, rel=1e-12)
    assert same.pump == tool.pump


def test_copper_coefficient_on_the_motor_share_and_viscosity_on_leakage_and_damping():
    tool, thermal = load_tool(), load_thermal()
    share = 0.05
    t_cal = thermal.oil.calibration_temperature_c
    warm = th.adjusted(tool, thermal, thermal.motor.calibration_temperature_c + 10.0, t_cal,
                       share)
    own = tool.motor.resistance_ohm - share
    assert warm.motor.resistance_ohm - share == pytest.approx(own * (1 + 10 * 0.00393))
    cold = th.adjusted(tool, thermal, thermal.motor.calibration_temperature_c, 20.0, share)
    ratio = VG32[20.0] / thermal.oil.viscosity_cst(t_cal)
    pu, pc = tool.pump, cold.pump
    assert (pc.leakage_conductance_per_circumference_m2_per_pa_s * ratio
            == pytest.approx(pu.leakage_conductance_per_circumference_m2_per_pa_s, rel=0.01))
    assert (pc.piston_damping_per_circumference_n_s_per_m2
            == pytest.approx(pu.piston_damping_per_circumference_n_s_per_m2 * ratio, rel=0.01))


def test_network_exact_against_a_fine_numerical_integration():
    thermal = load_thermal()
    net = th.Network(thermal, 10)
    rng = np.random.default_rng(3)
    t0 = 25.0 + 20.0 * rng.random(net.n)
    q = 30.0 * rng.random(net.n)
    amb = 10.0

    def f(_, temps):
        return net.a @ temps + (net.g_amb * amb + q) / net.cap

    ref = solve_ivp(f, (0.0, 900.0), t0, method='Radau', rtol=1e-10, atol=1e-10).y[:, -1]
    assert np.allclose(net.advance(t0, 900.0, amb, q), ref, atol=1e-6)
    # a rest in one step equals the same rest in many (the semigroup of an exact solution)
    many = t0
    for _ in range(9):
        many = net.advance(many, 100.0, amb, q)
    assert np.allclose(many, net.advance(t0, 900.0, amb, q), atol=1e-9)


def test_single_node_analytic_and_steady_energy_balance():
    thermal = load_thermal()
    net = th.Network(thermal, 1)
    o = thermal.oil
    q = np.zeros(net.n)
    q[th.OIL] = 50.0
    temps = np.full(net.n, 20.0)
    t = 300.0
    want = 20.0 + 50.0 / o.to_ambient_w_per_k * (
        1.0 - math.exp(-t * o.to_ambient_w_per_k / o.heat_capacity_j_per_k))
    assert net.advance(temps, t, 20.0, q)[th.OIL] == pytest.approx(want, rel=1e-12)
    q[th.W] = 20.0
    steady = net.steady(20.0, q)
    assert np.sum(net.g_amb * (steady - 20.0)) == pytest.approx(q.sum(), rel=1e-12)
    # minutes, not milliseconds: what lets the thermal states move per crimp
    taus = net.time_constants_s()
    assert taus[0] > 10.0 and taus[-1] > 300.0


def test_cell_heat_shares_series_and_parallel():
    assert np.allclose(th.cell_heat_shares([0.02] * 5, 1), 0.2)
    # two cells in parallel, R0 2:1: currents 1:2, heats 2 x 1 : 1 x 4
    s = th.cell_heat_shares([0.04, 0.02] * 5, 2)
    assert s[1] / s[0] == pytest.approx(2.0)
    assert s.sum() == pytest.approx(1.0)


@pytest.mark.parametrize('edit, match', [
    (lambda d: d['oil']['table_viscosity_cst'].update(value=[336, 86, 90, 15]),
     'must fall strictly'),
    (lambda d: d.pop('cell'), 'cell: missing section'),
    (lambda d: d['motor']['winding_heat_capacity_j_per_k'].update(value=-1.0),
     'winding_heat_capacity_j_per_k: must be > 0'),
    (lambda d: d['oil']['calibration_temperature_c'].update(value=95.0), 'within the oil'),
])
def test_bad_thermal_files_are_refused_with_the_field(edit, match):
    d = copy.deepcopy(thermal_doc())
    edit(d)
    with pytest.raises(ParamError, match=match):
        th.ThermalParams.from_mapping(d)


def test_oil_outside_its_data_is_refused():
    with pytest.raises(ParamError, match='outside the oil data'):
        th.adjusted(load_tool(), load_thermal(), 25.0, 95.0)
