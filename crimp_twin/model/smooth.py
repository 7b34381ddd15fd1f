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
Smooth replacements for max, min and abs, with their derivatives.

Hard corners (clamps, abs, the square root at zero pressure drop) make a stiff
integrator take tiny steps or fail its Newton/Rosenbrock solves.  Each helper here is
C-infinity with a named smoothing scale; the derivative is returned alongside so the
Jacobian stays exact.
"""

import math

from ._jit import kernel


@kernel
def pos(z, d):
    """Smooth positive part: 0.5 (z + sqrt(z^2 + d^2)); returns (value, d/dz)."""
    r = math.sqrt(z * z + d * d)
    return 0.5 * (z + r), 0.5 * (1.0 + z / r)


@kernel
def sabs(z, d):
    """Smooth absolute value sqrt(z^2 + d^2) - d; returns (value, d/dz)."""
    r = math.sqrt(z * z + d * d)
    return r - d, z / r


@kernel
def cap(a, b):
    """
    Smooth cap of a >= 0 at b > 0: a b / (a^4 + b^4)^(1/4); returns (value, d/da).

    Unlike a shifted smooth minimum it is exactly 0 at a = 0 and never negative, so a
    closed valve has no spurious (negative) flow area.
    """
    a4 = a * a * a * a
    b4 = b * b * b * b
    s = a4 + b4
    r = math.sqrt(math.sqrt(s))
    inv = 1.0 / (s * r)     # one division for both
    return a * b * s * inv, b4 * b * inv


@kernel
def contact(pen, vel_in, k, c, d):
    """
    Penalty contact force for penetration ``pen`` closing at speed ``vel_in``.

    F = k pos(pen) + c w(pen) vel_in, with w = d pos / d pen a smooth contact indicator,
    so the force and damping fade out continuously as the bodies separate (the ram's end
    stops; the check-valve balls have events instead, check_valve).
    Returns (F, dF/dpen, dF/dvel_in).
    """
    pp, w = pos(pen, d)
    r2 = pen * pen + d * d
    dw = 0.5 * d * d / (r2 * math.sqrt(r2))
    return k * pp + c * w * vel_in, k * w + c * dw * vel_in, c * w
