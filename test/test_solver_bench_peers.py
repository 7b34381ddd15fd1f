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

"""bench/solver_bench.py's peers (LSODA, CVODE) solve the twin's hybrid valve model."""

from crimp_twin.config import load_tool
from crimp_twin.model import integrator
from crimp_twin.model.check_valve import FREE, SEATED
from crimp_twin.model.rhs import valve_regions
from crimp_twin.model.states import P, S, V
from helpers import module_at
import numpy as np
import pytest

SEGMENT_S = 0.1     # a few pump strokes: 12 valve events


@pytest.fixture(scope='module')
def sb():
    return module_at('bench/solver_bench.py', 'solver_bench')


@pytest.fixture(scope='module')
def tool():
    return load_tool()


def test_an_impact_short_of_the_seat_by_round_off_lands_the_ball(sb, tool):
    model = sb._callbacks(tool)
    x = sb.initial_state(tool)
    x[S.XB_IN] = 1e-18      # a root finder's crossing, on the near side
    x[S.VB_IN] = -0.01
    model.lock((FREE, SEATED))
    y, regions = model.transition(x, [(0, integrator.EV_SEAT)])
    assert y[S.XB_IN] == 0.0 and y[S.VB_IN] == 0.0
    assert x[S.XB_IN] == 1e-18      # on a copy
    assert regions == tuple(valve_regions(y, model.prm)) == (SEATED, SEATED)
    assert model.count['events'] == 1


def test_a_release_within_round_off_of_zero_margin_sets_the_ball_free(sb, tool):
    model = sb._callbacks(tool)
    prm = model.prm
    b = P.VALVE_IN
    x = sb.initial_state(tool)
    # the inlet's seat margin within round-off of zero, not positive: valve_regions holds it
    x[S.P_PUMP] = prm[P.P_OR] - prm[b + V.K_CV] * prm[b + V.X_CV] / prm[b + V.APB_SEAT]
    x[S.P_PUMP] += 1e-9 * abs(x[S.P_PUMP])
    assert valve_regions(x, prm)[0] == SEATED
    model.lock((SEATED, SEATED))
    y, regions = model.transition(x, [(0, integrator.EV_LEAVE_SEAT)])
    assert regions[0] == FREE
    assert np.array_equal(y, x)     # a release moves nothing


@pytest.mark.parametrize('peer', ['_lsoda', '_cvode'])
def test_the_peers_meet_the_twins_events_and_energy(sb, tool, peer):
    if peer == '_cvode':
        pytest.importorskip('sksundae')
    ref = sb._twin(tool, SEGMENT_S, rtol=sb.TIGHT)
    twin = sb._twin(tool, SEGMENT_S)
    res = getattr(sb, peer)(tool, SEGMENT_S)
    assert res['success']
    assert twin['valve_events'] > 0
    assert res['valve_events'] == twin['valve_events'] == ref['valve_events']
    assert res['restarts'] == res['valve_events']
    assert abs(res['energy_j'] / ref['energy_j'] - 1.0) < 1e-3
