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
Compiled peers of the twin's integrator: numbalsoda's LSODA and diffrax (JAX, CPU).

Both solve the twin's hybrid valve model (check_valve, integrator.advance), the valve
regions locked between valve events, with nothing in Python per right-hand side:

* ``numbalsoda``: LSODA (liblsoda, C) with the twin's compiled ``rhs_jac`` wrapped in a
  numba ``cfunc``; its own finite-difference Jacobian (numbalsoda takes none).  LSODA
  there has one scalar absolute tolerance: it integrates the state scaled by the twin's
  per-state absolute tolerances (z = x / atol * a0), which gives it the twin's
  tolerances exactly.  numbalsoda has no root finding: the driver (numba, no Python
  per step either) integrates in chunks with output on a grid of GRID_S, finds the
  first grid interval in which a switching function of the locked regions rises
  through zero, locates the root on the cubic Hermite interpolant of that interval,
  integrates from the interval's start to the root, applies the twin's transition
  (``land_balls``, the regions of the new state) and restarts.  The part of a chunk
  after an event is integrated and thrown away: ``integrated_over_simulated`` counts it.
* ``diffrax``: Kvaerno5 (ESDIRK, order 5(4)) with its PID step-size controller, the
  right-hand side in JAX: the model's own kernels (their Python source) traced by JAX
  with ``jax.numpy`` in place of ``math`` (``jax_rhs``), the locked regions selected
  with ``lax.switch``; the valve events as diffrax ``Event`` s (upcrossings, located by
  optimistix's bisection on the dense output of the step), the transition applied in
  Python between solves (one compiled solve per event interval).  The JIT compile is
  timed separately.
"""

import math
import os
import sys
import time
import types

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR  # noqa: E402
from crimp_twin.model import cylinder as cylinder_mod  # noqa: E402
from crimp_twin.model import integrator  # noqa: E402
from crimp_twin.model import load as load_mod  # noqa: E402
from crimp_twin.model.check_valve import AT_STOP, FREE, SEATED  # noqa: E402
from crimp_twin.model.params import pack  # noqa: E402
from crimp_twin.model.rhs import rhs_jac, valve_regions  # noqa: E402
from crimp_twin.model.simulate import initial_state, tolerances  # noqa: E402
from crimp_twin.model.states import F, N_STATES, P, S, V  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402

try:
    from numbalsoda import lsoda
except Exception:       # reported by numbalsoda_missing; the driver is then never compiled
    lsoda = None

SAMPLE_S = 1e-3          # the common output grid of every solver (the twin's 1 kHz)
GRID_S = SAMPLE_S / 8    # numbalsoda's event-detection grid
CHUNK_MIN_S = 0.5e-3     # numbalsoda's chunk between restarts, bounds
CHUNK_MAX_S = 50e-3
CHUNK_AHEAD = 1.5         # the next chunk: this times the last interval between events
CHUNK_GROWTH = 2.0        # a chunk without an event: the next one this much longer
STALLED_RESTARTS = 100   # restarts in a row without progress: a failure, not a hang


def _missing(module):
    """Return None if ``module`` imports, else the reason it does not."""
    try:
        __import__(module)
    except Exception as exc:     # an import can fail with more than ImportError
        return '%s does not import (%s: %s); pip install -r requirements-bench.txt' % (
            module, type(exc).__name__, exc)
    return None


def numbalsoda_missing():
    """Return None if numbalsoda imports, else the reason it does not."""
    return _missing('numbalsoda')


def diffrax_missing():
    """Return None if jax and diffrax import, else the reason they do not."""
    return _missing('jax') or _missing('diffrax')


def _inputs(tool, regions=(FREE, FREE)):
    return np.array([1.0, tool.battery.nominal_voltage_v, 0.0, regions[0], regions[1]])


# --- numbalsoda -------------------------------------------------------------------------

# the absolute tolerance given to a state the twin leaves out of its error norm
UNCONTROLLED_SCALE = 1e30

# data block of the cfunc: [rhs count, u (5), scale (12), prm (...)]
_D_COUNT = 0
_D_U = 1
_D_SCALE = _D_U + 5
_D_PRM = _D_SCALE + N_STATES
_CFUNCS = {}


def _lsoda_cfunc(n_data):
    """Return the twin's right-hand side in the scaled state as a numbalsoda cfunc."""
    if n_data in _CFUNCS:
        return _CFUNCS[n_data]
    from numbalsoda import lsoda_sig

    @numba.cfunc(lsoda_sig)
    def rhs_cfunc(t, z, dz, data):
        d = numba.carray(data, n_data)
        zz = numba.carray(z, N_STATES)
        out = numba.carray(dz, N_STATES)
        d[_D_COUNT] += 1.0
        scale = d[_D_SCALE:_D_PRM]
        x = np.empty(N_STATES)
        f = np.empty(N_STATES)
        for i in range(N_STATES):
            x[i] = zz[i] * scale[i]
        rhs_jac(x, d[_D_U:_D_SCALE], d[_D_PRM:], f, np.empty((1, 1)), False)
        for i in range(N_STATES):
            out[i] = f[i] / scale[i]

    _CFUNCS[n_data] = rhs_cfunc
    return rhs_cfunc


@numba.njit
def _slot_event(slot, regions):
    """Return the event kind of switching slot ``slot`` (-1: none) in ``regions``."""
    r = regions[slot // 2]
    if r == FREE:
        return integrator.EV_SEAT if slot % 2 == 0 else integrator.EV_STOP
    if slot % 2 == 1:
        return -1
    return integrator.EV_LEAVE_SEAT if r == SEATED else integrator.EV_LEAVE_STOP


@numba.njit
def _g(x, prm, regions, slot):
    kind = _slot_event(slot, regions)
    if kind < 0:
        return -1.0
    return integrator.event_g(x, prm, slot // 2, kind)


@numba.njit
def _hermite(z0, f0, z1, f1, h, s, out):
    """Cubic Hermite interpolant at fraction s of an interval of length h."""
    s2 = s * s
    s3 = s2 * s
    h00 = 2.0 * s3 - 3.0 * s2 + 1.0
    h10 = s3 - 2.0 * s2 + s
    h01 = -2.0 * s3 + 3.0 * s2
    h11 = s3 - s2
    for i in range(z0.size):
        out[i] = h00 * z0[i] + h10 * h * f0[i] + h01 * z1[i] + h11 * h * f1[i]


@numba.njit
def _dz(z, data, scale, prm, f_out):
    x = z * scale
    f = np.empty(N_STATES)
    rhs_jac(x, data[_D_U:_D_SCALE], prm, f, np.empty((1, 1)), False)
    for i in range(N_STATES):
        f_out[i] = f[i] / scale[i]


@numba.njit
def _land(x, prm, regions, slot_fired, n_slots):
    """Apply the twin's transition after the events ``slot_fired`` (regions in place)."""
    for slot in range(n_slots):
        if not slot_fired[slot]:
            continue
        kind = _slot_event(slot, regions)
        j = slot // 2
        if kind == integrator.EV_SEAT or kind == integrator.EV_STOP:
            ix = S.XB_IN if j == 0 else S.XB_OUT
            b = P.VALVE_IN if j == 0 else P.VALVE_OUT
            surface = 0.0 if kind == integrator.EV_SEAT else prm[b + V.X_MAX]
            x[ix] = surface      # the root: on the surface, at rest (plastic impact)
            x[ix + 1] = 0.0
    # (the twin's books of the landings are not kept here: scratch counters)
    integrator.land_balls(x, prm, np.zeros(integrator.N_STATS, np.int64),
                          np.zeros(integrator.N_BOOKS))
    new = valve_regions(x, prm)
    out = np.array([new[0], new[1]], np.int64)
    for slot in range(n_slots):
        if slot_fired[slot]:
            kind = _slot_event(slot, regions)
            j = slot // 2
            if kind == integrator.EV_LEAVE_SEAT and out[j] == SEATED:
                out[j] = FREE
            elif kind == integrator.EV_LEAVE_STOP and out[j] == AT_STOP:
                out[j] = FREE
    regions[0] = out[0]
    regions[1] = out[1]


@numba.njit
def _grid(t0, t1, dg):
    """t0, then the multiples of dg in (t0, t1), then t1."""
    k0 = int(math.floor(t0 / dg + 1e-9)) + 1
    k1 = int(math.ceil(t1 / dg - 1e-9))
    n = max(0, k1 - k0)
    out = np.empty(n + 2)
    out[0] = t0
    for i in range(n):
        out[i + 1] = (k0 + i) * dg
    out[n + 1] = t1
    return out


@numba.njit
def _numbalsoda_drive(funcptr, x0, t_end, data, rtol, a0, samples, stats):
    """
    Integrate the hybrid model from x0 at 0 to t_end; fill samples (k ms) in place.

    stats: [events, restarts, lsoda calls, integrated time, failed, stalled].
    """
    scale = data[_D_SCALE:_D_PRM].copy()
    prm = data[_D_PRM:]
    regions = np.array([int(data[_D_U + 3]), int(data[_D_U + 4])], np.int64)
    z = x0 / scale
    t = 0.0
    chunk = CHUNK_MIN_S
    last_event = 0.0
    stall = 0
    f0 = np.empty(N_STATES)
    f1 = np.empty(N_STATES)
    zi = np.empty(N_STATES)
    fired = np.zeros(4, np.bool_)
    n_samples = samples.shape[0]
    samples[0, :] = x0
    while t < t_end:
        data[_D_U + 3] = regions[0]
        data[_D_U + 4] = regions[1]
        t1 = min(t + chunk, t_end)
        teval = _grid(t, t1, GRID_S)
        usol, ok = lsoda(funcptr, z, teval, data, rtol, a0, 1000000)
        stats[2] += 1
        stats[3] += t1 - t
        if not ok:
            stats[4] = 1
            return
        # the first grid point at which a switching function has risen through zero
        k = -1
        for i in range(1, teval.size):
            x = usol[i] * scale
            for slot in range(4):
                if _g(x, prm, regions, slot) > 0.0:
                    k = i
                    break
            if k >= 0:
                break
        if k < 0:
            for i in range(1, teval.size):
                m = int(round(teval[i] / SAMPLE_S))
                if abs(teval[i] - m * SAMPLE_S) < 1e-12 and m < n_samples:
                    samples[m, :] = usol[i] * scale
            t = t1
            z = usol[-1].copy()
            chunk = min(CHUNK_MAX_S, CHUNK_GROWTH * chunk)
            continue
        # the root of each rising switching function on the Hermite cubic of [k-1, k]
        ta = teval[k - 1]
        h = teval[k] - ta
        _dz(usol[k - 1], data, scale, prm, f0)
        _dz(usol[k], data, scale, prm, f1)
        s_first = 2.0
        s_root = np.full(4, 2.0)
        for slot in range(4):
            if _g(usol[k] * scale, prm, regions, slot) <= 0.0:
                continue
            lo, hi = 0.0, 1.0
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                _hermite(usol[k - 1], f0, usol[k], f1, h, mid, zi)
                if _g(zi * scale, prm, regions, slot) > 0.0:
                    hi = mid
                else:
                    lo = mid
            s_root[slot] = hi
            s_first = min(s_first, hi)
        for slot in range(4):
            fired[slot] = s_root[slot] <= s_first * (1.0 + 1e-9) + 1e-15
        t_root = ta + s_first * h
        for i in range(1, k):
            m = int(round(teval[i] / SAMPLE_S))
            if abs(teval[i] - m * SAMPLE_S) < 1e-12 and m < n_samples:
                samples[m, :] = usol[i] * scale
        if t_root > ta:
            seg = np.array([ta, t_root])
            us2, ok = lsoda(funcptr, usol[k - 1].copy(), seg, data, rtol, a0, 1000000)
            stats[2] += 1
            stats[3] += t_root - ta
            if not ok:
                stats[4] = 1
                return
            zr = us2[1].copy()
        else:
            zr = usol[k - 1].copy()
        x = zr * scale
        _land(x, prm, regions, fired, 4)
        for slot in range(4):
            if fired[slot]:
                stats[0] += 1
        m = int(round(t_root / SAMPLE_S))
        if abs(t_root - m * SAMPLE_S) < 1e-12 and m < n_samples:
            samples[m, :] = x
        if t_root - t <= 1e-13 * max(1.0, t):
            stall += 1
            if stall > STALLED_RESTARTS:
                stats[5] = 1
                stats[4] = 1
                return
        else:
            stall = 0
        chunk = max(CHUNK_MIN_S, min(CHUNK_MAX_S, CHUNK_AHEAD * (t_root - last_event)))
        last_event = t_root
        t = t_root
        z = x / scale
        stats[1] += 1
    samples[n_samples - 1, :] = z * scale


def numbalsoda_solve(tool, t_end, rtol=None):
    """
    Solve the hybrid model with numbalsoda's LSODA from rest to ``t_end``, motor on.

    Returns a dict: the samples every SAMPLE_S (and at t_end), the final state, the
    counts (right-hand sides, events, restarts, LSODA calls, the time integrated over
    the time simulated) and the process CPU and wall seconds of the solve (compile
    excluded).
    """
    rt, atol = tolerances(tool, rtol, rtol)
    prm = pack(tool, CONNECTOR)
    a0 = 1.0
    # a state out of the error norm (the pack's charge quadratures: atol inf in the
    # paper's reading) gets a scale so large that its error never limits a step
    scale = np.where(np.isfinite(atol), atol, UNCONTROLLED_SCALE) / a0
    x0 = initial_state(tool)
    data = np.concatenate([[0.0], _inputs(tool, valve_regions(x0, prm)), scale, prm])
    cf = _lsoda_cfunc(data.size)
    n = int(round(t_end / SAMPLE_S)) + 1
    if abs((n - 1) * SAMPLE_S - t_end) > 1e-12:
        n += 1
    stats = np.zeros(6)
    # compile the driver (and load the kernels) outside the timed run
    warm = data.copy()
    _numbalsoda_drive(cf.address, x0, 2 * SAMPLE_S, warm, rt, a0, np.zeros((3, N_STATES)),
                      np.zeros(6))
    samples = np.full((n, N_STATES), np.nan)
    w0 = time.perf_counter()
    c0 = time.process_time()
    _numbalsoda_drive(cf.address, x0, float(t_end), data, rt, a0, samples, stats)
    cpu = time.process_time() - c0
    wall = time.perf_counter() - w0
    t = np.arange(n) * SAMPLE_S
    t[-1] = t_end
    return {'t': t, 'x': samples, 'final_state': samples[-1].copy(),
            'cpu_s': cpu, 'wall_s': wall, 'success': not stats[4],
            'rhs_evaluations': int(data[_D_COUNT]), 'valve_events': int(stats[0]),
            'restarts': int(stats[1]), 'lsoda_calls': int(stats[2]),
            'integrated_over_simulated': float(stats[3] / t_end) if t_end > 0 else 1.0,
            'steps': None, 'jacobians': None, 'lu_factorisations': None,
            'library': 'numbalsoda %s (LSODA, finite-difference Jacobian)' % _version(
                'numbalsoda')}


def _version(name):
    try:
        from importlib.metadata import version
        return version(name)
    except Exception:
        return '?'


# --- JAX --------------------------------------------------------------------------------

class _JaxMath(types.SimpleNamespace):
    """``math`` for the kernels' source under JAX tracing."""


def _jax_math():
    import jax.numpy as jnp
    return _JaxMath(sqrt=jnp.sqrt, exp=jnp.exp, log=jnp.log, sin=jnp.sin, cos=jnp.cos,
                    tanh=jnp.tanh, asin=jnp.arcsin, acos=jnp.arccos, atan=jnp.arctan,
                    atan2=jnp.arctan2, pi=math.pi, fabs=jnp.abs)


def _application_force_jax(x_r, prm):
    """load.application_force's power law with its branch as jnp.where (JAX)."""
    import jax.numpy as jnp
    if int(prm[P.LD_KIND]) != load_mod.LOAD_POWER_LAW:
        raise NotImplementedError('the JAX right-hand side has the power-law load only')
    z = x_r - prm[P.LD_XC]
    y = 0.5 * (z + jnp.sqrt(z * z + prm[P.LD_SMOOTH] ** 2))     # smooth.pos
    rn = (y / prm[P.LD_TRAVEL]) ** prm[P.LD_EXP]
    return prm[P.LD_F] * rn, 0.0     # the slope is not needed without the Jacobian


def _relief_valve_area_jax(p_c, prm):
    """
    cylinder.relief_valve_area of a tool whose relief valve stays shut (JAX).

    The peers solve the healthy crimp, whose cylinder peaks at the 690 bar cutoff, below
    the valve's cracking pressure (750 bar): its area is then its leak, a parameter, so
    the right-hand side's branch on it is taken at trace time.  A run that reaches the
    cracking pressure is refused (``check_relief_shut``), not solved without the valve.
    """
    if prm[F.REL_STUCK] > 0.5:
        raise NotImplementedError('the JAX right-hand side has a working relief valve only')
    return prm[F.REL_LEAK], 0.0


def check_relief_shut(x, prm):
    """Raise if a peer's run reached the relief valve's cracking pressure (see above)."""
    peak = float(np.nanmax(x[:, S.P_CYL]))
    if peak >= prm[F.REL_CRACK]:
        raise RuntimeError('the cylinder reached %.0f bar, the relief valve cracks at %.0f '
                           'bar: the JAX right-hand side has it shut' %
                           (peak / 1e5, prm[F.REL_CRACK] / 1e5))


def jaxify(dispatcher, memo=None):
    """
    Return the Python source of numba kernel ``dispatcher`` as a function JAX can trace.

    Its globals are those of its module with ``math`` replaced by ``jax.numpy``'s
    functions and every kernel (and module of kernels) it calls replaced by its own
    traced version; parameters stay numpy (their branches are taken at trace time).
    """
    memo = {} if memo is None else memo
    if dispatcher in memo:
        return memo[dispatcher]
    for kernel_fn, jax_fn in ((load_mod.application_force, _application_force_jax),
                              (cylinder_mod.relief_valve_area, _relief_valve_area_jax)):
        if dispatcher is kernel_fn:
            memo[dispatcher] = jax_fn
            return jax_fn
    fn = getattr(dispatcher, 'py_func', dispatcher)
    env = dict(fn.__globals__)
    out = types.FunctionType(fn.__code__, env, fn.__name__, fn.__defaults__, fn.__closure__)
    memo[dispatcher] = out
    for name, value in list(env.items()):
        if name == 'math':
            env[name] = _jax_math()
        elif isinstance(value, numba.core.registry.CPUDispatcher):
            env[name] = jaxify(value, memo)
        elif isinstance(value, types.ModuleType) and value.__name__.startswith(
                'crimp_twin.model.'):
            ns = types.SimpleNamespace()
            for attr, member in vars(value).items():
                if isinstance(member, numba.core.registry.CPUDispatcher):
                    member = jaxify(member, memo)
                setattr(ns, attr, member)
            env[name] = ns
    return out


def jax_rhs(tool):
    """
    Return (f(x, regions), event_fns, prm): the twin's right-hand side in JAX.

    ``regions`` is an int array (inlet, outlet); f selects the traced kernel of those
    regions with ``lax.switch``.  event_fns are the four switching slots (as
    solver_bench's _switching) as functions of (x, regions).
    """
    import jax
    import jax.numpy as jnp
    jax.config.update('jax_enable_x64', True)
    prm = pack(tool, CONNECTOR)
    memo = {}
    jr = jaxify(rhs_jac, memo)
    jg = jaxify(integrator.event_g, memo)
    branches = []
    for r_in in (SEATED, FREE, AT_STOP):
        for r_out in (SEATED, FREE, AT_STOP):
            u = _inputs(tool, (r_in, r_out))

            def branch(x, u=u):
                f = [0.0] * N_STATES
                jr(x, u, prm, f, None, False)
                return jnp.stack([jnp.asarray(v, dtype=jnp.float64) for v in f])
            branches.append(branch)

    def f(x, regions):
        return jax.lax.switch(regions[0] * 3 + regions[1], branches, x)

    def slot_fn(slot):
        j = slot // 2

        def g(x, regions):
            r = regions[j]
            if slot % 2 == 0:
                return jnp.where(r == FREE, jg(x, prm, j, integrator.EV_SEAT),
                                 jnp.where(r == SEATED,
                                           jg(x, prm, j, integrator.EV_LEAVE_SEAT),
                                           jg(x, prm, j, integrator.EV_LEAVE_STOP)))
            return jnp.where(r == FREE, jg(x, prm, j, integrator.EV_STOP), -1.0)
        return g

    return f, [slot_fn(s) for s in range(4)], prm


class DiffraxPeer:
    """diffrax's Kvaerno5 on the hybrid valve model; ``compile`` then ``solve``."""

    CALL_SAMPLES = 64    # samples saved per compiled solve (a solve ends at most there)

    def __init__(self, tool, rtol=None, solver='Kvaerno5', pid=None):
        import diffrax
        import jax
        import jax.numpy as jnp
        import optimistix as optx
        self.tool = tool
        rt, atol = tolerances(tool, rtol, rtol)
        atol = np.where(np.isfinite(atol), atol, UNCONTROLLED_SCALE)
        f, gs, self.prm = jax_rhs(tool)
        self.solver_name = solver
        term = diffrax.ODETerm(lambda t, x, args: f(x, args))
        # one switching function, the largest slot's (bisection takes a scalar): the
        # slot that fired is the one at zero at the event (``_fired``)
        self._slots = jax.jit(lambda y, regions: jnp.stack([g(y, regions) for g in gs]))

        def cond(t, y, args, **kw):
            return jnp.max(jnp.stack([g(y, args) for g in gs]))
        # bisection within the step that met the event (diffrax passes its ends); its
        # tolerance 1e-9 in the switching function's units (m, N): at 1e-12, float64's
        # spacing of t near 1.3 s times a margin's slope (about 1e5 N/s) is above it and
        # the root finder never converged (the solve ended: 'maximum number of steps')
        event = diffrax.Event(cond, root_finder=optx.Bisection(rtol=1e-9, atol=1e-9),
                              direction=True)
        self.rtol, self.atol = rt, atol
        method = getattr(diffrax, solver)()
        hmax = tool.solver.max_step_s

        def solve(t0, t1, x0, regions, ts, rtol, atol):
            # the tolerances traced: one compile serves every tolerance
            ctrl = diffrax.PIDController(rtol=rtol, atol=atol, dtmax=hmax, **(pid or {}))
            sol = diffrax.diffeqsolve(
                term, method, t0, t1, None, x0, args=regions, stepsize_controller=ctrl,
                event=event, saveat=diffrax.SaveAt(ts=ts, t1=True), max_steps=200000,
                throw=False)
            good = ((sol.result == diffrax.RESULTS.successful)
                    | (sol.result == diffrax.RESULTS.event_occurred))
            # the result's index, for the reason of a failure (RESULTS' order)
            return (sol.ts, sol.ys, sol.event_mask, good, sol.result._value,
                    sol.stats['num_steps'], sol.stats['num_accepted_steps'],
                    sol.stats['num_rejected_steps'])

        self._solve = jax.jit(solve)
        self.compile_s = None

    def jit_compile(self):
        """Compile the solve (once: the tolerances are traced); return its wall seconds."""
        w0 = time.perf_counter()
        x0 = initial_state(self.tool)
        regions = np.array(valve_regions(x0, self.prm), np.int64)
        ts = np.linspace(0.0, 2e-3, self.CALL_SAMPLES)
        out = self._solve(0.0, 2e-3, x0, regions, ts, self.rtol, self.atol)
        out[1].block_until_ready()
        self.compile_s = time.perf_counter() - w0
        return self.compile_s

    def set_tolerance(self, rtol):
        """Use rtol = atol scale ``rtol`` (None: the twin's); no recompile."""
        self.rtol, atol = tolerances(self.tool, rtol, rtol)
        self.atol = np.where(np.isfinite(atol), atol, UNCONTROLLED_SCALE)

    def solve(self, t_end):
        """Solve from rest to ``t_end``; returns the dict of numbalsoda_solve's keys."""
        if self.compile_s is None:
            self.jit_compile()
        x = initial_state(self.tool)
        regions = np.array(valve_regions(x, self.prm), np.int64)
        n = int(round(t_end / SAMPLE_S)) + 1
        if abs((n - 1) * SAMPLE_S - t_end) > 1e-12:
            n += 1
        grid = np.arange(n) * SAMPLE_S
        grid[-1] = t_end
        samples = np.full((n, N_STATES), np.nan)
        samples[0] = x
        count = {'steps': 0, 'accepted': 0, 'rejected': 0, 'events': 0, 'restarts': 0,
                 'calls': 0}
        t, stall, ok, failure = 0.0, 0, True, None
        w0 = time.perf_counter()
        c0 = time.process_time()      # XLA computes on threads of its own
        while t < t_end:
            k = int(np.searchsorted(grid, t, side='right'))
            ts = grid[k:k + self.CALL_SAMPLES]
            t1 = float(ts[-1])
            ts = np.concatenate([ts, np.full(self.CALL_SAMPLES - ts.size, t1)])
            out = self._solve(t, t1, x, regions, ts, self.rtol, self.atol)
            t_out, y_out, mask, good, code, steps, acc, rej = (np.asarray(v) for v in out)
            count['calls'] += 1
            count['steps'] += int(steps)
            count['accepted'] += int(acc)
            count['rejected'] += int(rej)
            if not bool(good):
                ok = False
                failure = 'diffrax result %d (%s) at t = %.6f s' % (
                    int(code), _result_message(int(code)), t)
                break
            # ts, then the end (t1 or the event), then inf for the ts past an event
            fin = np.flatnonzero(np.isfinite(t_out))
            last = fin[-1]
            t_stop = float(t_out[last])
            x = np.array(y_out[last])
            keep = fin[:-1][fin[:-1] < min(self.CALL_SAMPLES, n - k)]
            samples[k + keep] = y_out[keep]
            if not bool(mask):
                t = t_stop
                continue
            fired = self._fired(x, regions)
            x, regions = self._transition(x, regions, fired)
            count['events'] += fired.size
            stall = stall + 1 if t_stop - t <= 1e-13 * max(1.0, t) else 0
            if stall > STALLED_RESTARTS:
                ok = False
                failure = 'stalled at t = %.6f s' % t
                break
            t = t_stop
            count['restarts'] += 1
        cpu = time.process_time() - c0
        wall = time.perf_counter() - w0
        samples[-1] = x
        check_relief_shut(samples, self.prm)
        return {'t': grid, 'x': samples, 'final_state': x, 'cpu_s': cpu, 'wall_s': wall,
                'success': ok and t >= t_end, 'rhs_evaluations': None,
                'steps': count['accepted'], 'attempts': count['steps'],
                'rejected': count['rejected'], 'valve_events': count['events'],
                'restarts': count['restarts'], 'solves': count['calls'],
                'jacobians': None, 'lu_factorisations': None,
                'compile_s': self.compile_s, 'failure': failure,
                'library': 'diffrax %s %s (JAX %s, CPU)' % (
                    _version('diffrax'), self.solver_name, _version('jax'))}

    def _fired(self, x, regions):
        """Return the slots at the event: within round-off of the largest, at zero."""
        g = np.asarray(self._slots(x, regions))
        top = g.max()
        return np.flatnonzero(g >= top - 1e-9 * max(1.0, abs(top)))

    def _transition(self, x, regions, fired):
        slots = np.zeros(4, np.bool_)
        slots[fired] = True
        y = np.array(x, dtype=float)
        reg = np.array(regions, np.int64)
        _land(y, self.prm, reg, slots, 4)
        return y, reg


def _result_message(code):
    """Return the first line of diffrax's message for result ``code``, if it has one."""
    import diffrax
    messages = getattr(diffrax.RESULTS, '_index_to_message', None)
    if not messages or not 0 <= code < len(messages):
        return '?'
    return messages[code].splitlines()[0] if messages[code] else 'successful'


def diffrax_solve(tool, t_end, rtol=None, solver='Kvaerno5'):
    """Compile (timed apart) and run diffrax on the hybrid model to ``t_end``."""
    peer = DiffraxPeer(tool, rtol, solver)
    peer.jit_compile()
    return peer.solve(t_end)
