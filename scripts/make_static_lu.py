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
Write crimp_twin/model/static_lu.py: the unpivoted LU of G on rhs.JAC_PATTERN, unrolled.

    python scripts/make_static_lu.py [--check]

On the twin's 14 x 14 G a sparse LU that walks index lists costs more in its loops than
in its arithmetic (issue 22).  This writes the unpivoted elimination, in the natural
state order, as straight-line code over the fill pattern of ``rhs.JAC_PATTERN`` plus the
diagonal: each entry a local variable, every index a constant.  ``--check`` exits 1 if
the file on disk differs from what would be written (test_integrator runs it), so the
kernels cannot drift from the pattern.
"""

import argparse
import os
import sys
import tempfile
import textwrap

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from crimp_twin.model.rhs import JAC_PATTERN  # noqa: E402
from crimp_twin.model.states import N_STATES  # noqa: E402

TARGET = os.path.join(ROOT, 'crimp_twin', 'model', 'static_lu.py')

HEADER = '''# Copyright 2026 crimp_twin contributors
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
natural state order, on the %d entries of the pattern's fill (diagonal included),
refusing a pivot tiny against its row; ``solve`` solves with those factors; ``outside``
tells whether J has a nonzero the pattern lacks.  The integrator (``factor_g``) uses
them while every nonzero of J lies in the pattern and the pivots pass, and the dense LU
with partial pivoting otherwise.
"""

import math

import numpy as np

from ._jit import kernel

ABS_BITS = np.int64(0x7FFFFFFFFFFFFFFF)   # all bits of a double but the sign
N = %d
# (row, column) of the entries of the fill pattern, row by row
FILL = (
%s
)
# (row, column) of the nonzeros of J the pattern allows, row by row
PATTERN = (
%s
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
'''

FACTOR_DOC = """    \"\"\"
    Factor G = shift I - J (J in ``jac``, zero outside the pattern) into ``lu``.

    L below the diagonal, U on and above it, the reciprocals of the pivots in ``dinv``;
    False on a pivot not above ``tol`` times its row scale (the larger of shift and the
    row's largest abs(J)), or not finite.
    \"\"\""""


def fill_pattern(n, pattern):
    """Fill of the unpivoted LU of a matrix with nonzeros ``pattern`` and the diagonal."""
    fill = [[False] * n for _ in range(n)]
    for i, cols in enumerate(pattern):
        for j in cols:
            fill[i][j] = True
    for k in range(n):
        fill[k][k] = True
        for i in range(k + 1, n):
            if fill[i][k]:
                for j in range(k + 1, n):
                    if fill[k][j]:
                        fill[i][j] = True
    return fill


def _pairs(entries, n):
    """Return the (row, column) pairs ``entries`` as the lines of a tuple, row by row."""
    return ',\n'.join(
        textwrap.fill(', '.join('(%d, %d)' % e for e in entries if e[0] == i), width=95,
                      initial_indent='    ', subsequent_indent='    ')
        for i in range(n) if any(e[0] == i for e in entries))


def generate():
    n = N_STATES
    fill = fill_pattern(n, JAC_PATTERN)
    entries = [(i, j) for i in range(n) for j in range(n) if fill[i][j]]

    def v(i, j):
        return 'g%d_%d' % (i, j)

    pattern = [[False] * n for _ in range(n)]
    for i, cols in enumerate(JAC_PATTERN):
        for j in cols:
            pattern[i][j] = True
    nonzeros = [(i, j) for i in range(n) for j in range(n) if pattern[i][j]]
    out = [HEADER % (len(entries), n, _pairs(entries, n), _pairs(nonzeros, n))]
    out.append('')
    out.append('@kernel')
    out.append('def factor(jac, shift, tol, lu, dinv):')
    out.append(FACTOR_DOC)
    for i, j in entries:
        if i == j:
            out.append('    %s = shift - jac[%d, %d]' % (v(i, j), i, j))
        elif pattern[i][j]:
            out.append('    %s = -jac[%d, %d]' % (v(i, j), i, j))
        else:
            out.append('    %s = 0.0' % v(i, j))
    for i in range(n):
        cols = [j for j in range(n) if pattern[i][j] or i == j]
        out.append('    r%d = abs(jac[%d, %d])' % (i, i, cols[0]))
        for j in cols[1:]:
            out.append('    r%d = max(r%d, abs(jac[%d, %d]))' % (i, i, i, j))
    for k in range(n):
        d = v(k, k)
        out.append('    if not (abs(%s) > tol * max(r%d, shift)) or not math.isfinite(%s):'
                   % (d, k, d))
        out.append('        return False')
        out.append('    inv = 1.0 / %s' % d)
        out.append('    dinv[%d] = inv' % k)
        for i in range(k + 1, n):
            if not fill[i][k]:
                continue
            out.append('    %s *= inv' % v(i, k))
            for j in range(k + 1, n):
                if fill[k][j]:
                    out.append('    %s -= %s * %s' % (v(i, j), v(i, k), v(k, j)))
    for i, j in entries:
        out.append('    lu[%d, %d] = %s' % (i, j, v(i, j)))
    out.append('    return True')
    out.append('')
    out.append('')
    out.append('@kernel')
    out.append('def solve(lu, dinv, b):')
    out.append('    """Solve with the factors of ``factor``, overwriting b."""')
    for i in range(n):
        out.append('    b%d = b[%d]' % (i, i))
    for i in range(n):
        terms = ['lu[%d, %d] * b%d' % (i, j, j) for j in range(i) if fill[i][j]]
        for t in terms:
            out.append('    b%d -= %s' % (i, t))
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            if fill[i][j]:
                out.append('    b%d -= lu[%d, %d] * b%d' % (i, i, j, j))
        out.append('    b%d *= dinv[%d]' % (i, i))
    for i in range(n):
        out.append('    b[%d] = b%d' % (i, i))
    out.append('')
    return '\n'.join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--check', action='store_true',
                    help='exit 1 if the file differs from what would be written')
    args = ap.parse_args(argv)
    text = generate()
    if args.check:
        with open(TARGET) as fh:
            current = fh.read()
        if current != text:
            print('%s is not current: run scripts/make_static_lu.py' % TARGET, file=sys.stderr)
            return 1
        return 0
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(TARGET), suffix='.tmp')
    with os.fdopen(fd, 'w') as fh:
        fh.write(text)
    os.replace(tmp, TARGET)
    return 0


if __name__ == '__main__':
    sys.exit(main())
