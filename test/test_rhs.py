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

"""Assembled right-hand side (Eq. 17): exact Jacobian, no NaN or inf from valid states."""

from crimp_twin.model import rhs
from crimp_twin.model.reading import NONE, Slip
from crimp_twin.model.simulate import InputSchedule, simulate
from crimp_twin.model.states import P, S
from helpers import assert_jacobian_matches, packed, tool
import numpy as np
import pytest


N_PICKS = 6  # the states() fixture's picks


@pytest.fixture(scope='module')
def states():
    """States along a crimp and a retraction: rest, free travel, high pressure, return."""
    t = tool()
    res = simulate(t, '750mcm_cu_splice', InputSchedule.constant(trigger=True), 20.0,
                   stop_after_cutoff=0.05)
    picks = [0, 50, 700, res.t.size // 2, res.t.size - 120, res.t.size - 1]
    assert len(picks) == N_PICKS
    return [res.x[k].copy() for k in picks]


@pytest.mark.parametrize('k', range(N_PICKS))
@pytest.mark.parametrize('u', [(1.0, 18.0, 0.0), (0.0, 0.0, 1.0)])
def test_analytic_jacobian_matches_finite_differences(k, u, states):
    assert_jacobian_matches(packed(), states[k], np.array(u))


@pytest.mark.parametrize('k', [2, 3, 4])
def test_as_computed_slip_jacobian_matches_finite_differences(k, states):
    """The as-computed flag (reading.py): its rows of the Jacobian, as the bench flags'."""
    prm = Slip.as_computed(0.6 * tool().pump.piston_diameter_m).apply(packed())
    assert_jacobian_matches(prm, states[k], np.array([1.0, 18.0, 0.0]))
    # the flag reaches the cam torque: the speed row's pressure term shrinks with the area
    plain = rhs.jacobian(0.0, states[k], np.array([1.0, 18.0, 0.0]), packed())
    slipped = rhs.jacobian(0.0, states[k], np.array([1.0, 18.0, 0.0]), prm)
    assert abs(slipped[S.OMEGA_M, S.P_PUMP]) < 0.5 * abs(plain[S.OMEGA_M, S.P_PUMP])


def test_the_slip_is_zero_for_the_tool_and_its_own_area_changes_nothing(states):
    prm = packed()
    assert prm[P.SLIP_CAM_AREA] == 0.0
    assert np.array_equal(NONE.apply(prm.copy()), prm)
    own = Slip.as_computed(tool().pump.piston_diameter_m).apply(prm.copy())
    u = np.array([1.0, 18.0, 0.0])
    for x in states:
        assert np.array_equal(rhs.rhs(0.0, x, u, own), rhs.rhs(0.0, x, u, prm))
    with pytest.raises(ValueError, match='piston area'):
        Slip(-1.0)
    with pytest.raises(ValueError, match='piston diameter'):
        Slip.as_computed(0.0)


def test_rhs_checks_its_arguments(states):
    prm = packed()
    with pytest.raises(ValueError, match='state must have shape'):
        rhs.rhs(0.0, np.zeros(3), np.zeros(3), prm)
    with pytest.raises(ValueError, match='input must have shape'):
        rhs.rhs(0.0, states[0], np.zeros(2), prm)


def test_no_nan_from_random_reachable_states():
    """States within physical ranges, any voltage 0-21 V, motor on or off, valve open."""
    prm = packed()
    rng = np.random.default_rng(7)
    lo = np.array([-50, -1e4, -200, -1.0e5, -1e-4, -5, -1e-4, -5, -1.0e5, -1e-4, -1, 0, 0, 0])
    hi = np.array([150, 1e4, 2500, 7.5e7, 8e-4, 5, 8e-4, 5, 7.5e7, 0.043, 1, 1e4, 1e3, 1e5])
    for _ in range(3000):
        x = lo + (hi - lo) * rng.random(lo.size)
        u = np.array([float(rng.random() < 0.5), 21.0 * rng.random(), float(rng.random() < 0.3)])
        f = rhs.rhs(0.0, x, u, prm)
        j = rhs.jacobian(0.0, x, u, prm)
        assert np.all(np.isfinite(f)) and np.all(np.isfinite(j))


@pytest.mark.parametrize('volts', [0.0, 3.0, 21.0])
def test_runs_stay_finite_at_any_battery_voltage(volts):
    res = simulate(tool(), '750mcm_cu_splice',
                   InputSchedule.constant(trigger=True, voltage_v=volts), 1.0)
    assert np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.y))
    if volts == 0.0:
        assert res.x[-1, S.ENERGY] == 0.0
