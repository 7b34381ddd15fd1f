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
The as-computed reading of the paper's design study, as a flag of the packed parameters.

The paper's Table 2 saves 30 % energy with a larger piston and a higher gear ratio; the
physics of Eq. 17 does not (docs/validation.md, "Where the paper's 30 % comes from").
What reproduces the paper's pattern is a slip in its model: the Table 2 piston diameter
entered the flow path (Eq. 8, row 4 of Eq. 17) while the cam torque (Eqs. 10, 18) kept
the piston area of the tool as it is.  With d_pp^2 / R_GT held by Eq. 22, that is a motor
load torque of T_s R_as / (eta R_GT^2) on the pressure term, R_as = 10.587: the pump
delivers the hydraulic work of the design's piston for the torque of the as-is one.

``Slip`` writes that reading into the packed parameters (``P.SLIP_CAM_AREA``, used by
``pump.torque_area``; the Jacobian follows through ``pump.cam_torque``).  All zero is the
tool and every physical reading: ``NONE``.  No parameter is fitted to this reading; it
is a prediction from the as-is calibration.
"""

import dataclasses
import math

from .states import P


@dataclasses.dataclass(frozen=True)
class Slip:
    """
    The as-computed slip: the cam torque's piston area [m^2]; 0 = the piston's own.

    Build it with ``as_computed(as_is_piston_diameter_m)``.
    """

    cam_torque_piston_area_m2: float = 0.0

    def __post_init__(self):
        a = self.cam_torque_piston_area_m2
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not math.isfinite(a) \
                or a < 0.0:
            raise ValueError('cam torque piston area must be a finite number >= 0 m^2, '
                             'got %r' % (a,))

    @classmethod
    def as_computed(cls, as_is_piston_diameter_m):
        """Return the paper's slip: the cam torque keeps the as-is piston (diameter in m)."""
        d = float(as_is_piston_diameter_m)
        if not (math.isfinite(d) and d > 0.0):
            raise ValueError('as-is piston diameter must be > 0 m, got %r' % (d,))
        return cls(math.pi * d * d / 4.0)

    @property
    def active(self):
        return self.cam_torque_piston_area_m2 > 0.0

    def apply(self, prm):
        """Write this reading into a packed parameter vector (in place); return it."""
        prm[P.SLIP_CAM_AREA] = float(self.cam_torque_piston_area_m2)
        return prm


NONE = Slip()
