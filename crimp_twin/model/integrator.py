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

The linear algebra exploits the Jacobian's sparsity (issue 22: a dense 12 x 12 LU and six
dense solves were half the cost of a step).  The matrix G is factored without pivoting
over the fill pattern of the nonzeros seen so far (``symbolic``), in the natural state
order; a pivot that is tiny against its row, or not finite, falls back to the dense LU
with partial pivoting for that step.  A Jacobian entry outside the known pattern grows
the pattern before the step is factored, so nothing is ever dropped, and the result does
not depend on when the pattern grew: the sparse elimination performs the operations of a
dense unpivoted one on the entries that can be nonzero.  The step-size controller is the
predictive (Gustafsson) one of Hairer and Wanner's RODAS, with no growth right after a
rejection (docs/model.md, numerics).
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

# Step-size controller: h_new = SAFETY h err^-1/4, limited to [FAC_MIN, FAC_MAX] h, and
# after an accepted step at most the predictive (Gustafsson) proposal
# SAFETY h (h / h_prev) (err_prev / err^2)^1/4, as in RODAS.  Measured on the as-is crimp
# (bench/integrator_profile.py): the plain I controller rejected 22 % of its attempts at
# the valve events; the predictive one takes a few more accepted steps but 7 % fewer
# attempts.  (A PI controller, ALPHA = 0.7/4, BETA = 0.4/4, was slower than either.)
SAFETY = 0.9
FAC_MIN = 0.2
FAC_MAX = 6.0
# A pivot of the unpivoted sparse LU smaller than this fraction of its row's largest
# entry in G sends the step to the dense LU with partial pivoting.
PIVOT_TOL = 1e-10
ABS_BITS = np.int64(0x7FFFFFFFFFFFFFFF)   # all bits of a double but the sign

# How ``factor_g`` factored G.
SPARSE = 0
DENSE = 1
SINGULAR = 2

# Integer status codes returned by ``advance``.
OK = 0
STEP_TOO_SMALL = 1
NON_FINITE = 2

# Indices in the integer statistics array.
ST_STEPS = 0
ST_REJECTS = 1
ST_RHS = 2
ST_JAC = 3
ST_DENSE = 4    # steps factored by the dense, pivoting LU (a tiny sparse pivot)
N_STATS = 5

# Fields of the controller memory (the last item of the work tuple), kept across calls.
M_ERR = 0       # error norm of the last accepted step (floored)
M_H = 1         # size of the last accepted step [s], 0 before the first
M_REJECTED = 2  # 1 if the last attempt was rejected
N_MEMORY = 3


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
def symbolic(pat, lptr, lrows, uptr, ucols, rptr, rcols):
    """
    Fill pattern of the unpivoted LU of a matrix whose nonzeros are ``pat`` (int8, n x n).

    Fills the index lists ``sparse_factor`` and ``sparse_solve`` walk: for each pivot k
    the rows below it in L's column k (lrows[lptr[k]:lptr[k + 1]]) and the columns right
    of it in U's row k (ucols[uptr[k]:uptr[k + 1]]); for each row i the columns left of
    it in L's row i (rcols[rptr[i]:rptr[i + 1]]).
    """
    n = pat.shape[0]
    fill = pat.copy()
    for k in range(n):
        fill[k, k] = 1
        for i in range(k + 1, n):
            if fill[i, k] != 0:
                for j in range(k + 1, n):
                    if fill[k, j] != 0:
                        fill[i, j] = 1
    a = 0
    b = 0
    c = 0
    for k in range(n):
        lptr[k] = a
        uptr[k] = b
        rptr[k] = c
        for i in range(k + 1, n):
            if fill[i, k] != 0:
                lrows[a] = i
                a += 1
        for j in range(k + 1, n):
            if fill[k, j] != 0:
                ucols[b] = j
                b += 1
        for j in range(k):
            if fill[k, j] != 0:
                rcols[c] = j
                c += 1
    lptr[n] = a
    uptr[n] = b
    rptr[n] = c


@kernel
def sparse_factor(lu, rowmax, shift, dinv, lptr, lrows, uptr, ucols):
    """
    In-place unpivoted LU over the fill pattern; False on a tiny or non-finite pivot.

    The matrix is shift I - J; ``rowmax`` holds each row's largest |J|, so the scale of
    row k is max(rowmax[k], shift) (within a factor 2 of the row's largest entry).
    ``dinv`` receives the reciprocals of the pivots.
    """
    n = lu.shape[0]
    for k in range(n):
        d = lu[k, k]
        if not (abs(d) > PIVOT_TOL * max(rowmax[k], shift)) or not math.isfinite(d):
            return False
        inv = 1.0 / d
        dinv[k] = inv
        for q in range(lptr[k], lptr[k + 1]):
            i = lrows[q]
            lik = lu[i, k] * inv
            lu[i, k] = lik
            if lik != 0.0:
                for r in range(uptr[k], uptr[k + 1]):
                    j = ucols[r]
                    lu[i, j] -= lik * lu[k, j]
    return True


@kernel
def sparse_solve(lu, dinv, rptr, rcols, uptr, ucols, b):
    """Solve with the factors of ``sparse_factor``, overwriting b."""
    n = lu.shape[0]
    for i in range(n):
        s = b[i]
        for q in range(rptr[i], rptr[i + 1]):
            s -= lu[i, rcols[q]] * b[rcols[q]]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for q in range(uptr[i], uptr[i + 1]):
            s -= lu[i, ucols[q]] * b[ucols[q]]
        b[i] = s * dinv[i]


@kernel
def make_work(n):
    """
    Scratch arrays for ``advance``.

    (f, jac, lu, piv, k[6], y, xnew, sparse, memory): ``sparse`` holds the nonzero
    pattern seen so far and its complement mask, the row scales (as the bits of
    doubles), the pivot reciprocals and the pointers and index lists of ``symbolic``
    (rows: L by columns, U by rows, L by rows; the first n + 1 columns the pointers);
    ``memory`` the controller's state across calls (M_ERR, M_H, M_REJECTED), reset with
    ``reset_memory``.
    """
    memory = np.empty(N_MEMORY)
    reset_memory(memory)
    pat = np.zeros((n, n), np.int8)
    outmask = np.empty((n, n), np.int64)
    outmask[:, :] = ABS_BITS
    index = np.zeros((3, n + 1 + n * n), np.int64)   # pointers, then lists
    ptr, lists = index[:, :n + 1], index[:, n + 1:]
    symbolic(pat, ptr[0], lists[0], ptr[1], lists[1], ptr[2], lists[2])
    sparse = (pat, outmask, np.zeros(n, np.int64), np.zeros(n), index)
    return (np.empty(n), np.zeros((n, n)), np.empty((n, n)), np.empty(n, np.int64),
            np.empty((6, n)), np.empty(n), np.empty(n), sparse, memory)


@kernel
def reset_memory(memory):
    """Forget the step-size history (a restart from rest)."""
    memory[M_ERR] = 1.0
    memory[M_H] = 0.0
    memory[M_REJECTED] = 0.0


@kernel
def _build_g(jac, jbits, inv, lu, pat, outmask, rowbits):
    """
    G = I / (h gamma) - J into ``lu``; returns True if J has a nonzero outside ``pat``.

    Works on the bit patterns of J (``jbits``, an int64 view of ``jac``) so that the
    loops have no branches: ``outmask`` is all ones but the sign bit outside the
    pattern, a nonzero (or NaN) entry there leaves bits in the OR; ``rowbits`` receives
    each row's largest |J| as the bits of a double (for non-negative doubles the integer
    order is the numeric order, and a NaN compares above infinity).  A growth adds the
    new entries to ``pat`` and clears their mask.
    """
    n = jac.shape[0]
    acc = np.int64(0)
    for i in range(n):
        m = np.int64(0)
        for j in range(n):
            b = jbits[i, j]
            acc |= b & outmask[i, j]
            a = b & ABS_BITS
            m = a if a > m else m
            lu[i, j] = -jac[i, j]
        lu[i, i] += inv
        rowbits[i] = m
    if acc == 0:
        return False
    for i in range(n):
        for j in range(n):
            if jbits[i, j] & outmask[i, j] != 0:
                pat[i, j] = 1
                outmask[i, j] = 0
    return True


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
    f, jac, lu, piv, k, y, xnew, sparse, memory = work
    # the arrays and views of the LU once per call, not per step (a tuple or a view made
    # per call of a kernel costs as much as the sparse solve itself)
    pat, outmask, rowbits, dinv, index = sparse
    jbits = jac.view(np.int64)
    rowmax = rowbits.view(np.float64)
    m = jac.shape[0] + 1
    lptr, uptr, rptr = index[0, :m], index[1, :m], index[2, :m]
    lrows, ucols, rcols = index[0, m:], index[1, m:], index[2, m:]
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
        if _build_g(jac, jbits, inv, lu, pat, outmask, rowbits):
            symbolic(pat, lptr, lrows, uptr, ucols, rptr, rcols)
        how = SPARSE
        if not sparse_factor(lu, rowmax, inv, dinv, lptr, lrows, uptr, ucols):
            how = DENSE
            stats[ST_DENSE] += 1
            _build_g(jac, jbits, inv, lu, pat, outmask, rowbits)
            if not lu_factor(lu, piv):
                h = 0.25 * hs
                stats[ST_REJECTS] += 1
                memory[M_REJECTED] = 1.0
                continue
        ih = 1.0 / hs
        # stage 1
        for i in range(n):
            k[0, i] = f[i]
        _solve(how, lu, piv, dinv, rptr, rcols, uptr, ucols, k[0])
        # stage 2
        for i in range(n):
            y[i] = x[i] + A21 * k[0, i]
        rhs_jac(y, u, prm, k[1], jac, False)
        for i in range(n):
            k[1, i] += C21 * ih * k[0, i]
        _solve(how, lu, piv, dinv, rptr, rcols, uptr, ucols, k[1])
        # stage 3
        for i in range(n):
            y[i] = x[i] + A31 * k[0, i] + A32 * k[1, i]
        rhs_jac(y, u, prm, k[2], jac, False)
        for i in range(n):
            k[2, i] += ih * (C31 * k[0, i] + C32 * k[1, i])
        _solve(how, lu, piv, dinv, rptr, rcols, uptr, ucols, k[2])
        # stage 4
        for i in range(n):
            y[i] = x[i] + A41 * k[0, i] + A42 * k[1, i] + A43 * k[2, i]
        rhs_jac(y, u, prm, k[3], jac, False)
        for i in range(n):
            k[3, i] += ih * (C41 * k[0, i] + C42 * k[1, i] + C43 * k[2, i])
        _solve(how, lu, piv, dinv, rptr, rcols, uptr, ucols, k[3])
        # stage 5
        for i in range(n):
            y[i] = x[i] + A51 * k[0, i] + A52 * k[1, i] + A53 * k[2, i] + A54 * k[3, i]
        rhs_jac(y, u, prm, k[4], jac, False)
        for i in range(n):
            k[4, i] += ih * (C51 * k[0, i] + C52 * k[1, i] + C53 * k[2, i] + C54 * k[3, i])
        _solve(how, lu, piv, dinv, rptr, rcols, uptr, ucols, k[4])
        # stage 6 (stiffly accurate: y6 = y5 + k5)
        for i in range(n):
            y[i] = y[i] + k[4, i]
        rhs_jac(y, u, prm, k[5], jac, False)
        for i in range(n):
            k[5, i] += ih * (C61 * k[0, i] + C62 * k[1, i] + C63 * k[2, i] + C64 * k[3, i]
                             + C65 * k[4, i])
        _solve(how, lu, piv, dinv, rptr, rcols, uptr, ucols, k[5])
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
            memory[M_REJECTED] = 1.0
            continue
        if err <= 1.0:
            for i in range(n):
                x[i] = xnew[i]
            t = t + hs if not last else t_end
            stats[ST_STEPS] += 1
            err = max(err, 1e-10)
            fac = min(FAC_MAX, max(FAC_MIN, SAFETY * err ** -0.25))
            if memory[M_H] > 0.0:
                # predictive controller (Gustafsson), as RODAS: h / h_prev (e_prev / e^2)^1/4
                gus = SAFETY * (hs / memory[M_H]) * (memory[M_ERR] / (err * err)) ** 0.25
                fac = min(fac, max(FAC_MIN, gus))
            if memory[M_REJECTED] > 0.0:
                fac = min(fac, 1.0)
            memory[M_H] = hs
            memory[M_ERR] = max(err, 1e-2)
            memory[M_REJECTED] = 0.0
            hnew = hs * fac
            if last:
                # keep the natural step for the next span, not the clipped one
                h = min(max(hnew, h), hmax)
            else:
                h = min(hnew, hmax)
            need_jac = True
        else:
            # x is unchanged: f and the Jacobian at x stay valid for the retry
            h = hs * max(FAC_MIN, SAFETY * err ** -0.25)
            stats[ST_REJECTS] += 1
            memory[M_REJECTED] = 1.0
    return OK, h


@kernel
def _solve(how, lu, piv, dinv, rptr, rcols, uptr, ucols, b):
    """Solve G x = b with this step's factors (sparse, or dense after a fallback)."""
    if how == DENSE:
        lu_solve(lu, piv, b)
    else:
        sparse_solve(lu, dinv, rptr, rcols, uptr, ucols, b)


@kernel
def factor_g(work, shift):
    """
    Factor G = shift I - J, J in ``work``'s jac: SPARSE, DENSE (the fallback) or SINGULAR.

    The sparse LU first (growing the pattern if J has new nonzeros); on a tiny pivot the
    dense LU with partial pivoting.  ``solve_g`` then solves with the factors.  (``advance``
    does the same inline, on arrays it unpacks once per call.)
    """
    jac, lu, piv, sparse = work[1], work[2], work[3], work[7]
    pat, outmask, rowbits, dinv, index = sparse
    m = jac.shape[0] + 1
    jbits = jac.view(np.int64)
    if _build_g(jac, jbits, shift, lu, pat, outmask, rowbits):
        symbolic(pat, index[0, :m], index[0, m:], index[1, :m], index[1, m:], index[2, :m],
                 index[2, m:])
    if sparse_factor(lu, rowbits.view(np.float64), shift, dinv, index[0, :m], index[0, m:],
                     index[1, :m], index[1, m:]):
        return SPARSE
    _build_g(jac, jbits, shift, lu, pat, outmask, rowbits)
    return DENSE if lu_factor(lu, piv) else SINGULAR


@kernel
def solve_g(work, how, b):
    """Solve G x = b in place with the factors ``factor_g`` left (``how``: its result)."""
    lu, piv, sparse = work[2], work[3], work[7]
    if how == DENSE:
        lu_solve(lu, piv, b)
        return
    dinv, index = sparse[3], sparse[4]
    m = lu.shape[0] + 1
    sparse_solve(lu, dinv, index[2, :m], index[2, m:], index[1, :m], index[1, m:], b)
