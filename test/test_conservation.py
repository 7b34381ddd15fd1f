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

"""Conservation: oil volume (pump outflow = swept volume + compression) and energy."""

from crimp_twin.config import default_params_file, read_yaml
from crimp_twin.model import fluid
from crimp_twin.model.crimp import BUDGET_CLOSURE_PCT, BUDGET_ITEMS, run_crimp
from crimp_twin.model.states import P, S, Y
from helpers import CONNECTOR, packed, tool
import numpy as np
import pytest


@pytest.fixture(scope='module')
def crimp():
    return run_crimp(tool(), CONNECTOR)


def test_cylinder_volume_balance(crimp):
    """Check int Q_out dt = A_r (x_end - x_0) + int V_c dp_c / beta(p_c)."""
    summary, res = crimp
    prm = packed()
    t = res.t
    q_in = np.trapezoid(res.y[:, Y.Q_OUTLET] - res.y[:, Y.Q_RETURN], t)
    swept = prm[P.A_R] * (res.x[-1, S.X_RAM] - res.x[0, S.X_RAM])
    p = res.x[:, S.P_CYL]
    vol = prm[P.V_CO] + prm[P.A_R] * res.x[:, S.X_RAM]
    beta = np.array([fluid.bulk_modulus(pk, prm)[0] for pk in p])
    g = vol / beta
    compression = np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(p))
    assert compression > 0.02 * swept          # air and oil compliance matter here
    assert q_in == pytest.approx(swept + compression, rel=0.01)


def test_pump_chamber_volume_balance():
    """
    Check int (Q_in - Q_out) dt = int V_p dp_p / beta(p_p) + V_p(end) - V_p(0).

    Volume flows are not conserved through the pump: oil drawn at reservoir pressure is
    delivered compressed (air and liquid), a loss of several per cent at 690 bar.  The
    pump pressure swings every stroke, so this runs with 10 kHz output.
    """
    over = ('electronics.sample_period_s=1e-4', 'solver.output_period_s=1e-4')
    summary, res = run_crimp(tool(*over), CONNECTOR, cutoff_pressure_pa=300e5)
    prm = packed(*over)
    t = res.t
    net = np.trapezoid(res.y[:, Y.Q_INLET] - res.y[:, Y.Q_OUTLET] - res.y[:, Y.Q_LEAK], t)
    p = res.x[:, S.P_PUMP]
    theta_s = res.x[:, S.THETA_M] / prm[P.R_GT]
    vol = prm[P.V_PO] + prm[P.A_P] * prm[P.ECC] * (1.0 + np.cos(theta_s))
    beta = np.array([fluid.bulk_modulus(pk, prm)[0] for pk in p])
    g = vol / beta
    compression = np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(p))
    drawn = np.trapezoid(res.y[:, Y.Q_INLET], t)
    assert net > 0.02 * drawn               # the compression loss is real
    assert net == pytest.approx(compression + vol[-1] - vol[0], rel=0.03)


def test_energy_balance(crimp):
    """Electrical energy >= work on the connector + every modelled loss."""
    summary, _ = crimp
    loss = summary.losses_j
    accounted = (loss['application_work_j'] + loss['piston_damping_j'] + loss['gear_j']
                 + loss['ram_damping_j'] + loss['motor_damping_j'] + loss['seal_friction_j']
                 + loss['leakage_j'])
    assert summary.energy_j >= loss['shaft_work_j'] >= accounted
    assert loss['application_work_j'] > 0.2 * summary.energy_j
    # the shaft work is accounted for, up to valve throttling and compression losses
    assert accounted > 0.85 * loss['shaft_work_j']


def _assert_closes(budget, energy_j):
    assert budget['electrical_j'] == pytest.approx(energy_j, rel=1e-12)
    assert sum(budget[k] for k, _ in BUDGET_ITEMS) == pytest.approx(budget['sum_j'])
    assert abs(budget['closure_pct']) < BUDGET_CLOSURE_PCT


def test_energy_budget_of_the_tool_as_is_closes(crimp):
    """Each item from its own power; the items sum to the integrator's electrical energy."""
    summary, _ = crimp
    b = summary.energy_budget
    _assert_closes(b, summary.energy_j)
    for key, _ in BUDGET_ITEMS:
        if key not in ('other_j', 'as_computed_slip_j'):
            assert b[key] > 0.0, key
    assert b['as_computed_slip_j'] == 0.0
    assert abs(b['other_j']) < 1e-3 * summary.energy_j
    assert b['connector_work_j'] == pytest.approx(summary.losses_j['application_work_j'])
    # the lower bound: what reaches the cylinder, through the gear efficiency alone
    assert b['delivered_at_cylinder_j'] > b['connector_work_j']
    assert b['lower_bound_j'] == pytest.approx(b['delivered_at_cylinder_j'] / 0.96, rel=1e-9)
    assert b['connector_work_j'] < b['lower_bound_j'] < summary.energy_j


@pytest.mark.parametrize('reading', ['physical', 'paper', 'as-computed'])
def test_energy_budget_closes_for_every_table2_design(reading):
    """Table 2 (simulation 1 runs to the time limit without a cutoff) under each reading."""
    from crimp_twin.config import apply_overrides
    from crimp_twin.sweep import run_sweep, table2
    # simulation 1 (ratio 0.5) never cuts off: a 15 s limit instead of 60 s ends it four
    # times sooner and leaves every other design as it is (the slowest cuts off at 12.5 s)
    doc = apply_overrides(read_yaml(default_params_file()), [('solver.time_limit_s', 15.0)])
    connector, designs, _ = table2(doc=doc, reading=reading)
    if reading != 'physical':  # the other readings at the recommended design
        designs = [d for d in designs if d['name'] == 'simulation 9']
    rows = run_sweep(doc, connector, designs, jobs=1)
    for row in rows:
        assert not row['error'], row['error']
        _assert_closes(row['energy_budget'], row['energy_j'])
        slip = row['energy_budget']['as_computed_slip_j']
        assert (slip < -0.1 * row['energy_j']) if reading == 'as-computed' else slip == 0.0
