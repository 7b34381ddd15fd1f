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
from crimp_twin.model.states import N_STATES, P, S, V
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


# --- the compiled peers (bench/compiled_peers.py): numbalsoda and diffrax ---------------

PEER_SEGMENT_S = 1.0


@pytest.fixture(scope='module')
def cpeers():
    return module_at('bench/compiled_peers.py', 'compiled_peers')


def _agree(res, twin, ref, rtol):
    """Assert a peer and the twin each within their tolerance of the tight reference."""
    assert res['success']
    assert res['valve_events'] == pytest.approx(ref['valve_events'], abs=4)
    # the energy is an integral over the segment: each solver's error a small multiple
    # of its rtol (the twin's is 2.9e-7 at 5e-4, bench/results.json; LSODA's 9e-4)
    e_ref = ref['energy_j']
    for e in (res['final_state'][S.ENERGY], twin['energy_j']):
        assert abs(e / e_ref - 1.0) < 5.0 * rtol
    # the ram's path, sample by sample, within the twin's absolute tolerance scale of
    # the stroke
    err = np.nanmax(np.abs(res['x'][:, S.X_RAM] - ref['x'][:, S.X_RAM])) / ref['stroke_m']
    assert err < 5.0 * rtol


@pytest.fixture(scope='module')
def reference_1s(sb, tool):
    from crimp_twin.model.simulate import InputSchedule, simulate
    sched = InputSchedule.constant(voltage_v=tool.battery.nominal_voltage_v)
    res = simulate(tool, sb.CONNECTOR, sched, PEER_SEGMENT_S, rtol=1e-9, atol_scale=1e-9)
    return {'x': res.x, 'energy_j': float(res.final_state[S.ENERGY]),
            'valve_events': res.stats['valve_events'], 'stroke_m': tool.cylinder.stroke_m}


@pytest.mark.parametrize('peer', ['numbalsoda', pytest.param('diffrax', marks=pytest.mark.slow)])
def test_the_compiled_peers_and_the_twin_agree_on_a_1s_segment(sb, cpeers, tool, reference_1s,
                                                               peer):
    why = getattr(cpeers, peer + '_missing')()
    if why:
        pytest.skip(why)
    rtol = tool.solver.rtol
    twin = sb._twin(tool, PEER_SEGMENT_S)
    if peer == 'numbalsoda':
        res = cpeers.numbalsoda_solve(tool, PEER_SEGMENT_S)
    else:
        res = cpeers.diffrax_solve(tool, PEER_SEGMENT_S)
    assert res['x'].shape == reference_1s['x'].shape
    _agree(res, twin, reference_1s, rtol)


def test_the_jax_right_hand_side_is_the_kernels(cpeers, tool):
    """The kernels traced by JAX give the numba kernels' dx/dt in every region pair."""
    if cpeers.diffrax_missing():
        pytest.skip(cpeers.diffrax_missing())
    jnp = pytest.importorskip('jax.numpy')  # (a bench library: requirements-bench.txt)
    from crimp_twin.model.rhs import rhs_jac
    from crimp_twin.model.simulate import InputSchedule, simulate
    f, _, prm = cpeers.jax_rhs(tool)
    sched = InputSchedule.constant(voltage_v=tool.battery.nominal_voltage_v)
    run = simulate(tool, cpeers.CONNECTOR, sched, 0.3)
    for k in range(0, run.t.size, 50):
        for regions in [(a, b) for a in range(3) for b in range(3)]:
            want = np.empty(N_STATES)
            rhs_jac(run.x[k], cpeers._inputs(tool, regions), prm, want,
                    np.empty((N_STATES, N_STATES)), False)
            got = np.asarray(f(jnp.asarray(run.x[k]), jnp.asarray(regions)))
            # the ram's force balance cancels to 1e-9 of its terms: compare each row
            # against its own terms' scale, not its (possibly small) value
            scale = np.abs(want) + 1e-6 * np.max(np.abs(want))
            assert np.all(np.abs(got - want) <= 1e-6 * scale)


def test_docs_performance_is_rendered_from_the_bench_results():
    """docs/performance.md's generated block is bench/perf_doc.py's rendering of results."""
    import json
    doc = module_at('bench/perf_doc.py', 'perf_doc')
    with open(doc.RESULTS, encoding='utf-8') as fh:
        results = json.load(fh)
    with open(doc.DOC, encoding='utf-8') as fh:
        text = fh.read()
    block = doc.BEGIN + text.split(doc.BEGIN, 1)[1].split(doc.END, 1)[0] + doc.END
    assert block == doc.render(results)
    assert 'compiled_peers' in results and 'cost_against_work' in results
