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
Test-bench configurations of the model: the paper's subsystem experiments (Figs. 7-11).

The paper validates its model subsystem by subsystem before the whole tool.  Each bench
here is the same eleventh-order model (the same compiled kernels as a crimp) with a few
boundary conditions changed, written into the packed parameter vector:

* ``brake_torque_n_m``: a brake dynamometer on the motor shaft, T_b tanh(omega / 1 rad/s)
  added to the load torque T_L (Eq. 4; its current follows Eq. 5 like any load);
* ``cam_engaged=False``: the gear train is disengaged, so the piston stands still
  (xdot_p = 0, T_s = 0): the motor runs alone (Figs. 7-8);
* ``hold_motor_speed=True``: a speed-controlled drive holds the motor (and cam) at the
  speed of the initial state (row 3 of Eq. 17 frozen; "fixed cam speed");
* ``hold_cylinder_pressure=True``: an ideal relief valve (or a large accumulator) holds the
  cylinder pressure at its initial value; what the pump delivers leaves through it
  (row 9 frozen; the open-volume test of Fig. 10);
* ``lock_ram=True``: the ram is clamped (rows 10-11 frozen);
* ``valves_blocked=True``: both check valves are blocked (no flow, balls frozen), so the
  pump chamber is a closed volume; the closed-volume test of Fig. 9 adds a test volume to
  the chamber's dead volume;
* ``coast_when_off=True``: when the motor is switched off the bridge opens the winding
  (the current decays through R_f / L_f alone) instead of shorting it (the tool's
  braking, deviation 14 of docs/model.md);
* ``cutoff_enabled=False``: the bench drives the motor directly; the tool's
  pressure-sensor cutoff is bypassed.

All flags off is the tool itself: ``TOOL``.
"""

import dataclasses
import math

from .states import P


@dataclasses.dataclass(frozen=True)
class Bench:
    """One test-bench configuration (see the module docstring)."""

    brake_torque_n_m: float = 0.0
    cam_engaged: bool = True
    hold_motor_speed: bool = False
    hold_cylinder_pressure: bool = False
    lock_ram: bool = False
    valves_blocked: bool = False
    coast_when_off: bool = False
    cutoff_enabled: bool = True

    def __post_init__(self):
        b = self.brake_torque_n_m
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not math.isfinite(b) \
                or b < 0.0:
            raise ValueError('bench brake torque must be a finite number >= 0 N m, got %r'
                             % (b,))

    def apply(self, prm):
        """Write this configuration into a packed parameter vector (in place)."""
        prm[P.B_BRAKE] = float(self.brake_torque_n_m)
        prm[P.B_CAM_OFF] = 0.0 if self.cam_engaged else 1.0
        prm[P.B_FIX_OMEGA] = 1.0 if self.hold_motor_speed else 0.0
        prm[P.B_HOLD_PC] = 1.0 if self.hold_cylinder_pressure else 0.0
        prm[P.B_LOCK_RAM] = 1.0 if self.lock_ram else 0.0
        prm[P.B_COAST] = 1.0 if self.coast_when_off else 0.0
        prm[P.B_NO_VALVES] = 1.0 if self.valves_blocked else 0.0
        if not self.cutoff_enabled:
            prm[P.P_CUT] = math.inf
        return prm


TOOL = Bench()
