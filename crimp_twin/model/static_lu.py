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
Unrolled unpivoted LU of G = shift I - J on rhs.JAC_PATTERN (generated: do not edit).

Written by scripts/make_static_lu.py from rhs.JAC_PATTERN; test_integrator checks that
it is current.  ``factor`` builds G from J and eliminates, without pivoting and in the
natural state order, on the 76 entries of the pattern's fill (diagonal included),
refusing a pivot tiny against its row; ``solve`` solves with those factors; ``outside``
tells whether J has a nonzero the pattern lacks.  The integrator (``factor_g``) uses
them while every nonzero of J lies in the pattern and the pivots pass, and the dense LU
with partial pivoting otherwise.
"""

import math

import numpy as np

from ._jit import kernel

ABS_BITS = np.int64(0x7FFFFFFFFFFFFFFF)   # all bits of a double but the sign
N = 14
# (row, column) of the entries of the fill pattern, row by row
FILL = (
    (0, 0), (0, 2),
    (1, 1), (1, 2),
    (2, 0), (2, 1), (2, 2), (2, 3),
    (3, 1), (3, 2), (3, 3), (3, 4), (3, 6), (3, 8),
    (4, 4), (4, 5),
    (5, 3), (5, 4), (5, 5), (5, 6), (5, 8),
    (6, 6), (6, 7),
    (7, 3), (7, 4), (7, 5), (7, 6), (7, 7), (7, 8),
    (8, 3), (8, 4), (8, 5), (8, 6), (8, 7), (8, 8), (8, 9), (8, 10),
    (9, 9), (9, 10),
    (10, 8), (10, 9), (10, 10),
    (11, 0), (11, 1), (11, 2), (11, 3), (11, 4), (11, 5), (11, 6), (11, 7), (11, 8), (11, 9),
    (11, 10), (11, 11),
    (12, 0), (12, 2), (12, 3), (12, 4), (12, 5), (12, 6), (12, 7), (12, 8), (12, 9), (12, 10),
    (12, 12),
    (13, 0), (13, 2), (13, 3), (13, 4), (13, 5), (13, 6), (13, 7), (13, 8), (13, 9), (13, 10),
    (13, 13)
)
# (row, column) of the nonzeros of J the pattern allows, row by row
PATTERN = (
    (0, 0), (0, 2),
    (1, 2),
    (2, 0), (2, 1), (2, 2), (2, 3),
    (3, 1), (3, 2), (3, 3), (3, 4), (3, 6), (3, 8),
    (4, 5),
    (5, 3), (5, 4), (5, 5),
    (6, 7),
    (7, 3), (7, 6), (7, 7), (7, 8),
    (8, 3), (8, 6), (8, 8), (8, 9), (8, 10),
    (9, 10),
    (10, 8), (10, 9), (10, 10),
    (11, 0), (11, 1), (11, 2), (11, 3),
    (12, 0),
    (13, 0)
)
# ``outside`` reads J's bits through this mask: all but the sign bit (-0.0 is a zero)
# off the pattern and the diagonal, none on them
MASK = np.full((N, N), ABS_BITS)
for _i, _j in PATTERN + tuple((k, k) for k in range(N)):
    MASK[_i, _j] = 0


@kernel
def outside(jbits):
    """Tell whether J (``jbits``: its int64 view) has a nonzero the pattern lacks."""
    acc = np.int64(0)
    for i in range(N):       # every entry through the mask: as fast as the unrolled reads
        for j in range(N):
            acc |= jbits[i, j] & MASK[i, j]
    return acc != 0


@kernel
def factor(jac, shift, tol, lu, dinv):
    """
    Factor G = shift I - J (J in ``jac``, zero outside the pattern) into ``lu``.

    L below the diagonal, U on and above it, the reciprocals of the pivots in ``dinv``;
    False on a pivot not above ``tol`` times its row scale (the larger of shift and the
    row's largest abs(J)), or not finite.
    """
    g0_0 = shift - jac[0, 0]
    g0_2 = -jac[0, 2]
    g1_1 = shift - jac[1, 1]
    g1_2 = -jac[1, 2]
    g2_0 = -jac[2, 0]
    g2_1 = -jac[2, 1]
    g2_2 = shift - jac[2, 2]
    g2_3 = -jac[2, 3]
    g3_1 = -jac[3, 1]
    g3_2 = -jac[3, 2]
    g3_3 = shift - jac[3, 3]
    g3_4 = -jac[3, 4]
    g3_6 = -jac[3, 6]
    g3_8 = -jac[3, 8]
    g4_4 = shift - jac[4, 4]
    g4_5 = -jac[4, 5]
    g5_3 = -jac[5, 3]
    g5_4 = -jac[5, 4]
    g5_5 = shift - jac[5, 5]
    g5_6 = 0.0
    g5_8 = 0.0
    g6_6 = shift - jac[6, 6]
    g6_7 = -jac[6, 7]
    g7_3 = -jac[7, 3]
    g7_4 = 0.0
    g7_5 = 0.0
    g7_6 = -jac[7, 6]
    g7_7 = shift - jac[7, 7]
    g7_8 = -jac[7, 8]
    g8_3 = -jac[8, 3]
    g8_4 = 0.0
    g8_5 = 0.0
    g8_6 = -jac[8, 6]
    g8_7 = 0.0
    g8_8 = shift - jac[8, 8]
    g8_9 = -jac[8, 9]
    g8_10 = -jac[8, 10]
    g9_9 = shift - jac[9, 9]
    g9_10 = -jac[9, 10]
    g10_8 = -jac[10, 8]
    g10_9 = -jac[10, 9]
    g10_10 = shift - jac[10, 10]
    g11_0 = -jac[11, 0]
    g11_1 = -jac[11, 1]
    g11_2 = -jac[11, 2]
    g11_3 = -jac[11, 3]
    g11_4 = 0.0
    g11_5 = 0.0
    g11_6 = 0.0
    g11_7 = 0.0
    g11_8 = 0.0
    g11_9 = 0.0
    g11_10 = 0.0
    g11_11 = shift - jac[11, 11]
    g12_0 = -jac[12, 0]
    g12_2 = 0.0
    g12_3 = 0.0
    g12_4 = 0.0
    g12_5 = 0.0
    g12_6 = 0.0
    g12_7 = 0.0
    g12_8 = 0.0
    g12_9 = 0.0
    g12_10 = 0.0
    g12_12 = shift - jac[12, 12]
    g13_0 = -jac[13, 0]
    g13_2 = 0.0
    g13_3 = 0.0
    g13_4 = 0.0
    g13_5 = 0.0
    g13_6 = 0.0
    g13_7 = 0.0
    g13_8 = 0.0
    g13_9 = 0.0
    g13_10 = 0.0
    g13_13 = shift - jac[13, 13]
    r0 = abs(jac[0, 0])
    r0 = max(r0, abs(jac[0, 2]))
    r1 = abs(jac[1, 1])
    r1 = max(r1, abs(jac[1, 2]))
    r2 = abs(jac[2, 0])
    r2 = max(r2, abs(jac[2, 1]))
    r2 = max(r2, abs(jac[2, 2]))
    r2 = max(r2, abs(jac[2, 3]))
    r3 = abs(jac[3, 1])
    r3 = max(r3, abs(jac[3, 2]))
    r3 = max(r3, abs(jac[3, 3]))
    r3 = max(r3, abs(jac[3, 4]))
    r3 = max(r3, abs(jac[3, 6]))
    r3 = max(r3, abs(jac[3, 8]))
    r4 = abs(jac[4, 4])
    r4 = max(r4, abs(jac[4, 5]))
    r5 = abs(jac[5, 3])
    r5 = max(r5, abs(jac[5, 4]))
    r5 = max(r5, abs(jac[5, 5]))
    r6 = abs(jac[6, 6])
    r6 = max(r6, abs(jac[6, 7]))
    r7 = abs(jac[7, 3])
    r7 = max(r7, abs(jac[7, 6]))
    r7 = max(r7, abs(jac[7, 7]))
    r7 = max(r7, abs(jac[7, 8]))
    r8 = abs(jac[8, 3])
    r8 = max(r8, abs(jac[8, 6]))
    r8 = max(r8, abs(jac[8, 8]))
    r8 = max(r8, abs(jac[8, 9]))
    r8 = max(r8, abs(jac[8, 10]))
    r9 = abs(jac[9, 9])
    r9 = max(r9, abs(jac[9, 10]))
    r10 = abs(jac[10, 8])
    r10 = max(r10, abs(jac[10, 9]))
    r10 = max(r10, abs(jac[10, 10]))
    r11 = abs(jac[11, 0])
    r11 = max(r11, abs(jac[11, 1]))
    r11 = max(r11, abs(jac[11, 2]))
    r11 = max(r11, abs(jac[11, 3]))
    r11 = max(r11, abs(jac[11, 11]))
    r12 = abs(jac[12, 0])
    r12 = max(r12, abs(jac[12, 12]))
    r13 = abs(jac[13, 0])
    r13 = max(r13, abs(jac[13, 13]))
    if not (abs(g0_0) > tol * max(r0, shift)) or not math.isfinite(g0_0):
        return False
    inv = 1.0 / g0_0
    dinv[0] = inv
    g2_0 *= inv
    g2_2 -= g2_0 * g0_2
    g11_0 *= inv
    g11_2 -= g11_0 * g0_2
    g12_0 *= inv
    g12_2 -= g12_0 * g0_2
    g13_0 *= inv
    g13_2 -= g13_0 * g0_2
    if not (abs(g1_1) > tol * max(r1, shift)) or not math.isfinite(g1_1):
        return False
    inv = 1.0 / g1_1
    dinv[1] = inv
    g2_1 *= inv
    g2_2 -= g2_1 * g1_2
    g3_1 *= inv
    g3_2 -= g3_1 * g1_2
    g11_1 *= inv
    g11_2 -= g11_1 * g1_2
    if not (abs(g2_2) > tol * max(r2, shift)) or not math.isfinite(g2_2):
        return False
    inv = 1.0 / g2_2
    dinv[2] = inv
    g3_2 *= inv
    g3_3 -= g3_2 * g2_3
    g11_2 *= inv
    g11_3 -= g11_2 * g2_3
    g12_2 *= inv
    g12_3 -= g12_2 * g2_3
    g13_2 *= inv
    g13_3 -= g13_2 * g2_3
    if not (abs(g3_3) > tol * max(r3, shift)) or not math.isfinite(g3_3):
        return False
    inv = 1.0 / g3_3
    dinv[3] = inv
    g5_3 *= inv
    g5_4 -= g5_3 * g3_4
    g5_6 -= g5_3 * g3_6
    g5_8 -= g5_3 * g3_8
    g7_3 *= inv
    g7_4 -= g7_3 * g3_4
    g7_6 -= g7_3 * g3_6
    g7_8 -= g7_3 * g3_8
    g8_3 *= inv
    g8_4 -= g8_3 * g3_4
    g8_6 -= g8_3 * g3_6
    g8_8 -= g8_3 * g3_8
    g11_3 *= inv
    g11_4 -= g11_3 * g3_4
    g11_6 -= g11_3 * g3_6
    g11_8 -= g11_3 * g3_8
    g12_3 *= inv
    g12_4 -= g12_3 * g3_4
    g12_6 -= g12_3 * g3_6
    g12_8 -= g12_3 * g3_8
    g13_3 *= inv
    g13_4 -= g13_3 * g3_4
    g13_6 -= g13_3 * g3_6
    g13_8 -= g13_3 * g3_8
    if not (abs(g4_4) > tol * max(r4, shift)) or not math.isfinite(g4_4):
        return False
    inv = 1.0 / g4_4
    dinv[4] = inv
    g5_4 *= inv
    g5_5 -= g5_4 * g4_5
    g7_4 *= inv
    g7_5 -= g7_4 * g4_5
    g8_4 *= inv
    g8_5 -= g8_4 * g4_5
    g11_4 *= inv
    g11_5 -= g11_4 * g4_5
    g12_4 *= inv
    g12_5 -= g12_4 * g4_5
    g13_4 *= inv
    g13_5 -= g13_4 * g4_5
    if not (abs(g5_5) > tol * max(r5, shift)) or not math.isfinite(g5_5):
        return False
    inv = 1.0 / g5_5
    dinv[5] = inv
    g7_5 *= inv
    g7_6 -= g7_5 * g5_6
    g7_8 -= g7_5 * g5_8
    g8_5 *= inv
    g8_6 -= g8_5 * g5_6
    g8_8 -= g8_5 * g5_8
    g11_5 *= inv
    g11_6 -= g11_5 * g5_6
    g11_8 -= g11_5 * g5_8
    g12_5 *= inv
    g12_6 -= g12_5 * g5_6
    g12_8 -= g12_5 * g5_8
    g13_5 *= inv
    g13_6 -= g13_5 * g5_6
    g13_8 -= g13_5 * g5_8
    if not (abs(g6_6) > tol * max(r6, shift)) or not math.isfinite(g6_6):
        return False
    inv = 1.0 / g6_6
    dinv[6] = inv
    g7_6 *= inv
    g7_7 -= g7_6 * g6_7
    g8_6 *= inv
    g8_7 -= g8_6 * g6_7
    g11_6 *= inv
    g11_7 -= g11_6 * g6_7
    g12_6 *= inv
    g12_7 -= g12_6 * g6_7
    g13_6 *= inv
    g13_7 -= g13_6 * g6_7
    if not (abs(g7_7) > tol * max(r7, shift)) or not math.isfinite(g7_7):
        return False
    inv = 1.0 / g7_7
    dinv[7] = inv
    g8_7 *= inv
    g8_8 -= g8_7 * g7_8
    g11_7 *= inv
    g11_8 -= g11_7 * g7_8
    g12_7 *= inv
    g12_8 -= g12_7 * g7_8
    g13_7 *= inv
    g13_8 -= g13_7 * g7_8
    if not (abs(g8_8) > tol * max(r8, shift)) or not math.isfinite(g8_8):
        return False
    inv = 1.0 / g8_8
    dinv[8] = inv
    g10_8 *= inv
    g10_9 -= g10_8 * g8_9
    g10_10 -= g10_8 * g8_10
    g11_8 *= inv
    g11_9 -= g11_8 * g8_9
    g11_10 -= g11_8 * g8_10
    g12_8 *= inv
    g12_9 -= g12_8 * g8_9
    g12_10 -= g12_8 * g8_10
    g13_8 *= inv
    g13_9 -= g13_8 * g8_9
    g13_10 -= g13_8 * g8_10
    if not (abs(g9_9) > tol * max(r9, shift)) or not math.isfinite(g9_9):
        return False
    inv = 1.0 / g9_9
    dinv[9] = inv
    g10_9 *= inv
    g10_10 -= g10_9 * g9_10
    g11_9 *= inv
    g11_10 -= g11_9 * g9_10
    g12_9 *= inv
    g12_10 -= g12_9 * g9_10
    g13_9 *= inv
    g13_10 -= g13_9 * g9_10
    if not (abs(g10_10) > tol * max(r10, shift)) or not math.isfinite(g10_10):
        return False
    inv = 1.0 / g10_10
    dinv[10] = inv
    g11_10 *= inv
    g12_10 *= inv
    g13_10 *= inv
    if not (abs(g11_11) > tol * max(r11, shift)) or not math.isfinite(g11_11):
        return False
    inv = 1.0 / g11_11
    dinv[11] = inv
    if not (abs(g12_12) > tol * max(r12, shift)) or not math.isfinite(g12_12):
        return False
    inv = 1.0 / g12_12
    dinv[12] = inv
    if not (abs(g13_13) > tol * max(r13, shift)) or not math.isfinite(g13_13):
        return False
    inv = 1.0 / g13_13
    dinv[13] = inv
    lu[0, 0] = g0_0
    lu[0, 2] = g0_2
    lu[1, 1] = g1_1
    lu[1, 2] = g1_2
    lu[2, 0] = g2_0
    lu[2, 1] = g2_1
    lu[2, 2] = g2_2
    lu[2, 3] = g2_3
    lu[3, 1] = g3_1
    lu[3, 2] = g3_2
    lu[3, 3] = g3_3
    lu[3, 4] = g3_4
    lu[3, 6] = g3_6
    lu[3, 8] = g3_8
    lu[4, 4] = g4_4
    lu[4, 5] = g4_5
    lu[5, 3] = g5_3
    lu[5, 4] = g5_4
    lu[5, 5] = g5_5
    lu[5, 6] = g5_6
    lu[5, 8] = g5_8
    lu[6, 6] = g6_6
    lu[6, 7] = g6_7
    lu[7, 3] = g7_3
    lu[7, 4] = g7_4
    lu[7, 5] = g7_5
    lu[7, 6] = g7_6
    lu[7, 7] = g7_7
    lu[7, 8] = g7_8
    lu[8, 3] = g8_3
    lu[8, 4] = g8_4
    lu[8, 5] = g8_5
    lu[8, 6] = g8_6
    lu[8, 7] = g8_7
    lu[8, 8] = g8_8
    lu[8, 9] = g8_9
    lu[8, 10] = g8_10
    lu[9, 9] = g9_9
    lu[9, 10] = g9_10
    lu[10, 8] = g10_8
    lu[10, 9] = g10_9
    lu[10, 10] = g10_10
    lu[11, 0] = g11_0
    lu[11, 1] = g11_1
    lu[11, 2] = g11_2
    lu[11, 3] = g11_3
    lu[11, 4] = g11_4
    lu[11, 5] = g11_5
    lu[11, 6] = g11_6
    lu[11, 7] = g11_7
    lu[11, 8] = g11_8
    lu[11, 9] = g11_9
    lu[11, 10] = g11_10
    lu[11, 11] = g11_11
    lu[12, 0] = g12_0
    lu[12, 2] = g12_2
    lu[12, 3] = g12_3
    lu[12, 4] = g12_4
    lu[12, 5] = g12_5
    lu[12, 6] = g12_6
    lu[12, 7] = g12_7
    lu[12, 8] = g12_8
    lu[12, 9] = g12_9
    lu[12, 10] = g12_10
    lu[12, 12] = g12_12
    lu[13, 0] = g13_0
    lu[13, 2] = g13_2
    lu[13, 3] = g13_3
    lu[13, 4] = g13_4
    lu[13, 5] = g13_5
    lu[13, 6] = g13_6
    lu[13, 7] = g13_7
    lu[13, 8] = g13_8
    lu[13, 9] = g13_9
    lu[13, 10] = g13_10
    lu[13, 13] = g13_13
    return True


@kernel
def solve(lu, dinv, b):
    """Solve with the factors of ``factor``, overwriting b."""
    b0 = b[0]
    b1 = b[1]
    b2 = b[2]
    b3 = b[3]
    b4 = b[4]
    b5 = b[5]
    b6 = b[6]
    b7 = b[7]
    b8 = b[8]
    b9 = b[9]
    b10 = b[10]
    b11 = b[11]
    b12 = b[12]
    b13 = b[13]
    b2 -= lu[2, 0] * b0
    b2 -= lu[2, 1] * b1
    b3 -= lu[3, 1] * b1
    b3 -= lu[3, 2] * b2
    b5 -= lu[5, 3] * b3
    b5 -= lu[5, 4] * b4
    b7 -= lu[7, 3] * b3
    b7 -= lu[7, 4] * b4
    b7 -= lu[7, 5] * b5
    b7 -= lu[7, 6] * b6
    b8 -= lu[8, 3] * b3
    b8 -= lu[8, 4] * b4
    b8 -= lu[8, 5] * b5
    b8 -= lu[8, 6] * b6
    b8 -= lu[8, 7] * b7
    b10 -= lu[10, 8] * b8
    b10 -= lu[10, 9] * b9
    b11 -= lu[11, 0] * b0
    b11 -= lu[11, 1] * b1
    b11 -= lu[11, 2] * b2
    b11 -= lu[11, 3] * b3
    b11 -= lu[11, 4] * b4
    b11 -= lu[11, 5] * b5
    b11 -= lu[11, 6] * b6
    b11 -= lu[11, 7] * b7
    b11 -= lu[11, 8] * b8
    b11 -= lu[11, 9] * b9
    b11 -= lu[11, 10] * b10
    b12 -= lu[12, 0] * b0
    b12 -= lu[12, 2] * b2
    b12 -= lu[12, 3] * b3
    b12 -= lu[12, 4] * b4
    b12 -= lu[12, 5] * b5
    b12 -= lu[12, 6] * b6
    b12 -= lu[12, 7] * b7
    b12 -= lu[12, 8] * b8
    b12 -= lu[12, 9] * b9
    b12 -= lu[12, 10] * b10
    b13 -= lu[13, 0] * b0
    b13 -= lu[13, 2] * b2
    b13 -= lu[13, 3] * b3
    b13 -= lu[13, 4] * b4
    b13 -= lu[13, 5] * b5
    b13 -= lu[13, 6] * b6
    b13 -= lu[13, 7] * b7
    b13 -= lu[13, 8] * b8
    b13 -= lu[13, 9] * b9
    b13 -= lu[13, 10] * b10
    b13 *= dinv[13]
    b12 *= dinv[12]
    b11 *= dinv[11]
    b10 *= dinv[10]
    b9 -= lu[9, 10] * b10
    b9 *= dinv[9]
    b8 -= lu[8, 9] * b9
    b8 -= lu[8, 10] * b10
    b8 *= dinv[8]
    b7 -= lu[7, 8] * b8
    b7 *= dinv[7]
    b6 -= lu[6, 7] * b7
    b6 *= dinv[6]
    b5 -= lu[5, 6] * b6
    b5 -= lu[5, 8] * b8
    b5 *= dinv[5]
    b4 -= lu[4, 5] * b5
    b4 *= dinv[4]
    b3 -= lu[3, 4] * b4
    b3 -= lu[3, 6] * b6
    b3 -= lu[3, 8] * b8
    b3 *= dinv[3]
    b2 -= lu[2, 3] * b3
    b2 *= dinv[2]
    b1 -= lu[1, 2] * b2
    b1 *= dinv[1]
    b0 -= lu[0, 2] * b2
    b0 *= dinv[0]
    b[0] = b0
    b[1] = b1
    b[2] = b2
    b[3] = b3
    b[4] = b4
    b[5] = b5
    b[6] = b6
    b[7] = b7
    b[8] = b8
    b[9] = b9
    b[10] = b10
    b[11] = b11
    b[12] = b12
    b[13] = b13
