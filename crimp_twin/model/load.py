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

"""Application load F_A(x_r): the connector being crimped."""

from ._jit import kernel
from .smooth import pos
from .states import LOAD_POWER_LAW, LOAD_TABLE, P


@kernel
def application_force(x_r, prm):
    """
    Force of the connector on the ram and its slope; returns (F_A, dF_A/dx_r).

    ``none``: no load (free advance to the stroke end).  ``power_law``: free travel to
    die contact at x_c, then F = F_rated ((x - x_c) / travel)^n, smooth at contact.
    ``table``: piecewise-linear force against ram position, zero before the first
    point and extrapolated with the last slope.  The connector is treated as a
    nonlinear spring of ram position: on retraction the force follows the curve back.
    """
    kind = int(prm[P.LD_KIND])
    if kind == LOAD_POWER_LAW:
        y, dy = pos(x_r - prm[P.LD_XC], prm[P.LD_SMOOTH])
        travel = prm[P.LD_TRAVEL]
        n = prm[P.LD_EXP]
        ratio = y / travel
        rn = ratio ** n
        f = prm[P.LD_F] * rn
        # ratio^(n - 1) as rn / ratio: one power per call (a tenth of a right-hand side)
        rn1 = rn / ratio if ratio > 0.0 else ratio ** (n - 1.0)
        df = prm[P.LD_F] * n * rn1 * dy / travel
        return f, df
    if kind == LOAD_TABLE:
        m = int(prm[P.LD_NTAB])
        x0 = P.LD_TAB_X
        f0 = P.LD_TAB_F
        if x_r <= prm[x0]:
            return prm[f0], 0.0
        for j in range(1, m):
            if x_r <= prm[x0 + j] or j == m - 1:
                slope = (prm[f0 + j] - prm[f0 + j - 1]) / (prm[x0 + j] - prm[x0 + j - 1])
                return prm[f0 + j - 1] + slope * (x_r - prm[x0 + j - 1]), slope
    return 0.0, 0.0
