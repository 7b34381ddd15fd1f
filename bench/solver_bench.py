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
The twin's integrator profiled, and side by side with LSODA and SUNDIALS CVODE.

* ``profile``: the as-is crimp's step statistics (steps and attempts per pump
  revolution, rejected share, dense-LU fallbacks), the cost of one right-hand side, one
  right-hand side with the Jacobian, one factorisation and one solve (the sparse LU
  the steps use, unrolled on rhs.JAC_PATTERN; the dense LU for comparison), the share of a
  step each takes, the cost of recording outputs at 1 kHz, and the attempts of the same
  crimp sampled at 2 ms (what the step ends at the samples cost);
* ``accuracy``: crimp time and energy of the default tolerances against the
  tight-tolerance reference (rtol = atol scale = 1e-9);
* ``tolerance``: that error against the tolerance (rtol = atol scale from 1e-4 to 2e-2):
  crimp time, energy, the energy at fixed times before the cutoff (the integration error
  without the cutoff's 1 ms sample), steps and attempts, on the as-is crimp and, with
  ``--designs``, on each Table 2 design and each connector;
* ``speed``: the as-is crimp in fresh processes, the source trees of ``--trees``
  (default: this one) taken in turn, so that a before and an after share the machine's
  load; the smallest wall and CPU time of the integration and the real-time factor;
* ``solvers``: the twin (compiled Rodas4), scipy's LSODA and CVODE (BDF, dense linear
  solver, the Jacobian from the twin's compiled ``rhs_jac``; scikit-sundae) on the same
  segments, the first second and the whole crimp with the motor on (to the cutoff
  sample), with the twin's tolerances and largest step.  The peers solve the twin's hybrid
  valve model (check_valve, integrator.advance): the valve regions locked in the input
  until the first valve event, which the peer's own root finding locates (solve_ivp's
  terminal events; CVODE's root functions), then the twin's transition (the impacts of
  ``integrator.land_balls``, nothing moved on a release, the regions of the new state)
  and a restart.  The peers call the compiled kernels through Python callbacks, which
  they cannot avoid; the counts of right-hand sides, Jacobians, steps and valve events
  (summed over the restarts) are reported beside the times for that reason.

Times are CPU seconds of the measuring thread (``time.thread_time``: on a shared machine
wall time also counts the other processes) and wall seconds.  Prints JSON.
"""

import argparse
import json
import math
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR, load_tool  # noqa: E402
from crimp_twin.model import integrator  # noqa: E402
from crimp_twin.model.check_valve import AT_STOP, FREE, SEATED  # noqa: E402
from crimp_twin.model.crimp import run_crimp  # noqa: E402
from crimp_twin.model.params import pack  # noqa: E402
from crimp_twin.model.rhs import rhs_jac, valve_regions  # noqa: E402
from crimp_twin.model.simulate import (  # noqa: E402
    initial_state, InputSchedule, simulate, tolerances)
from crimp_twin.model.states import N_STATES, P, S, U, V  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402

TIGHT = 1e-9
TOLERANCES = (1e-4, 2e-4, 3e-4, 5e-4, 7e-4, 1e-3, 2e-3, 3e-3, 5e-3, 1e-2, 2e-2)
FIXED_TIMES_S = (2.0, 6.0, 11.0)
DESIGN_TOLERANCES = (1e-4, 2e-4, 3e-4, 5e-4, 7e-4, 1e-3)


@numba.njit(cache=True)
def _loop_rhs(x, u, prm, f, jac, n, want_jac):
    acc = 0.0
    for i in range(n):
        x[S.THETA_M] += 1e-7
        rhs_jac(x, u, prm, f, jac, want_jac)
        acc += f[S.P_PUMP]
    return acc


@numba.njit(cache=True)
def _loop_sparse(work, n, solves):
    b = np.empty(work.jac.shape[0])
    acc = 0.0
    how = integrator.factor_g(work, 1e4)
    for i in range(n):
        if solves == 0:
            how = integrator.factor_g(work, 1e4 * (1.0 + 1e-6 * i))
            acc += work.lu[3, 3]
        else:
            b[:] = 1.0 + 1e-6 * i
            integrator.solve_g(work, how, b)
            acc += b[3]
    return acc


@numba.njit(cache=True)
def _loop_dense(jac, n, solves):
    m = jac.shape[0]
    lu = np.empty((m, m))
    piv = np.empty(m, np.int64)
    b = np.empty(m)
    acc = 0.0
    for i in range(n):
        if solves == 0 or i == 0:
            shift = 1e4 * (1.0 + 1e-6 * i)
            for r in range(m):
                for c in range(m):
                    lu[r, c] = -jac[r, c]
                lu[r, r] += shift
            integrator.lu_factor(lu, piv)
            acc += lu[3, 3]
        if solves != 0:
            b[:] = 1.0 + 1e-6 * i
            integrator.lu_solve(lu, piv, b)
            acc += b[3]
    return acc


def _attempts(stats):
    """Count the attempts: steps accepted, rejected, and repeated to end on a valve event."""
    return stats['steps'] + stats['rejected'] + stats['event_retries']


def _best_us(fn, n, repeat=5):
    """Smallest CPU time of ``fn(n)`` over ``repeat`` runs, per iteration [us]."""
    fn(10)
    best = math.inf
    for _ in range(repeat):
        start = time.thread_time()
        fn(n)
        best = min(best, time.thread_time() - start)
    return best / n * 1e6


def _timed(fn):
    w0 = time.perf_counter()
    c0 = time.thread_time()
    out = fn()
    return out, time.thread_time() - c0, time.perf_counter() - w0


def profile(tool):
    """Step statistics of the as-is crimp and the cost of each part of a step."""
    prm = pack(tool, CONNECTOR)
    summary, res = run_crimp(tool, CONNECTOR)
    st = res.stats
    revs = res.final_state[S.THETA_M] / prm[P.R_GT] / (2.0 * math.pi)
    attempts = _attempts(st)
    # a state in the high-pressure phase, pump and cylinder loaded
    k = int(np.searchsorted(res.t, 0.8 * summary.crimp_time_s))
    x = res.x[k].copy()
    u = np.array([1.0, tool.battery.nominal_voltage_v, 0.0])
    f = np.empty(N_STATES)
    jac = np.empty((N_STATES, N_STATES))
    rhs_jac(x, u, prm, f, jac, True)
    work = integrator.make_work(N_STATES)
    work.jac[:, :] = jac
    n = 100000
    cost = {
        'rhs_us': _best_us(lambda m: _loop_rhs(x, u, prm, f, jac, m, False), n),
        'rhs_and_jacobian_us': _best_us(lambda m: _loop_rhs(x, u, prm, f, jac, m, True), n),
        'sparse_factor_us': _best_us(lambda m: _loop_sparse(work, m, 0), n),
        'sparse_solve_us': _best_us(lambda m: _loop_sparse(work, m, 1), n),
        'dense_factor_us': _best_us(lambda m: _loop_dense(jac, m, 0), n),
        'dense_solve_us': _best_us(lambda m: _loop_dense(jac, m, 1), n),
    }
    # one attempt: a Jacobian with its rhs, five more rhs, one factorisation, six solves
    rhs_part = cost['rhs_and_jacobian_us'] + 5 * cost['rhs_us']
    lin_part = cost['sparse_factor_us'] + 6 * cost['sparse_solve_us']
    dense_lin = cost['dense_factor_us'] + 6 * cost['dense_solve_us']
    sched = InputSchedule.constant(voltage_v=tool.battery.nominal_voltage_v)
    t_end = res.t_end
    simulate(tool, CONNECTOR, sched, 0.01)
    _, cpu_1khz, _ = _timed(lambda: simulate(tool, CONNECTOR, sched, t_end))
    _, cpu_sparse, _ = _timed(lambda: simulate(tool, CONNECTOR, sched, t_end,
                                               output_period_s=0.1))
    # what the step ends at the 1 ms samples cost: the same crimp sampled at 2 ms
    slow = load_tool(overrides=['electronics.sample_period_s=2e-3', 'solver.max_step_s=2e-3',
                                'solver.output_period_s=2e-3'])
    st2 = run_crimp(slow, CONNECTOR)[1].stats
    return {
        'sim_s': float(t_end), 'steps': st['steps'], 'rejected': st['rejected'],
        'valve_events': st['valve_events'], 'event_retries': st['event_retries'],
        'attempts': attempts, 'rejected_share': st['rejected'] / attempts,
        'rhs_evaluations': st['rhs'], 'jacobians': st['jacobians'],
        'dense_lu_fallbacks': st['dense_lu'], 'pump_revolutions': float(revs),
        'steps_per_revolution': st['steps'] / revs,
        'attempts_per_revolution': attempts / revs,
        'samples': int(round(t_end / prm[P.T_SAMPLE])),
        'cost_us': cost,
        'attempt_us_estimate': rhs_part + lin_part,
        'share_of_attempt': {'rhs_and_jacobian': rhs_part / (rhs_part + lin_part),
                             'factor_and_solves': lin_part / (rhs_part + lin_part)},
        'dense_factor_and_solves_us': dense_lin,
        'sparse_factor_and_solves_us': lin_part,
        'output_1khz_cpu_s': cpu_1khz, 'output_10hz_cpu_s': cpu_sparse,
        'output_sampling_share': max(0.0, 1.0 - cpu_sparse / cpu_1khz),
        'attempts_with_2ms_samples': _attempts(st2),
    }


def accuracy(tool):
    """Crimp time and energy at the default tolerances against rtol = atol = 1e-9."""
    default, res = run_crimp(tool, CONNECTOR)
    tight, tres = run_crimp(tool, CONNECTOR, rtol=TIGHT, atol_scale=TIGHT)
    return {
        'reference_rtol': TIGHT, 'reference_steps': tres.stats['steps'],
        'crimp_time_s': default.crimp_time_s, 'reference_crimp_time_s': tight.crimp_time_s,
        'energy_j': default.energy_j, 'reference_energy_j': tight.energy_j,
        'crimp_time_rel_error': abs(default.crimp_time_s / tight.crimp_time_s - 1.0),
        'energy_rel_error': abs(default.energy_j / tight.energy_j - 1.0),
        'steps': res.stats['steps'],
    }


def _at(res, t):
    return res.x[min(int(np.searchsorted(res.t, t - 1e-9)), res.t.size - 1)]


def _errors(tool, connector, tols):
    """Errors of crimps at ``tols`` (rtol = atol scale) against the rtol 1e-9 reference."""
    ref, rres = run_crimp(tool, connector, rtol=TIGHT, atol_scale=TIGHT)
    rows = []
    for r in tols:
        s, res = run_crimp(tool, connector, rtol=r, atol_scale=r)
        fixed = [abs(_at(res, t)[S.ENERGY] / _at(rres, t)[S.ENERGY] - 1.0)
                 for t in FIXED_TIMES_S if t < ref.crimp_time_s]
        rows.append({'rtol': r, 'completed': s.completed,
                     'energy_rel_error': abs(s.energy_j / ref.energy_j - 1.0),
                     'crimp_time_rel_error': abs(s.crimp_time_s / ref.crimp_time_s - 1.0),
                     'energy_at_fixed_times_max_rel_error': max(fixed) if fixed else None,
                     'steps': res.stats['steps'],
                     'attempts': _attempts(res.stats)})
    return {'reference_energy_j': ref.energy_j, 'reference_crimp_time_s': ref.crimp_time_s,
            'reference_completed': ref.completed, 'rows': rows}


def tolerance(tool, designs=False):
    """Measure the crimp's error against the tolerance, as is (and on the designs)."""
    out = {'reference_rtol': TIGHT, 'fixed_times_s': list(FIXED_TIMES_S),
           'as_is': _errors(tool, CONNECTOR, TOLERANCES)}
    if designs:
        from crimp_twin.sweep import table2
        connector, table, _ = table2()
        cases = [(d['name'], connector, ['%s=%r' % kv for kv in d['overrides']])
                 for d in table]
        cases += [('as is', c, []) for c in sorted(tool.connectors) if c != CONNECTOR]
        out['designs'] = []
        for name, conn, over in cases:
            row = _errors(load_tool(overrides=over), conn, DESIGN_TOLERANCES)
            row.update(name=name, connector=conn)
            out['designs'].append(row)
            cells = ['%g: E %.1e t %.1e' % (r['rtol'], r['energy_rel_error'],
                                            r['crimp_time_rel_error']) for r in row['rows']]
            print('  tolerance %-14s %-22s %s' % (name, conn, ' '.join(cells)),
                  file=sys.stderr, flush=True)
    return out


SPEED = """
import json, sys, time
from crimp_twin.config import DEFAULT_CONNECTOR, load_tool
from crimp_twin.model.crimp import run_crimp
tool = load_tool()
run_crimp(tool, DEFAULT_CONNECTOR, time_limit_s=0.01)
c0 = time.thread_time()
s, r = run_crimp(tool, DEFAULT_CONNECTOR)
cpu = time.thread_time() - c0
json.dump({'wall_s': r.wall_time_s, 'cpu_s': cpu, 'sim_s': r.t_end,
           'steps': r.stats['steps'],
           'attempts': r.stats['steps'] + r.stats['rejected'] + r.stats.get('event_retries', 0),
           'energy_j': s.energy_j, 'crimp_time_s': s.crimp_time_s}, sys.stdout)
"""


def speed(tool, trees=None, rounds=5):
    """Time the as-is crimp in a fresh process per run, the trees in turn (same load)."""
    import subprocess
    trees = trees or [ROOT]
    runs = {t: [] for t in trees}
    for _ in range(rounds):
        for t in trees:
            env = dict(os.environ, PYTHONPATH=t)
            out = subprocess.run([sys.executable, '-c', SPEED], env=env, cwd=t, check=True,
                                 capture_output=True, text=True, timeout=3600)
            runs[t].append(json.loads(out.stdout))
    res = {'rounds': rounds, 'load_average_1min_after': os.getloadavg()[0], 'trees': {}}
    for t, rs in runs.items():
        best = min(rs, key=lambda r: r['wall_s'])
        res['trees'][t] = dict(best, real_time_factor=best['sim_s'] / best['wall_s'],
                               min_cpu_s=min(r['cpu_s'] for r in rs),
                               all_wall_s=[r['wall_s'] for r in rs],
                               us_per_attempt=best['wall_s'] / best['attempts'] * 1e6)
    return res


def _twin(tool, seg, rtol=None):
    sched = InputSchedule.constant(voltage_v=tool.battery.nominal_voltage_v)
    simulate(tool, CONNECTOR, sched, 0.01)
    res, cpu, wall = _timed(lambda: simulate(tool, CONNECTOR, sched, seg, rtol=rtol,
                                             atol_scale=rtol))
    st = res.stats
    return {'cpu_s': cpu, 'wall_s': wall, 'steps': st['steps'],
            'rhs_evaluations': st['rhs'], 'jacobians': st['jacobians'],
            'valve_events': st['valve_events'],
            'energy_j': float(res.final_state[S.ENERGY]), 'success': True}


# Switching functions of the peers, two slots per valve (inlet 0, 1; outlet 2, 3): those of
# its locked region (integrator.event_g), each rising through zero at its event; a held
# ball's second slot is a constant -1 (CVODE's root functions are a fixed set).
SLOT_KINDS = {FREE: (integrator.EV_SEAT, integrator.EV_STOP),
              SEATED: (integrator.EV_LEAVE_SEAT, None),
              AT_STOP: (integrator.EV_LEAVE_STOP, None)}
# A peer's restart on the event it just left (no progress in time) this many times in a
# row is a failure, not an endless loop.
STALLED_RESTARTS = 100


# (not cached: numba's cache of a function in a script does not load in a process that
# imported the script otherwise, as test_solver_bench_peers does; _Hybrid compiles it
# before the timed runs)
@numba.njit
def _switching(x, prm, u, out):
    for j in range(2):
        r = int(u[U.REGION_IN + j])
        if r == FREE:
            out[2 * j] = integrator.event_g(x, prm, j, integrator.EV_SEAT)
            out[2 * j + 1] = integrator.event_g(x, prm, j, integrator.EV_STOP)
        else:
            kind = integrator.EV_LEAVE_SEAT if r == SEATED else integrator.EV_LEAVE_STOP
            out[2 * j] = integrator.event_g(x, prm, j, kind)
            out[2 * j + 1] = -1.0


class _Hybrid:
    """
    The twin's hybrid valve model for a peer solver (integrator.advance's semantics).

    The regions are locked in ``u`` (U.REGION_IN, U.REGION_OUT) between events, so that
    the peer integrates a smooth right-hand side; ``transition`` applies an event the peer
    located: the impacts of ``integrator.land_balls`` on a copy of the state, nothing
    moved on a release, and the regions of the new state (``valve_regions``).
    """

    def __init__(self, tool):
        self.prm = pack(tool, CONNECTOR)
        self.u = np.array([1.0, tool.battery.nominal_voltage_v, 0.0, FREE, FREE])
        self.scratch_j = np.empty((N_STATES, N_STATES))
        self.scratch_f = np.empty(N_STATES)
        self.count = {'rhs': 0, 'jac': 0, 'events': 0, 'restarts': 0}
        # compile (or load) the kernels here, outside the timed run, for the writable
        # arrays of scipy and the read-only ones CVODE passes
        x0 = initial_state(tool)
        x_ro = x0.copy()
        x_ro.setflags(write=False)
        for x in (x0, x_ro):
            _switching(x, self.prm, self.u, np.empty(4))
            rhs_jac(x, self.u, self.prm, self.scratch_f, self.scratch_j, True)

    def lock(self, regions):
        self.u[U.REGION_IN], self.u[U.REGION_OUT] = regions

    def regions(self):
        return int(self.u[U.REGION_IN]), int(self.u[U.REGION_OUT])

    def fun(self, x, out):
        self.count['rhs'] += 1
        rhs_jac(np.ascontiguousarray(x), self.u, self.prm, out, self.scratch_j, False)

    def jacobian(self, x, out):
        self.count['jac'] += 1
        rhs_jac(np.ascontiguousarray(x), self.u, self.prm, self.scratch_f, out, True)

    def switching(self, x, out):
        _switching(np.ascontiguousarray(x), self.prm, self.u, out)

    def slot_kind(self, slot):
        """(valve, event kind) of switching slot ``slot`` in the locked regions."""
        j = slot // 2
        return j, SLOT_KINDS[self.regions()[j]][slot % 2]

    def transition(self, x, fired):
        """
        Return the state and regions after the events ``fired`` ((valve, kind)) at x.

        A root finder ends within round-off of the surface, on either side: a ball that
        reached its seat or stop is put on it at rest (``land_balls`` does so for a ball
        past it; one short of it by round-off is put there alike), and a released ball
        whose margin is still within round-off of zero is set free explicitly (from its
        state, valve_regions would hold it and the same event would fire again).
        """
        y = np.array(x, dtype=float)
        for j, kind in fired:
            if kind in (integrator.EV_SEAT, integrator.EV_STOP):
                ix = S.XB_IN if j == 0 else S.XB_OUT
                b = P.VALVE_IN if j == 0 else P.VALVE_OUT
                surface = 0.0 if kind == integrator.EV_SEAT else self.prm[b + V.X_MAX]
                if (y[ix] - surface) * (1.0 if kind == integrator.EV_SEAT else -1.0) >= 0.0:
                    y[ix] = surface
                    y[ix + 1] = 0.0
        integrator.land_balls(y, self.prm, np.zeros(integrator.N_STATS, np.int64),
                              np.zeros(integrator.N_BOOKS))
        regions = list(valve_regions(y, self.prm))
        for j, kind in fired:
            if kind == integrator.EV_LEAVE_SEAT and regions[j] == SEATED:
                regions[j] = FREE
            elif kind == integrator.EV_LEAVE_STOP and regions[j] == AT_STOP:
                regions[j] = FREE
        self.count['events'] += len(fired)
        return y, tuple(regions)


def _callbacks(tool):
    """Return the hybrid model a peer integrates (``_Hybrid``; counters in ``count``)."""
    return _Hybrid(tool)


def _scipy_events(model, cache):
    """solve_ivp's terminal event functions of the locked regions (rising through 0)."""
    key = model.regions()
    if key not in cache:
        g = np.empty(4)
        events = []
        for slot in range(4):
            j, kind = model.slot_kind(slot)
            if kind is None:
                continue

            def event(_t, x, slot=slot):
                model.switching(x, g)
                return g[slot]

            event.terminal = True
            event.direction = 1.0
            event.valve_event = (j, kind)
            events.append(event)
        cache[key] = events
    return cache[key]


def _stalled(t, t_start, stall):
    """Count the restarts in a row that made no progress in time, with this one."""
    return stall + 1 if t - t_start <= 1e-13 * max(1.0, abs(t)) else 0


def _lsoda(tool, seg):
    from scipy.integrate import solve_ivp
    rtol, atol = tolerances(tool)
    model = _callbacks(tool)
    f = np.empty(N_STATES)
    jac = np.empty((N_STATES, N_STATES))
    cache = {}

    def rhs(_t, x):
        model.fun(x, f)
        return f.copy()

    def jfun(_t, x):
        model.jacobian(x, jac)
        return jac.copy()

    def run():
        t, x = 0.0, initial_state(tool)
        model.lock(valve_regions(x, model.prm))
        steps, stall = 0, 0
        while True:
            events = _scipy_events(model, cache)
            sol = solve_ivp(rhs, (t, seg), x, method='LSODA', jac=jfun, rtol=rtol,
                            atol=atol, max_step=tool.solver.max_step_s, events=events)
            steps += sol.t.size - 1
            t_start, t, x = t, float(sol.t[-1]), sol.y[:, -1]
            if sol.status != 1:
                return sol, x, steps
            stall = _stalled(t, t_start, stall)
            if stall > STALLED_RESTARTS:
                sol.success = False
                return sol, x, steps
            fired = [ev.valve_event for ev, te in zip(events, sol.t_events) if te.size]
            x, regions = model.transition(x, fired)
            if t >= seg:        # an event on the segment's end: nothing left to integrate
                return sol, x, steps
            model.lock(regions)
            model.count['restarts'] += 1

    (sol, x, steps), cpu, wall = _timed(run)
    count = model.count
    return {'cpu_s': cpu, 'wall_s': wall, 'steps': int(steps),
            'rhs_evaluations': count['rhs'], 'jacobians': count['jac'],
            'valve_events': count['events'], 'restarts': count['restarts'],
            'energy_j': float(x[S.ENERGY]), 'success': bool(sol.success)}


def _cvode(tool, seg):
    import sksundae
    rtol, atol = tolerances(tool)
    model = _callbacks(tool)

    def events(_t, x, out):
        model.switching(x, out)

    events.terminal = [True] * 4
    events.direction = [1] * 4
    solver = sksundae.cvode.CVODE(
        lambda _t, x, xdot: model.fun(x, xdot), method='BDF', rtol=rtol, atol=atol,
        jacfn=lambda _t, x, _xdot, jj: model.jacobian(x, jj), linsolver='dense',
        max_step=tool.solver.max_step_s, max_num_steps=100000, eventsfn=events,
        num_events=4)

    def run():
        t, x = 0.0, initial_state(tool)
        model.lock(valve_regions(x, model.prm))
        solver.init_step(t, x)
        steps, stall = 0, 0
        while True:
            # one internal step at a time (CVODE's own count), to the root it locates
            r = solver.step(seg, method='onestep', tstop=seg)
            steps += 1
            if not r.success:
                return r, steps
            if r.status != 2:       # CV_SUCCESS or CV_TSTOP_RETURN
                if float(np.ravel(r.t)[-1]) >= seg:
                    return r, steps
                continue
            # CV_ROOT_RETURN: the roots of this step, at the time CVODE located
            t_start, t = t, float(np.ravel(r.t)[-1])
            stall = _stalled(t, t_start, stall)
            if stall > STALLED_RESTARTS:
                r.success = False
                return r, steps
            fired = [model.slot_kind(slot) for slot in np.flatnonzero(r.i_events[-1])]
            x, regions = model.transition(np.ravel(r.y), fired)
            if t >= seg:
                return r, steps
            model.lock(regions)
            model.count['restarts'] += 1
            solver.init_step(t, x)
            # scikit-sundae keeps every root it met in lists on the events function and
            # turns them into arrays at each step's return: emptied once read, or the
            # cost of a step grows with the number of roots met so far
            for name in ('_i', '_t', '_y'):
                if isinstance(getattr(events, name, None), list):
                    getattr(events, name).clear()

    (r, steps), cpu, wall = _timed(run)
    count = model.count
    return {'cpu_s': cpu, 'wall_s': wall, 'steps': steps, 'rhs_evaluations': count['rhs'],
            'jacobians': count['jac'], 'valve_events': count['events'],
            'restarts': count['restarts'], 'energy_j': float(np.ravel(r.y)[S.ENERGY]),
            'success': bool(r.success), 'library': 'scikit-sundae %s (SUNDIALS CVODE)'
            % getattr(sksundae, '__version__', '?')}


def solvers(tool):
    """Run the twin, LSODA and CVODE on the first second and the whole motor-on crimp."""
    summary, _ = run_crimp(tool, CONNECTOR)
    # the motor runs until the cutoff sample: integrate to the sample before it
    t_cut = math.floor(summary.crimp_time_s * 1000.0 + 1e-6) / 1000.0 - 1e-3
    try:
        import sksundae  # noqa: F401
        cvode_missing = None
    except ImportError as exc:
        cvode_missing = ('CVODE skipped: scikit-sundae is not installed (%s); '
                         'pip install -r requirements-bench.txt' % exc)
    out = {'tolerances': "the twin's: rtol %g, atol scale %g, largest step %g s"
           % (tool.solver.rtol, tool.solver.atol_scale, tool.solver.max_step_s)}
    if cvode_missing:
        out['cvode_skipped'] = cvode_missing
    for name, seg in (('segment_1s', 1.0), ('full_crimp', t_cut)):
        row = {'segment_s': seg}
        row['reference_energy_j'] = _twin(tool, seg, rtol=TIGHT)['energy_j']
        peers = [('twin_rodas4', _twin), ('lsoda_compiled_rhs', _lsoda)]
        if not cvode_missing:
            peers.append(('cvode_bdf_compiled_rhs', _cvode))
        for label, fn in peers:
            r = fn(tool, seg)
            r['real_time_factor_cpu'] = seg / r['cpu_s']
            r['energy_rel_error'] = abs(r['energy_j'] / row['reference_energy_j'] - 1.0)
            row[label] = r
            print('  %-10s %-24s cpu %7.2f s  steps %7d  rhs %8d  jac %6d  events %5d  '
                  'E %.4f J (%.1e)' % (name, label, r['cpu_s'], r['steps'],
                                       r['rhs_evaluations'], r['jacobians'],
                                       r['valve_events'], r['energy_j'],
                                       r['energy_rel_error']),
                  file=sys.stderr, flush=True)
        twin = row['twin_rodas4']
        for label in ('lsoda_compiled_rhs', 'cvode_bdf_compiled_rhs'):
            if label in row:
                row[label + '_cpu_over_twin'] = row[label]['cpu_s'] / twin['cpu_s']
                row[label + '_rhs_over_twin'] = (row[label]['rhs_evaluations']
                                                 / twin['rhs_evaluations'])
        out[name] = row
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--only', action='append',
                    choices=('profile', 'accuracy', 'tolerance', 'speed', 'solvers'),
                    help='run only these parts (default: profile, accuracy, tolerance, '
                    'solvers)')
    ap.add_argument('--designs', action='store_true',
                    help='tolerance: also each Table 2 design and connector')
    ap.add_argument('--trees', nargs='+', metavar='DIR',
                    help='speed: source trees to time in turn (default: this one)')
    args = ap.parse_args(argv)
    tool = load_tool()
    parts = args.only or ['profile', 'accuracy', 'tolerance', 'solvers']
    res = {}
    keys = {'profile': 'integrator_profile', 'accuracy': 'crimp_accuracy',
            'tolerance': 'crimp_tolerance', 'speed': 'crimp_speed_trees',
            'solvers': 'solvers'}
    for name in parts:
        if name == 'tolerance':
            res[keys[name]] = tolerance(tool, args.designs)
        elif name == 'speed':
            res[keys[name]] = speed(tool, args.trees)
        else:
            res[keys[name]] = globals()[name](tool)
    res['basis'] = ('bench/solver_bench.py; CPU s of the measuring thread (time.thread_time) '
                    'and wall s')
    print(json.dumps(res, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
