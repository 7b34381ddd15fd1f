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
Compiled Rodas4 integrator with error control, LU and step-size memory.

Rodas4 (Hairer and Wanner, Solving ODEs II, Sect. IV.7) is a six-stage, L-stable,
stiffly accurate Rosenbrock method of order 4 with an embedded order-3 estimate.  Each
step costs one analytic Jacobian, one LU factorisation and six right-hand sides, with
no Newton iteration: a fixed, predictable cost, which suits a real-time stepper.  The
coefficients below are those of the book, in the formulation
G = I / (h gamma) - J,  G k_i = f(x + sum_j a_ij k_j) + sum_j (c_ij / h) k_j,
x_new = x + sum_j m_j k_j,  err = k_6.
Being a one-step method it restarts for free at every input change and sample time.
"""

import math

import numpy as np

from ._jit import kernel
from .rhs import rhs_jac

GAMMA = 0.25
A21 = 1.544
A31 = 0.9466785280815826
A32 = 0.2557011698983284
A41 = 3.314825187068521
A42 = 2.896124015972201
A43 = 0.9986419139977817
A51 = 1.221224509226641
A52 = 6.019134481288629
A53 = 12.53708332932087
A54 = -0.6878860361058950
C21 = -5.6688
C31 = -2.430093356833875
C32 = -0.2063599157091915
C41 = -0.1073529058151375
C42 = -9.594562251023355
C43 = -20.47028614809616
C51 = 7.496443313967647
C52 = -10.24680431464352
C53 = -33.99990352819905
C54 = 11.70890893206160
C61 = 8.083246795921522
C62 = -7.981132988064893
C63 = -31.52159432874371
C64 = 16.31930543123136
C65 = -6.058818238834054

# Step-size controller h_new = 0.9 h err^-ALPHA err_prev^BETA.  A PI controller
# (ALPHA = 0.7/4, BETA = 0.4/4) was measured here: fewer rejections but more steps and
# more time in all; the plain I controller (BETA = 0) is kept.
PI_ALPHA = 0.25
PI_BETA = 0.0

# Integer status codes returned by ``advance``.
OK = 0
STEP_TOO_SMALL = 1
NON_FINITE = 2

# Indices in the integer statistics array.
ST_STEPS = 0
ST_REJECTS = 1
ST_RHS = 2
ST_JAC = 3
N_STATS = 4


@kernel
def lu_factor(a, piv):
    """In-place LU factorisation with partial pivoting; returns False if singular."""
    n = a.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            v = abs(a[i, k])
            if v > big:
                big = v
                p = i
        piv[k] = p
        if big == 0.0 or not math.isfinite(big):
            return False
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            lik = a[i, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= lik * a[k, j]
    return True


@kernel
def lu_solve(a, piv, b):
    """Solve with the factors of ``lu_factor``, overwriting b."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]


@kernel
def make_work(n):
    """
    Scratch arrays for ``advance``: (f, jac, lu, piv, k[6], y, xnew, memory).

    ``memory[0]`` keeps the error norm of the last accepted step for the PI controller.
    """
    memory = np.empty(1)
    memory[0] = 1.0
    return (np.empty(n), np.empty((n, n)), np.empty((n, n)), np.empty(n, np.int64),
            np.empty((6, n)), np.empty(n), np.empty(n), memory)


@kernel
def advance(x, t, t_end, u, prm, rtol, atol, h, hmax, stats, work):
    """
    Integrate x' = f(x, u) from t to exactly t_end with inputs u held constant.

    Parameters
    ----------
    x : ndarray, shape (n,)
        State, overwritten with the state at t_end.
    t, t_end : float
        Start and end time [s].
    u : ndarray
        Inputs, constant over the span.
    prm : ndarray
        Packed parameters.
    rtol : float
        Relative tolerance.
    atol : ndarray, shape (n,)
        Absolute tolerance per state, in the state's units.
    h : float
        Proposed first step [s] (the value returned by the previous call).
    hmax : float
        Largest step allowed [s].
    stats : ndarray of int64
        Counters (steps, rejections, rhs and Jacobian evaluations), incremented.
    work : tuple
        Scratch arrays from ``make_work``.

    Returns
    -------
    status : int
        OK, STEP_TOO_SMALL or NON_FINITE.
    h_next : float
        Step proposal for the next call [s].

    """
    f, jac, lu, piv, k, y, xnew, memory = work
    n = x.shape[0]
    h = min(h, hmax)
    need_jac = True
    while t < t_end:
        remaining = t_end - t
        if remaining <= 1e-13 * max(1.0, abs(t_end)):
            break  # round-off left of the span: t is t_end to working precision
        # stretch a step that would leave a sliver, split one that would leave a short one
        last = h >= 0.99 * remaining
        hs = remaining if last else min(h, 0.5 * remaining) if h > 0.5 * remaining else h
        if hs < 1e-14 * max(1.0, abs(t)) + 1e-15:
            return STEP_TOO_SMALL, h
        if need_jac:
            rhs_jac(x, u, prm, f, jac, True)
            stats[ST_RHS] += 1
            stats[ST_JAC] += 1
            need_jac = False
        inv = 1.0 / (hs * GAMMA)
        for i in range(n):
            for j in range(n):
                lu[i, j] = -jac[i, j]
            lu[i, i] += inv
        if not lu_factor(lu, piv):
            h = 0.25 * hs
            stats[ST_REJECTS] += 1
            continue
        ih = 1.0 / hs
        # stage 1
        for i in range(n):
            k[0, i] = f[i]
        lu_solve(lu, piv, k[0])
        # stage 2
        for i in range(n):
            y[i] = x[i] + A21 * k[0, i]
        rhs_jac(y, u, prm, k[1], jac, False)
        for i in range(n):
            k[1, i] += C21 * ih * k[0, i]
        lu_solve(lu, piv, k[1])
        # stage 3
        for i in range(n):
            y[i] = x[i] + A31 * k[0, i] + A32 * k[1, i]
        rhs_jac(y, u, prm, k[2], jac, False)
        for i in range(n):
            k[2, i] += ih * (C31 * k[0, i] + C32 * k[1, i])
        lu_solve(lu, piv, k[2])
        # stage 4
        for i in range(n):
            y[i] = x[i] + A41 * k[0, i] + A42 * k[1, i] + A43 * k[2, i]
        rhs_jac(y, u, prm, k[3], jac, False)
        for i in range(n):
            k[3, i] += ih * (C41 * k[0, i] + C42 * k[1, i] + C43 * k[2, i])
        lu_solve(lu, piv, k[3])
        # stage 5
        for i in range(n):
            y[i] = x[i] + A51 * k[0, i] + A52 * k[1, i] + A53 * k[2, i] + A54 * k[3, i]
        rhs_jac(y, u, prm, k[4], jac, False)
        for i in range(n):
            k[4, i] += ih * (C51 * k[0, i] + C52 * k[1, i] + C53 * k[2, i] + C54 * k[3, i])
        lu_solve(lu, piv, k[4])
        # stage 6 (stiffly accurate: y6 = y5 + k5)
        for i in range(n):
            y[i] = y[i] + k[4, i]
        rhs_jac(y, u, prm, k[5], jac, False)
        for i in range(n):
            k[5, i] += ih * (C61 * k[0, i] + C62 * k[1, i] + C63 * k[2, i] + C64 * k[3, i]
                             + C65 * k[4, i])
        lu_solve(lu, piv, k[5])
        stats[ST_RHS] += 5
        err = 0.0
        finite = True
        for i in range(n):
            xnew[i] = y[i] + k[5, i]
            sc = atol[i] + rtol * max(abs(x[i]), abs(xnew[i]))
            e = k[5, i] / sc
            err += e * e
            if not math.isfinite(xnew[i]):
                finite = False
        err = math.sqrt(err / n)
        if not finite or not math.isfinite(err):
            h = 0.1 * hs
            stats[ST_REJECTS] += 1
            continue
        if err <= 1.0:
            for i in range(n):
                x[i] = xnew[i]
            t = t + hs if not last else t_end
            stats[ST_STEPS] += 1
            # PI step-size control (Gustafsson): fewer rejections than the I controller
            err = max(err, 1e-10)
            fac = 0.9 * err ** -PI_ALPHA * memory[0] ** PI_BETA
            memory[0] = max(err, 1e-4)
            hnew = hs * min(6.0, max(0.2, fac))
            if last:
                # keep the natural step for the next span, not the clipped one
                h = min(max(hnew, h), hmax)
            else:
                h = min(hnew, hmax)
            need_jac = True
        else:
            # x is unchanged: f and the Jacobian at x stay valid for the retry
            h = hs * max(0.2, 0.9 * err ** -0.25)
            stats[ST_REJECTS] += 1
    return OK, h
