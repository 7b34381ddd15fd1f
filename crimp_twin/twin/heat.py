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
The heat of the node on a pack (``battery_source: pack``, issue 31, docs/node.md).

The thermal network of ``model.thermal`` (winding, housing, oil, one node per cell) moves
on every tick, exactly (``Network.advance``), under the heat of that tick taken as a
constant power over it:

- the cells: the pack's own heat books (R0, the RC pairs, the contacts), split over the
  cells by ``thermal.cell_heat_shares`` (R0 and the current sharing of each group);
- the tool: the split ``charge._heats`` makes of a crimp's budget, here of the tick's.
  The winding takes i^2 R of the motor's own resistance at its temperature (the model's
  integral of i^2, exact) and the drive's own draw; the rotor's damping and the gear's
  loss (1 - efficiency of the shaft's work) go to the housing; the shaft's work is the
  energy at the tool (the model's integral of V i, exact) less the winding's and the
  damping; the oil takes what enters the pump and is not work on the connector.  The
  damping (``Y.P_MOTOR_LOSS``) is taken at the tick's last sample and held over it; the
  work on the connector is the trapezoid of its force F_A(x_r) over the ram's advance in
  the tick (on the return it gives nothing back).  The shaft's and the connector's powers
  are not sampled: the pump's pistons ripple them faster than a tick.

The tool's parameters follow the temperatures per crimp, as ``charge`` does: at each press
the winding resistance (copper's coefficient), the leakage and damping (the oil's
viscosity, Walther) and the cells' temperature are set from the temperatures then, and
held through the crimp (the network's time constants are 20 s and more, a crimp
about 10 s; docs/charge.md measures the error of holding them).  No ROS here.
"""

import math

import numpy as np

from ..config import load_thermal
from ..model import pack as pack_model
from ..model import thermal as th
from ..model.params import ParamError
from ..model.rhs import outputs_into
from ..model.simulate import packed
from ..model.states import E, N_OUTPUTS, PS, S, U, Y


class PackHeat:
    """The temperatures of a node's tool and pack, stepped with its stepper."""

    def __init__(self, stepper, battery, ambient_c, thermal=None):
        """Start every node at ``ambient_c`` [degC] (a tool and pack at rest in the room)."""
        self.thermal = load_thermal() if thermal is None else thermal
        self.thermal.oil.check_temperature('ambient_temperature_c', ambient_c)
        battery.cell.check_temperature('ambient_temperature_c', ambient_c)
        self.battery = battery
        self.tool = stepper.tool
        self.connector = stepper.connector
        self.ambient_c = float(ambient_c)
        self.n_cells = battery.pack.n_cells
        self.net = th.Network(self.thermal, self.n_cells)
        self.temps = np.full(self.net.n, self.ambient_c)
        self.share = battery.lumped_share_ohm()
        self.own_ohm = self.tool.motor.resistance_ohm - self.share
        self.efficiency = self.tool.gear.efficiency
        self.drive_a = battery.pack.drive_draw_a
        self.cell_limit_c = battery.cell.temperature_max_c
        self._oil_owed_j = 0.0
        self.heat_j = np.zeros(self.net.n)  # heat put into each node so far [J]
        self.held = None  # why the last press kept the previous parameters, if it did
        self._last = self._books(stepper)

    # -- the temperatures ---------------------------------------------------------------

    def _books(self, stepper):
        x, pst = stepper.x, stepper.pst
        heat = pst[PS.HEAT_R0_J] + pst[PS.HEAT_RC_J] + pst[PS.HEAT_CONTACT_J]
        return (stepper.t, float(pst[PS.CHEM_J]), float(heat), float(x[S.ENERGY]),
                float(x[S.CHARGE_SQ]), float(x[S.X_RAM]), self._ram_force(stepper))

    def _ram_force(self, stepper):
        return float(self._powers(stepper)[Y.RAM_FORCE])

    @staticmethod
    def _powers(stepper):
        # the outputs of the last sample, as the stepper computes them (model/rhs.py)
        u = np.empty(3)
        u[U.MOTOR_ON] = stepper.est[E.MOTOR_ON]
        u[U.VOLTAGE] = stepper.pst[PS.EMF]
        u[U.RETURN] = stepper._retract
        y = np.empty(N_OUTPUTS)
        outputs_into(stepper.x, u, stepper.prm, y)
        return y

    def advance(self, stepper, out):
        """Move the temperatures to the stepper's time under the heat since the last call."""
        now = self._books(stepper)
        last, self._last = self._last, now
        if last is None:
            return
        dt = now[0] - last[0]
        if dt <= 0.0:
            return
        pack_heat = now[2] - last[2]
        # a ~/reset restarts the model's integrals (the pack's books carry on)
        at_tool, sq = [now[k] - last[k] if now[k] >= last[k] else now[k] for k in (3, 4)]
        y = self._powers(stepper)
        m = self.thermal.motor
        factor = 1.0 + m.resistance_coefficient_per_k * (self.temps[th.W]
                                                         - m.calibration_temperature_c)
        drive = self.drive_a * out['terminal_voltage_v'] * dt if out['motor_on'] else 0.0
        winding = min(self.own_ohm * factor * sq + drive, at_tool)
        damping = min(max(y[Y.P_MOTOR_LOSS] * dt, 0.0), at_tool - winding)
        shaft = at_tool - winding - damping
        gear = shaft * (1.0 - self.efficiency)
        q = np.zeros(self.net.n)
        q[th.W], q[th.H] = winding, gear + damping
        advance = now[5] - last[5]
        work = 0.5 * (now[6] + last[6]) * advance if advance > 0.0 else 0.0
        # within a tick the pump's strokes store and return energy (the compressed oil,
        # the spring): a tick's negative balance is carried to the next, not clipped
        owed = self._oil_owed_j + shaft - gear - work
        q[th.OIL] = max(owed, 0.0)
        self._oil_owed_j = min(owed, 0.0)
        q[th.CELL0:] = max(pack_heat, 0.0) * self._shares(stepper)
        self.heat_j += q
        self.temps = self.net.advance(self.temps, dt, self.ambient_c, q / dt)

    def _shares(self, stepper):
        bat, pst = self.battery, stepper.pst
        t_cell = float(np.clip(self.temps[th.CELL0:].mean(), bat.cell.temperature_min_c,
                               bat.cell.temperature_max_c))
        r0 = [bat.cell.r0_at(min(1.0, max(0.0, pst[PS.SOC + j])), t_cell)
              * bat.pack.resistance_factor[j] for j in range(self.n_cells)]
        return th.cell_heat_shares(r0, bat.pack.parallel)

    def fields(self):
        """Return the temperatures as stepper-output keys [degC]."""
        t = self.temps
        cells = t[th.CELL0:]
        return {'winding_temperature_c': float(t[th.W]),
                'housing_temperature_c': float(t[th.H]),
                'oil_temperature_c': float(t[th.OIL]),
                'battery_temperature_c': float(cells.mean()),
                'cell_temperature_c': tuple(float(v) for v in cells)}

    # -- the tool at its temperatures ---------------------------------------------------

    def _packed(self, temps, soc=None):
        t_cell = float(temps[th.CELL0:].mean())
        cells = self.battery.with_state(soc=soc, temperature_c=t_cell)
        tool = th.adjusted(self.tool, self.thermal, float(temps[th.W]),
                           float(temps[th.OIL]), self.share, self.own_ohm)
        return packed(tool, self.connector, battery=cells)

    def press(self, stepper):
        """
        Set the stepper's parameters for a crimp starting now (the temperatures now).

        Return None, or why the previous parameters were kept (a temperature outside the
        cells' or the oil's data: the tool is then simulated at the last valid ones).
        """
        try:
            prm, _ = self._packed(self.temps)
        except ParamError as exc:
            self.held = str(exc)
            return self.held
        self.held = None
        stepper.renew_parameters(prm)  # (the set point and the injected faults kept)
        pack_model.refresh(stepper.pst, stepper.prm)
        return None

    def swap(self, stepper, soc, temperature_c):
        """
        Put in a pack of the node's kind at ``soc`` [1] and ``temperature_c`` [degC].

        Its cells take that temperature; the tool's keep theirs.  ParamError (the reason)
        for a state outside the pack's data.
        """
        if not (isinstance(soc, float) and 0.0 <= soc <= 1.0):
            raise ParamError('swap_battery_soc: must be in [0, 1], got %r' % (soc,))
        if not math.isfinite(temperature_c):
            raise ParamError('swap_battery_temperature_c: must be finite, got %r'
                             % (temperature_c,))
        self.battery.cell.check_temperature('swap_battery_temperature_c', temperature_c)
        temps = self.temps.copy()
        temps[th.CELL0:] = temperature_c
        prm, pst = self._packed(temps, soc=soc)
        stepper.renew_parameters(prm)
        # the model's charge integrals run on: the new pack counts from where they are
        pst[PS.LAST_Q], pst[PS.LAST_Q2] = stepper.pst[PS.LAST_Q], stepper.pst[PS.LAST_Q2]
        stepper.pst[:] = pst
        self.temps = temps
        self._last = self._books(stepper)  # the new pack's books start here


__all__ = ['PackHeat']
