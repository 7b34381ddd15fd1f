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
Bounded calibration of dotted parameters, with the identifiability at the optimum.

Generic over what is fitted: a ``Problem`` names the free parameters (each declares
``bounds`` and ``basis`` in the parameter file), optional ties (a parameter that follows
another), and a residual function of the raw parameter document.  ``fit`` minimises
the residuals plus a weak prior that pulls each parameter to its starting (assumed)
value, by scipy's bounded trust-region least squares on parameters normalised to their
bounds (z = (theta - lo) / (hi - lo) in [0, 1]: the fit can never leave them), with a
forward-difference Jacobian evaluated in parallel processes.

At the optimum it reports, from that Jacobian: the sensitivity of every residual to a
full-range move of every parameter, the posterior covariance (J^T J)^-1 of the
normalised parameters with its correlations, a 95 % interval per parameter, and
whether the data pin each parameter down (posterior spread under half the prior's).
"""

import contextlib
import dataclasses
import multiprocessing
import sys
import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .config import apply_overrides, bounded_parameters
from .model.params import ParamError


@dataclasses.dataclass(frozen=True)
class FreeParameter:
    """A parameter the calibration may move, within [lo, hi] for the stated basis."""

    key: str
    start: float
    lo: float
    hi: float
    basis: str

    def value(self, z):
        return self.lo + float(z) * (self.hi - self.lo)

    def z(self, value):
        return (float(value) - self.lo) / (self.hi - self.lo)


def free_parameters(doc, keys: Sequence[str]) -> List[FreeParameter]:
    """Return the named parameters of ``doc`` with their declared bounds (else ParamError)."""
    declared = bounded_parameters(doc)
    out = []
    for key in keys:
        if key not in declared:
            raise ParamError('%s: cannot be fitted: the parameter file declares no bounds for '
                             'it (bounded: %s)' % (key, ', '.join(sorted(declared))))
        value, lo, hi, basis = declared[key]
        start = min(max(float(value), lo), hi)
        out.append(FreeParameter(key, start, lo, hi, basis))
    return out


@dataclasses.dataclass(frozen=True)
class Problem:
    """
    What to fit: free parameters, ties, and ``residual_fn(doc) -> (r, info)``.

    ``battery`` (pack.Pack, optional): the pack in the loop of every model run, passed
    on as ``residual_fn(doc, battery=battery)``; None (the default) calls
    ``residual_fn(doc)``, the ideal source.
    """

    doc: dict
    free: Tuple[FreeParameter, ...]
    residual_fn: Callable
    residual_names: Tuple[str, ...]
    ties: Tuple[Tuple[str, str], ...] = ()
    prior_weight: float = 1.0
    battery: Optional[object] = None

    def overrides(self, values):
        over = [(p.key, float(v)) for p, v in zip(self.free, values)]
        lookup = dict(over)
        over += [(dst, lookup[src]) for dst, src in self.ties]
        return over

    def document(self, values):
        return apply_overrides(self.doc, self.overrides(values))

    def evaluate_z(self, z):
        """Residuals (data rows, then prior rows) and the info dict at normalised z."""
        values = [p.value(zi) for p, zi in zip(self.free, z)]
        try:
            doc = self.document(values)
            r, info = (self.residual_fn(doc) if self.battery is None
                       else self.residual_fn(doc, battery=self.battery))
            r = np.asarray(r, dtype=float)
            if not np.all(np.isfinite(r)):
                raise ValueError('non-finite residual')
        except Exception as exc:  # noqa: B902  (a failed model run is a large residual)
            r = np.full(len(self.residual_names), 1e3)
            info = {'error': '%s: %s' % (type(exc).__name__, exc)}
        z0 = np.array([p.z(p.start) for p in self.free])
        prior = self.prior_weight * (np.asarray(z, dtype=float) - z0)
        return np.concatenate([r, prior]), info


_WORKER_PROBLEM = []  # a pool worker's Problem, given once when the worker starts


def _start_worker(problem):
    _WORKER_PROBLEM[:] = [problem]


def _eval_job(z):
    return _WORKER_PROBLEM[0].evaluate_z(z)[0]


@dataclasses.dataclass
class FitResult:
    """Outcome of ``fit``: values, residuals, Jacobian and identifiability."""

    free: Tuple[FreeParameter, ...]
    values: np.ndarray
    residuals: np.ndarray          # data rows only
    residual_names: Tuple[str, ...]
    info: dict
    jacobian: np.ndarray           # d(data residual) / d(z), z normalised to the bounds
    covariance_z: np.ndarray       # posterior (J^T J)^-1, prior rows included
    evaluations: int
    status: str
    wall_time_s: float
    start_residuals: np.ndarray
    start_info: dict
    prior_weight: float = 1.0
    converged: bool = True         # least squares met a tolerance (not the evaluation cap)

    def parameter_table(self) -> Dict[str, dict]:
        sd = np.sqrt(np.maximum(np.diag(self.covariance_z), 0.0))
        out = {}
        for i, p in enumerate(self.free):
            span = p.hi - p.lo
            v = float(self.values[i])
            lo = max(p.lo, v - 1.96 * sd[i] * span)
            hi = min(p.hi, v + 1.96 * sd[i] * span)
            z = p.z(v)
            out[p.key] = {
                'initial': p.start, 'value': v, 'bounds': [p.lo, p.hi], 'basis': p.basis,
                'ci95': [lo, hi], 'at_bound': bool(z < 1e-3 or z > 1.0 - 1e-3),
                'posterior_sd_of_range': float(sd[i]),
                'pinned_by_data': bool(sd[i] < 0.5 / self.prior_weight),
            }
        return out

    def with_noise(self, groups, blocks=8, systematic=None):
        """
        Return a copy whose covariance reflects the errors of the residuals at the optimum.

        ``groups`` are slices of data rows that form one time series each (one recorded
        signal).  The covariance from ``fit`` assumes every data row has unit variance
        and is independent; for a recording neither holds.  Two estimates are added:

        * noise: each group's rows rescaled by their own RMS at the optimum times the
          square root of their integrated autocorrelation time, so that a smooth misfit
          counts as few independent samples;
        * systematic: linearised delete-one jackknifes, over ``blocks`` contiguous
          blocks of every group and over the groups (signals, bags) themselves.  An
          error the fit absorbs into a parameter (a biased instrument, an unmodelled
          effect) leaves no trace in the residuals, but the signals and the phases of
          the crimp then disagree on the parameter, and the jackknife spread measures
          that disagreement;
        * ``systematic`` (optional, one value per data row): a known uncertainty of the
          residuals themselves (e.g. of a signal derived from coarse samples),
          propagated through the linearised fit as a bias of either sign.
        """
        jac = np.array(self.jacobian, dtype=float)
        n = len(self.free)
        prior = self.prior_weight ** 2 * np.eye(n)
        scaled = jac.copy()
        chunks = []
        for g in groups:
            r = self.residuals[g]
            if r.size == 0:
                continue
            sigma = max(float(np.sqrt(np.mean(r * r))), 1e-12)
            scaled[g] = jac[g] / (sigma * np.sqrt(autocorrelation_time(r)))
            idx = np.arange(g.start, g.stop)
            chunks += [c for c in np.array_split(idx, min(blocks, idx.size)) if c.size]
        cov_noise = _inverse(scaled.T @ scaled + prior)
        whole = [np.arange(g.start, g.stop) for g in groups if g.stop > g.start]
        cov = cov_noise + self._jackknife(chunks, prior) + self._jackknife(whole, prior)
        if systematic is not None:
            shift = _inverse(jac.T @ jac + prior) @ (jac.T @ np.asarray(systematic, float))
            cov = cov + np.outer(shift, shift)
        return dataclasses.replace(self, covariance_z=cov)

    def _jackknife(self, chunks, prior):
        """Linearised delete-one jackknife covariance of z over row ``chunks``."""
        n = len(self.free)
        if len(chunks) < 2:
            return np.zeros((n, n))
        jac = self.jacobian
        full = jac.T @ jac + prior
        d = np.array([_inverse(full - jac[c].T @ jac[c]) @ (jac[c].T @ self.residuals[c])
                      for c in chunks])
        d -= d.mean(axis=0)
        return (len(chunks) - 1) / len(chunks) * (d.T @ d)

    def correlations(self, threshold=0.8):
        """Pairs of parameters whose posterior correlation exceeds ``threshold``."""
        sd = np.sqrt(np.maximum(np.diag(self.covariance_z), 1e-300))
        corr = self.covariance_z / np.outer(sd, sd)
        pairs = []
        for i in range(len(self.free)):
            for j in range(i + 1, len(self.free)):
                if abs(corr[i, j]) >= threshold:
                    pairs.append((self.free[i].key, self.free[j].key, float(corr[i, j])))
        return sorted(pairs, key=lambda t: -abs(t[2]))

    def sensitivities(self) -> Dict[str, Dict[str, float]]:
        """d(residual, in tolerances) for a full-range move of each parameter."""
        return {name: {p.key: float(self.jacobian[i, j]) for j, p in enumerate(self.free)}
                for i, name in enumerate(self.residual_names)}


class _Evaluator:
    """Residuals at z, cached, with a parallel forward-difference Jacobian."""

    def __init__(self, problem, pool, step):
        self.problem = problem
        self.pool = pool
        self.step = step
        self.cache = {}
        self.evaluations = 0

    def _many(self, zs):
        todo = [z for z in zs if tuple(z) not in self.cache]
        if todo:
            # a worker holds the problem from its start: a task is its z alone (a problem
            # with a recording of 10**6 samples pickled with every task took 600 MB)
            res = (self.pool.map(_eval_job, todo) if self.pool
                   else [self.problem.evaluate_z(z)[0] for z in todo])
            self.evaluations += len(todo)
            for z, r in zip(todo, res):
                self.cache[tuple(z)] = r
        return [self.cache[tuple(z)] for z in zs]

    def fun(self, z):
        return self._many([np.asarray(z, dtype=float)])[0]

    def jac(self, z):
        z = np.asarray(z, dtype=float)
        steps = np.where(z + self.step <= 1.0, self.step, -self.step)
        pts = [z]
        for j in range(z.size):
            zp = z.copy()
            zp[j] += steps[j]
            pts.append(zp)
        res = self._many(pts)
        base = res[0]
        return np.column_stack([(res[j + 1] - base) / steps[j] for j in range(z.size)])


@contextlib.contextmanager
def _pool(jobs, problem):
    """Yield a fork pool of ``jobs`` workers holding ``problem`` (None for one job)."""
    if jobs <= 1:
        yield None
        return
    ctx = multiprocessing.get_context('fork' if sys.platform.startswith('linux') else None)
    pool = ctx.Pool(jobs, initializer=_start_worker, initargs=(problem,))
    try:
        yield pool
    finally:
        pool.close()
        pool.join()


def fit(problem: Problem, *, jobs=1, max_nfev=30, step=0.01, loss='soft_l1',
        progress=None, x_scale=1.0, ftol=1e-8, xtol=1e-8, resume=None) -> FitResult:
    """
    Fit ``problem`` within its bounds (see the module docstring).

    ``loss`` is least_squares' loss: the default 'soft_l1' (quadratic within one
    tolerance, linear beyond) keeps a published number that no parameter set inside the
    bounds can meet from dominating every other; 'linear' is plain least squares.
    ``resume`` (one value per free parameter): start the search there, the prior still
    centred on the parameters' ``start`` (a fit continued from an earlier one's result);
    the "start" figures of the result are then those of ``resume``.
    """
    # scipy (slow to import) only when it is needed
    from scipy.optimize import least_squares
    z0 = np.array([p.z(p.start) for p in problem.free])
    if resume is not None:
        z0 = np.clip([p.z(v) for p, v in zip(problem.free, resume)], 0.0, 1.0)
    started = time.perf_counter()
    with _pool(jobs, problem) as pool:
        ev = _Evaluator(problem, pool, step)

        def fun(z):
            r = ev.fun(z)
            if progress:
                progress.write('  cost %.4g after %d evaluations\n'
                               % (0.5 * float(r @ r), ev.evaluations))
            return r

        r0, info0 = problem.evaluate_z(z0)
        sol = least_squares(fun, z0, jac=ev.jac, bounds=(0.0, 1.0), method='trf',
                            x_scale=x_scale, max_nfev=max_nfev, loss=loss, f_scale=1.0,
                            ftol=ftol, xtol=xtol)
        z = np.clip(sol.x, 0.0, 1.0)
        jac_full = ev.jac(z)
    return _result(problem, z, jac_full, ev, str(sol.message), started, (r0, info0),
                   bool(sol.status > 0))


def _restore(ev, z, limit, n_data, eps, progress=None, trust=0.1, rounds=8):
    """
    Return a point where every data residual is within ``limit``, or the closest found.

    Sequential linear programming: at each round the smallest worst excess
    max_i (|r_i + J_i dz| - limit_i) over steps within ``trust`` of the range and inside
    the bounds (scipy's linprog), taken if the model agrees that it is smaller, else the
    trust region is halved.  SLSQP starts from an infeasible point poorly.
    """
    # scipy (slow to import) only when it is needed
    from scipy.optimize import linprog

    def excess(zz):
        r = ev.fun(zz)[:n_data]
        return float(np.max(np.sqrt(r * r + eps * eps) - limit))

    best = excess(z)
    for _ in range(rounds):
        if best <= 0.0 or trust < 1e-3:
            break
        r, jac = ev.fun(z)[:n_data], ev.jac(z)[:n_data]
        n = z.size
        a_ub = np.vstack([np.hstack([jac, -np.ones((n_data, 1))]),
                          np.hstack([-jac, -np.ones((n_data, 1))])])
        b_ub = np.concatenate([limit - r, limit + r])
        bounds = [(max(-trust, -z[j]), min(trust, 1.0 - z[j])) for j in range(n)]
        c = np.zeros(n + 1)
        c[-1] = 1.0
        sol = linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=bounds + [(None, None)],
                      method='highs')
        if not sol.success:
            break
        trial = np.clip(z + sol.x[:n], 0.0, 1.0)
        got = excess(trial)
        if progress:
            progress.write('  restoring: worst excess %.4g (linear %.4g) at trust %g\n'
                           % (got, sol.x[-1], trust))
        if got < best:
            z, best = trial, got
        else:
            trust *= 0.5
    return z


def _result(problem, z, jac_full, ev, status, started, start, converged):
    """Return the FitResult at ``z`` (``start``: residuals and info where it began)."""
    n_data = len(problem.residual_names)
    r, info = problem.evaluate_z(z)
    cov = _inverse(jac_full.T @ jac_full)
    values = np.array([p.value(zi) for p, zi in zip(problem.free, z)])
    return FitResult(free=problem.free, values=values, residuals=r[:n_data],
                     residual_names=problem.residual_names, info=info,
                     jacobian=jac_full[:n_data], covariance_z=cov,
                     evaluations=ev.evaluations + 2, status=status,
                     wall_time_s=time.perf_counter() - started,
                     start_residuals=start[0][:n_data], start_info=start[1],
                     prior_weight=problem.prior_weight, converged=converged)


def fit_no_worse(problem: Problem, today, *, jobs=1, max_iter=30, step=0.01,
                 loss='soft_l1', progress=None, resume=None, ftol=1e-6,
                 eps=1e-3) -> FitResult:
    """
    Minimise ``fit``'s objective with no data residual farther from 0 than in ``today``.

    ``today`` (one value per data row): the residuals of the calibration to improve on;
    constraint i is sqrt(today_i^2 + eps^2) - sqrt(r_i^2 + eps^2) >= 0 (a smooth |r_i| <=
    |today_i|, in tolerances).  Sequential least squares programming (scipy's SLSQP) on
    the normalised parameters in [0, 1], with the forward-difference Jacobian of ``fit``
    (cached, in parallel).  If no parameter set inside the bounds meets every
    constraint, the result says so in its ``status`` (``converged`` False) and is the
    point where the search stopped.  ``resume`` as for ``fit``.
    """
    # scipy (slow to import) only when it is needed
    from scipy.optimize import minimize
    z0 = np.array([p.z(p.start) for p in problem.free])
    if resume is not None:
        z0 = np.clip([p.z(v) for p, v in zip(problem.free, resume)], 0.0, 1.0)
    n_data = len(problem.residual_names)
    limit = np.sqrt(np.asarray(today, dtype=float) ** 2 + eps * eps)
    started = time.perf_counter()
    with _pool(jobs, problem) as pool:
        ev = _Evaluator(problem, pool, step)

        def at(z):
            return np.clip(np.asarray(z, dtype=float), 0.0, 1.0)

        def obj(z):
            r = ev.fun(at(z))
            if progress:
                progress.write('  objective %.6g, worst excess %.3g after %d evaluations\n'
                               % (objective(r, loss), float(np.max(cons(z) * -1.0)),
                                  ev.evaluations))
            return objective(r, loss)

        def obj_grad(z):
            r, jac = ev.fun(at(z)), ev.jac(at(z))
            w = 1.0 / np.sqrt(1.0 + r * r) if loss == 'soft_l1' else np.ones_like(r)
            return jac.T @ (w * r)

        def cons(z):
            r = ev.fun(at(z))[:n_data]
            return limit - np.sqrt(r * r + eps * eps)

        def cons_jac(z):
            r, jac = ev.fun(at(z))[:n_data], ev.jac(at(z))[:n_data]
            return -(r / np.sqrt(r * r + eps * eps))[:, None] * jac

        r0, info0 = problem.evaluate_z(z0)
        z1 = _restore(ev, z0, limit, n_data, eps, progress)
        sol = minimize(obj, z1, jac=obj_grad, method='SLSQP', bounds=[(0.0, 1.0)] * z0.size,
                       constraints=[{'type': 'ineq', 'fun': cons, 'jac': cons_jac}],
                       options={'maxiter': max_iter, 'ftol': ftol})
        z = at(sol.x)
        if np.min(cons(z)) < min(-1e-6, np.min(cons(z1))):
            z = z1      # SLSQP ended farther from feasible than it started: keep the start
        feasible = bool(np.all(cons(z) >= -1e-6))
        jac_full = ev.jac(z)
    met = 'yes' if feasible else 'no'
    status = '%s (SLSQP; every constraint met: %s)' % (sol.message, met)
    return _result(problem, z, jac_full, ev, status, started, (r0, info0),
                   bool(sol.success and feasible))


def linearise(problem: Problem, *, jobs=1, step=0.01) -> FitResult:
    """
    Return the residuals and Jacobian at the starting values, without fitting.

    For an identifiability study: ``parameter_table``, ``with_noise`` and
    ``correlations`` of the result tell what the data would pin down there.
    """
    z0 = np.array([p.z(p.start) for p in problem.free])
    n_data = len(problem.residual_names)
    started = time.perf_counter()
    with _pool(jobs, problem) as pool:
        ev = _Evaluator(problem, pool, step)
        jac = ev.jac(z0)
    r, info = problem.evaluate_z(z0)
    values = np.array([p.start for p in problem.free])
    return FitResult(free=problem.free, values=values, residuals=r[:n_data],
                     residual_names=problem.residual_names, info=info,
                     jacobian=jac[:n_data], covariance_z=_inverse(jac.T @ jac),
                     evaluations=ev.evaluations + 1, status='linearised at the start',
                     wall_time_s=time.perf_counter() - started, start_residuals=r[:n_data],
                     start_info=info, prior_weight=problem.prior_weight)


def _inverse(jtj):
    try:
        return np.linalg.inv(jtj)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(jtj)


def autocorrelation_time(r):
    """
    Integrated autocorrelation time of a series, in samples (1 for white noise).

    The larger of 1 + 2 sum_k rho_k, summed while the autocorrelation rho_k stays
    positive (the initial positive sequence), and twice the lag of its first zero (the
    decorrelation length): the second is the larger, and the safer, for the slowly
    wandering error of a cumulative signal such as an energy.  N / tau is the number
    of independent samples.
    """
    r = np.asarray(r, dtype=float)
    r = r - r.mean()
    n = r.size
    var = float(r @ r)
    if n < 3 or var <= 0.0:
        return 1.0
    f = np.fft.rfft(r, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n] / var
    neg = np.flatnonzero(acf[1:] <= 0.0)
    stop = int(neg[0]) + 1 if neg.size else n
    return max(1.0, 1.0 + 2.0 * float(np.sum(acf[1:stop])), 2.0 * stop)


def cost(residuals):
    """Half the sum of squared residuals (what least squares minimises)."""
    r = np.asarray(residuals, dtype=float)
    return 0.5 * float(r @ r) if r.size else 0.0


def objective(residuals, loss='soft_l1'):
    """
    Return what ``fit`` minimises over ``residuals`` (data and prior rows).

    0.5 sum rho(r^2), rho(s) = 2 (sqrt(1 + s) - 1) for 'soft_l1' (f_scale 1), s for
    'linear' (then it is ``cost``).
    """
    r = np.asarray(residuals, dtype=float)
    if loss == 'linear':
        return cost(r)
    if loss != 'soft_l1':
        raise ValueError('loss: soft_l1 or linear, got %r' % (loss,))
    return float(np.sum(np.sqrt(1.0 + r * r) - 1.0))
