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

"""
Integrator: the compiled fast path against references.

* tight tolerance (rtol 1e-9) against the default settings, full crimp: 0.5 % on crimp
  time and energy (issue: model core, item 7);
* an independent integrator (scipy Radau at rtol 1e-10) on the same right-hand side;
* the plain-Python reference path (the same kernels interpreted, NUMBA_DISABLE_JIT=1,
  in a subprocess) across a cutoff, a trigger release and a retraction;
* the plain-Python reference path step for step: the same steps, to the last bit, as
  the compiled one on a crimp (the whole as-is crimp in the slow suite), and the same
  books of the balls' landings;
* a landing books the ball's kinetic energy and its spring's change (against the energy
  of Eq. 13 before and after), and a ball let go from its stop lands with the analytic
  speed of the overdamped oscillator and books its 0.5 m v^2;
* the LU of the steps (unrolled on rhs.JAC_PATTERN) is the path taken on a crimp's
  Jacobians and agrees with the dense LU with partial pivoting, which takes a tiny pivot
  or an entry off the pattern; the unrolled LU current with its pattern, the pattern
  holding every entry rhs_jac writes.
"""

import ast
import inspect

from crimp_twin.config import load_pack
from crimp_twin.model import integrator, rhs, static_lu
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.simulate import initial_state, tolerances
from crimp_twin.model.simulate import InputSchedule, packed as simulate_packed, simulate
from crimp_twin.model.states import N_STATES, P, S
from helpers import (as_is_crimp, CONNECTOR, packed, run_python, script_module, tool,
                     within_paper)
import numpy as np
import pytest
from scipy.integrate import solve_ivp

SCENARIO = """
import json, sys
import numpy as np
from crimp_twin.config import load_tool
from crimp_twin.model.simulate import InputSchedule, simulate
tool = load_tool(overrides=['cylinder.stroke_m=0.001'])
sched = InputSchedule(np.array([0.0, 0.6, 0.65, 0.8]), np.array([1.0, 0.0, 0.0, 0.0]),
                      np.array([18.0, 18.0, 18.0, 17.0]), np.array([0.0, 0.0, 1.0, 0.0]))
r = simulate(tool, 'no_load', sched, 0.9, cutoff_pressure_pa=20e5, output_period_s=0.05)
json.dump({'cutoff': r.cutoff_time_s, 'final': r.final_state.tolist(), 'x': r.x.tolist(),
           'y': r.y.tolist(), 'motor_on': r.motor_on.tolist(), 'jit': __import__(
               'crimp_twin.model._jit', fromlist=['DISABLED']).DISABLED}, sys.stdout)
"""


def _run_scenario(pure, battery=False):
    text = SCENARIO
    if battery:
        # the pack in the loop (pack.py): its EMF and resistance, the physical current
        text = text.replace('output_period_s=0.05)',
                            'output_period_s=0.05, battery=__import__('
                            "'crimp_twin.config', fromlist=['load_pack']).load_pack('cp2.0'))")
    return run_python(text, pure=pure)


@pytest.mark.parametrize('battery', [False, True], ids=['ideal', 'pack'])
def test_plain_python_reference_path_agrees_with_compiled_path(battery):
    fast = _run_scenario(pure=False, battery=battery)
    ref = _run_scenario(pure=True, battery=battery)
    assert ref['jit'] is True and fast['jit'] is False
    assert fast['cutoff'] == pytest.approx(ref['cutoff'], abs=1.5e-3)
    assert fast['motor_on'] == ref['motor_on']            # same cutoff and release sequence
    _, typical = tolerances(tool(), atol_scale=1.0)
    xf, xr = np.array(fast['x']), np.array(ref['x'])
    assert np.all(np.abs(xf - xr) <= 1e-3 * typical + 1e-3 * np.abs(xr))
    assert fast['final'][S.ENERGY] == pytest.approx(ref['final'][S.ENERGY], rel=1e-3)
    assert np.allclose(np.array(fast['y']), np.array(ref['y']), rtol=1e-2, atol=1e-3)


STEPS = """
import json, sys
from crimp_twin.config import load_tool
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.simulate import InputSchedule, simulate
span = SPAN   # seconds of the crimp, or None: the whole as-is crimp
tool = load_tool()
if span is None:
    summary, r = run_crimp(tool, '750mcm_cu_splice')
    extra = {'crimp_time_s': summary.crimp_time_s, 'energy_j': summary.energy_j}
else:
    r, extra = simulate(tool, '750mcm_cu_splice', InputSchedule.constant(), span), {}
json.dump(dict(extra, stats=r.stats, t=r.t.tolist(), x=r.x.tolist(), jit=__import__(
    'crimp_twin.model._jit', fromlist=['DISABLED']).DISABLED,
    impacts=[r.ball_impacts_j, r.ball_impacts_kinetic_j]), sys.stdout)
"""


def _same_steps(span):
    """Run the crimp (or its first ``span`` seconds) compiled and as plain Python."""
    code = STEPS.replace('SPAN', repr(span))
    fast, ref = run_python(code, pure=False), run_python(code, pure=True)
    assert ref.pop('jit') is True and fast.pop('jit') is False
    # JSON keeps every double exactly (repr round-trips): equal means equal to the bit
    assert fast['stats'] == ref['stats']
    assert np.array_equal(np.array(fast.pop('x')), np.array(ref.pop('x')))
    assert fast == ref
    return fast


def test_plain_python_reference_path_takes_the_same_steps_to_the_bit():
    """The interpreted kernels are the reference: the compiled ones take the same steps."""
    out = _same_steps(0.5)
    assert out['stats']['valve_events'] > 0 and out['stats']['rejected'] > 0
    # and book the same landings, to the bit (the ball impacts of the energy budget)
    assert out['stats']['ball_landings'] > 0 and out['impacts'][1] > 0.0


@pytest.mark.slow
def test_plain_python_reference_path_takes_the_same_steps_on_the_as_is_crimp():
    out = _same_steps(None)
    assert out['stats']['dense_lu'] > 0         # the dense LU's fallbacks among them


def test_tight_tolerance_reference_agrees_on_crimp_time_and_energy():
    t = tool()
    default, _ = run_crimp(t, CONNECTOR)
    tight, _ = run_crimp(t, CONNECTOR, rtol=1e-9, atol_scale=1e-9)
    assert default.completed and tight.completed
    assert default.crimp_time_s == pytest.approx(tight.crimp_time_s, rel=5e-3)
    assert default.energy_j == pytest.approx(tight.energy_j, rel=5e-3)
    assert default.ram_force_at_cutoff_n == pytest.approx(tight.ram_force_at_cutoff_n, rel=5e-3)


def test_independent_integrator_agrees_on_free_running_segment():
    """Rodas4 at default settings against scipy's Radau (rtol 1e-10) with the same RHS."""
    t = tool()
    prm = packed()
    x0 = simulate(t, CONNECTOR, InputSchedule.constant(trigger=False), 0.001).final_state
    t_end = 0.25
    res = simulate(t, CONNECTOR, InputSchedule.constant(trigger=True, voltage_v=18.0), t_end,
                   x0=x0)
    u = np.array([1.0, 18.0, 0.0])
    f = np.empty(x0.size)
    jac = np.empty((x0.size, x0.size))

    def fun(_t, x):
        rhs.rhs_jac(x, u, prm, f, jac, False)
        return f.copy()

    def fjac(_t, x):
        rhs.rhs_jac(x, u, prm, f, jac, True)
        return jac.copy()

    _, typical = tolerances(t, atol_scale=1.0)
    ref = solve_ivp(fun, (0.0, t_end), x0, method='Radau', jac=fjac, rtol=1e-10,
                    atol=1e-10 * typical, max_step=1e-3)
    assert ref.success
    xr = ref.y[:, -1]
    xf = res.final_state
    for s, tol in ((S.OMEGA_M, 1e-3), (S.THETA_M, 1e-4), (S.P_CYL, 1e-3), (S.X_RAM, 1e-3),
                   (S.ENERGY, 1e-3)):
        assert xf[s] == pytest.approx(xr[s], rel=tol), S(s).name


def _factor_solve(work, jac, shift, b):
    """Factor shift I - jac as ``advance`` does and solve G x = b: (how, x or None)."""
    work.jac[:, :] = jac
    how = integrator.factor_g(work, shift)
    if how == integrator.SINGULAR:
        return how, None
    x = b.copy()
    integrator.solve_g(work, how, x)
    return how, x


def _dense_reference(g, b):
    """Solve G x = b with the dense LU with partial pivoting (the reference)."""
    lu = g.copy()
    piv = np.empty(b.size, np.int64)
    assert integrator.lu_factor(lu, piv)
    x = b.copy()
    integrator.lu_solve(lu, piv, x)
    return x


@pytest.mark.parametrize('battery', [False, True], ids=['ideal', 'pack'])
def test_pattern_lu_is_the_path_taken_and_agrees_with_the_dense_lu_on_crimp_jacobians(battery):
    """On a crimp's Jacobians G is factored on rhs.JAC_PATTERN and solves as the dense LU."""
    t = tool()
    prm = packed()
    cells = None
    if battery:
        cells = load_pack('cp2.0')
        prm = simulate_packed(t, CONNECTOR, battery=cells)[0]
    res = simulate(t, CONNECTOR, InputSchedule.constant(), 0.1, output_period_s=0.005,
                   battery=cells)
    work = integrator.make_work(N_STATES)
    rng = np.random.default_rng(1)
    u = np.array([1.0, 18.0, 0.0])
    solved = 0
    for x in res.x:
        jac = rhs.jacobian(0.0, x, u, prm)
        assert not static_lu.outside(jac.view(np.int64))
        for h in (1e-7, 1e-5, 1e-3):
            shift = 1.0 / (h * integrator.GAMMA)
            b = rng.standard_normal(x.size)
            g = shift * np.eye(x.size) - jac
            ref = _dense_reference(g, b)
            how, got = _factor_solve(work, jac, shift, b)
            assert how == integrator.STATIC
            assert np.allclose(got, ref, rtol=1e-6, atol=1e-9 * np.abs(ref).max())
            # backward stable: a residual of round-off size against |G| |x|
            assert np.all(np.abs(g @ got - b) <= 1e-12 * (np.abs(g) @ np.abs(got) + np.abs(b)))
            solved += 1
    assert solved > 50


def test_a_tiny_pivot_takes_the_dense_lu_and_a_non_finite_g_is_singular():
    rng = np.random.default_rng(4)
    work = integrator.make_work(N_STATES)
    jac = rng.standard_normal((N_STATES, N_STATES)) * rhs.JAC_MASK
    b = rng.standard_normal(N_STATES)
    shift = 10.0
    jac[0, 0] = shift                        # G[0, 0] = 0: the unpivoted LU cannot start
    how, x = _factor_solve(work, jac, shift, b)
    assert how == integrator.DENSE
    g = shift * np.eye(N_STATES) - jac
    assert np.allclose(g @ x, b)
    assert np.array_equal(x, _dense_reference(g, b))    # the same LU, the same solve
    jac[0, 0] = np.nan
    assert _factor_solve(work, jac, shift, b) == (integrator.SINGULAR, None)


def test_work_is_for_the_model_states_only():
    with pytest.raises(ValueError, match='N_STATES'):
        integrator.make_work(3)


def test_a_crimp_needs_the_dense_lu_on_few_steps():
    """The fallback is rare: the pattern LU is the path the crimp takes."""
    res = simulate(tool(), CONNECTOR, InputSchedule.constant(), 0.2)
    assert res.stats['dense_lu'] <= 0.01 * res.stats['steps']


def test_unrolled_lu_is_current_with_the_jacobian_pattern():
    assert script_module('make_static_lu').main(['--check']) == 0


def test_jacobian_pattern_holds_every_entry_rhs_jac_writes():
    """Every jac[S.A, S.B] = ... in rhs_jac is in rhs.JAC_PATTERN, and each entry is written."""
    tree = ast.parse(inspect.getsource(rhs.rhs_jac.py_func))
    written = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign):
            for target in node.targets:
                if (isinstance(target, ast.Subscript) and isinstance(target.value, ast.Name)
                        and target.value.id == 'jac' and isinstance(target.slice, ast.Tuple)):
                    idx = target.slice.elts
                    if all(isinstance(e, ast.Attribute) for e in idx):
                        written.add(tuple(int(S[e.attr]) for e in idx))
    pattern = {(row, int(col)) for row, cols in enumerate(rhs.JAC_PATTERN) for col in cols}
    assert written == pattern


def test_a_jacobian_entry_outside_the_pattern_takes_the_dense_lu():
    """A nonzero rhs.JAC_PATTERN lacks is not dropped: the dense LU solves that step."""
    work = integrator.make_work(N_STATES)
    rng = np.random.default_rng(3)
    jac = rng.standard_normal((N_STATES, N_STATES)) * rhs.JAC_MASK
    b = rng.standard_normal(N_STATES)
    assert _factor_solve(work, jac, 10.0, b)[0] == integrator.STATIC
    jac[S.I_F, S.ENERGY] = 0.5                       # not in row 1 of the pattern
    assert static_lu.outside(jac.view(np.int64))
    how, x = _factor_solve(work, jac, 10.0, b)
    assert how == integrator.DENSE
    assert np.allclose((10.0 * np.eye(N_STATES) - jac) @ x, b)


def test_outside_sees_every_entry_the_pattern_lacks_and_only_those():
    """One nonzero at each place of J in turn against rhs.JAC_MASK; -0.0 is a zero."""
    for i in range(N_STATES):
        for j in range(N_STATES):
            jac = np.zeros((N_STATES, N_STATES))
            jac[i, j] = 1e-300
            lacks = not rhs.JAC_MASK[i, j]      # the mask holds the diagonal
            assert static_lu.outside(jac.view(np.int64)) == lacks, (i, j)
            jac[i, j] = -0.0
            assert not static_lu.outside(jac.view(np.int64)), (i, j)


# -- valve events (check_valve: rigid seat and lift stop, plastic impacts) --------------

def test_event_fraction_finds_the_root_of_the_quadratic_and_falls_back_to_the_secant():
    # g(s) = -1 + 0.5 s + 2 s^2 on [0, 1]: g0 = -1, slope 0.5, g1 = 1.5; root 0.5884...
    root = (-0.5 + np.sqrt(0.25 + 8.0)) / 4.0
    assert integrator.event_fraction(-1.0, 0.5, 1.5) == pytest.approx(root, rel=1e-12)
    # a straight line: its root, whatever the slope argument says about curvature
    assert integrator.event_fraction(-1.0, 3.0, 2.0) == pytest.approx(1.0 / 3.0, rel=1e-9)
    # a start moving away from the event: the quadratic's root, past the secant's 0.5
    assert integrator.event_fraction(-1.0, -10.0, 1.0) == pytest.approx(
        (10.0 + np.sqrt(148.0)) / 24.0, rel=1e-12)
    assert integrator.event_fraction(0.0, 0.0, 1.0) == 0.0


def _books():
    return np.zeros(integrator.N_STATS, np.int64), np.zeros(integrator.N_BOOKS)


def _ball_energy(valve, x_b, v_b):
    """Mechanical energy of a ball of Eq. 13 [J]: kinetic plus its spring's."""
    return (0.5 * valve.ball_mass_kg * v_b ** 2
            + 0.5 * valve.spring_rate_n_per_m * (x_b + valve.spring_preload_m) ** 2)


def test_land_balls_puts_a_ball_past_its_seat_or_stop_on_it_at_rest():
    prm = packed()
    xmax = tool().outlet_valve.lift_max_m
    x = np.zeros(N_STATES)
    x[S.XB_IN], x[S.VB_IN] = -3e-9, -0.02
    x[S.XB_OUT], x[S.VB_OUT] = xmax + 1e-9, 0.05
    stats, books = _books()
    assert integrator.land_balls(x, prm, stats, books) == 2
    assert (x[S.XB_IN], x[S.VB_IN], x[S.XB_OUT], x[S.VB_OUT]) == (0.0, 0.0, xmax, 0.0)
    assert stats[integrator.ST_LANDINGS] == 2
    x[S.XB_OUT], x[S.VB_OUT] = 0.5 * xmax, 0.05
    booked = books.copy()
    assert integrator.land_balls(x, prm, stats, books) == 0 and x[S.VB_OUT] == 0.05
    assert stats[integrator.ST_LANDINGS] == 2 and np.array_equal(books, booked)


def test_a_landing_books_the_balls_kinetic_energy_and_its_springs_change():
    """
    The analytic limit: a landing takes 0.5 m_b v^2 and the spring energy of its move.

    Against the ball's energy before less after (an independent path: the difference of
    the two energies of Eq. 13, not the landing's own formula), per ball and both.
    """
    t = tool()
    prm = packed()
    xmax = t.outlet_valve.lift_max_m
    before = {'in': (-4e-9, -0.31), 'out': (xmax + 2e-9, 0.27)}
    x = np.zeros(N_STATES)
    x[S.XB_IN], x[S.VB_IN] = before['in']
    x[S.XB_OUT], x[S.VB_OUT] = before['out']
    stats, books = _books()
    integrator.land_balls(x, prm, stats, books)
    lost = (_ball_energy(t.inlet_valve, *before['in']) - _ball_energy(t.inlet_valve, 0.0, 0.0)
            + _ball_energy(t.outlet_valve, *before['out'])
            - _ball_energy(t.outlet_valve, xmax, 0.0))
    kinetic = (0.5 * t.inlet_valve.ball_mass_kg * 0.31 ** 2
               + 0.5 * t.outlet_valve.ball_mass_kg * 0.27 ** 2)
    assert books[integrator.B_IMPACT_KINETIC_J] == pytest.approx(kinetic, rel=1e-14)
    assert books[integrator.B_IMPACT_J] == pytest.approx(lost, rel=1e-10)
    # the spring's share: the seated ball pushed up 4 nm compresses its spring (a gain
    # of the ball's, negative), the ball past its stop moved back 2 nm relaxes it
    k_in, k_out = t.inlet_valve.spring_rate_n_per_m, t.outlet_valve.spring_rate_n_per_m
    spring = (-k_in * 4e-9 * t.inlet_valve.spring_preload_m
              + k_out * 2e-9 * (xmax + t.outlet_valve.spring_preload_m))
    assert books[integrator.B_IMPACT_J] - kinetic == pytest.approx(spring, rel=1e-5)


def _overdamped_landing(valve):
    """
    Return the time [s] and speed [m/s] of a ball let go at rest on its stop, landing.

    Free, with no pressure difference: m y'' + c y' + k y = 0, y = x_b + x_cv, from
    y = x_max + x_cv at rest to y = x_cv (its seat).
    """
    from scipy.optimize import brentq
    m, c, k = valve.ball_mass_kg, valve.damping_n_s_per_m, valve.spring_rate_n_per_m
    disc = np.sqrt(c * c - 4.0 * m * k)          # overdamped: two real roots
    r1, r2 = (-c + disc) / (2.0 * m), (-c - disc) / (2.0 * m)
    y0 = valve.lift_max_m + valve.spring_preload_m
    a, b = -r2 * y0 / (r1 - r2), r1 * y0 / (r1 - r2)

    def y(t):
        return a * np.exp(r1 * t) + b * np.exp(r2 * t)
    t_land = brentq(lambda t: y(t) - valve.spring_preload_m, 0.0, 1.0, xtol=1e-15)
    return t_land, r1 * a * np.exp(r1 * t_land) + r2 * b * np.exp(r2 * t_land)


def test_a_ball_let_go_from_its_stop_lands_with_the_analytic_speed_and_books_its_energy():
    """
    One ball, dropped: the integrator's books hold the overdamped oscillator's 0.5 m v^2.

    The tool at rest with the motor off and no pressure anywhere (the reservoir at gauge
    0): the outlet ball, put on its stop at rest, is free (its stop margin is the spring's
    force alone) and falls onto its seat under Eq. 13 with dp = 0, a linear oscillator.
    """
    t = tool()
    prm = packed()
    assert prm[P.P_OR] == 0.0
    valve = t.outlet_valve
    t_land, v_land = _overdamped_landing(valve)
    assert 1e-4 < t_land < 0.01 and v_land < 0.0
    rtol, atol = tolerances(t, rtol=1e-9, atol_scale=1e-5)
    x = initial_state(t)
    x[S.XB_OUT] = valve.lift_max_m
    stats = np.zeros(integrator.N_STATS, np.int64)
    w = integrator.make_work(N_STATES)
    u = np.array([0.0, 18.0, 0.0])      # motor off
    status, _ = integrator.advance(x, 0.0, 2.0 * t_land, u, prm, rtol, atol, 1e-7, 1e-3,
                                   stats, w)
    assert status == integrator.OK
    assert stats[integrator.ST_LANDINGS] == 1 and x[S.XB_OUT] == 0.0 and x[S.VB_OUT] == 0.0
    # the ram settles by nanometres on its rear stop (initial_state's contact is smoothed)
    # and the pressures with it, by some 15 Pa on both sides of the ball: 1 Pa across it
    # is 1.4e-5 of its 0.7 bar cracking pressure, no force on the ball at 1e-4
    assert abs(x[S.P_PUMP] - x[S.P_CYL]) < 1.0
    kinetic = 0.5 * valve.ball_mass_kg * v_land ** 2
    assert w.books[integrator.B_IMPACT_KINETIC_J] == pytest.approx(kinetic, rel=1e-4)
    # the ball ends within its event tolerance past the seat: the spring's share is nil
    assert w.books[integrator.B_IMPACT_J] == pytest.approx(kinetic, rel=1e-4)


def test_first_event_is_the_earliest_of_the_locked_regions_events():
    prm = packed()
    f = np.zeros(N_STATES)
    f[S.XB_IN] = f[S.XB_OUT] = -0.2         # both balls falling at 0.2 m/s
    x = np.zeros(N_STATES)
    x[S.XB_IN], x[S.XB_OUT] = 1e-5, 2e-5
    xnew = x.copy()
    xnew[S.XB_IN], xnew[S.XB_OUT] = -1e-5, -1e-5       # both free balls pass their seats
    free = 1
    j, kind, th, g = integrator.first_event(x, f, xnew, 1e-4, prm, free, free)
    assert (j, kind) == (0, integrator.EV_SEAT) and th == pytest.approx(0.5)
    assert g == pytest.approx(1e-5)
    # held balls have no seat event, only their release
    assert integrator.first_event(x, f, xnew, 1e-4, prm, 0, 0)[0] == -1


def test_a_crimp_keeps_every_ball_between_its_seat_and_stop_and_held_balls_still():
    t = tool()
    res = simulate(t, CONNECTOR, InputSchedule.constant(trigger=True), 3.0)
    assert res.stats['valve_events'] > 100
    for ix, xmax in ((S.XB_IN, t.inlet_valve.lift_max_m),
                     (S.XB_OUT, t.outlet_valve.lift_max_m)):
        lift, vel = res.x[:, ix], res.x[:, ix + 1]
        assert lift.min() >= 0.0 and lift.max() <= xmax
        held = lift == 0.0
        assert held.sum() > 100 and np.all(vel[held] == 0.0)


def test_loose_tolerances_end_on_the_valve_events_and_complete():
    """At rtol 2e-2 a predicted event once kept a rejected step at its length: a hang."""
    reference = as_is_crimp()[0]  # the packaged tolerances (rtol 5e-4)
    for rtol in (2e-2, 1e-2):
        summary, res = run_crimp(tool(), CONNECTOR, rtol=rtol, atol_scale=rtol)
        assert summary.completed and res.stats['valve_events'] > 1000
        assert summary.steps < reference.steps
        # the crimp time is the tight solve's to 0.1 % and the paper's 11.4 s
        assert summary.crimp_time_s == pytest.approx(reference.crimp_time_s, rel=1e-3)
        within_paper('as_is_crimp_time_s', summary.crimp_time_s)
