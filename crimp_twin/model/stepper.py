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
A stepper with a small surface, for real-time shells: set_input, step_until, outputs, reset.

The model runs on the electronics sample clock (1 kHz by default): ``step_until(t)``
advances whole samples while the next sample time is at or before t, so the model time
trails the requested time by less than one sample.  Inputs set with ``set_input`` apply
from the next sample on.  The stepper knows nothing of ROS: time is a float in seconds.
"""

import math

import numpy as np

from . import driver, electronics, faults as fault_set
from .integrator import make_work, N_STATS, reset_memory
from .params import ToolParams
from .rhs import outputs_into
from .simulate import check_status, initial_electronics, initial_state, packed, tolerances
from .states import E, N_OUTPUTS, N_STATES, P, PS, S, U, Y


class Stepper:
    """
    Advance the crimper model in real time under changing inputs.

    Not thread-safe: one thread steps and reads it (the node keeps a snapshot).
    """

    def __init__(self, tool: ToolParams, connector: str, *, voltage_v=None,
                 cutoff_pressure_pa=None, battery=None, current='paper', terminal_of=None):
        """
        Build a stepper at rest.

        Parameters
        ----------
        tool : ToolParams
            Validated parameters.
        connector : str
            Application load name.
        voltage_v : float, optional
            Initial battery voltage [V] (default: the pack's nominal voltage).
        cutoff_pressure_pa : float, optional
            Cutoff set point [Pa, gauge] (default: from the parameters).
        battery : pack.Pack, optional
            The pack in the loop (its EMF and resistance drive the motor; the voltage
            input is then not used); None: the ideal source at the voltage input.
        current : str
            With the ideal source, 'paper' (Eq. 5) or 'physical' (simulate.packed).
        terminal_of : pack.Pack, optional
            The voltage input is the terminal voltage of this pack at the tool
            (simulate.packed: its share of the lumped resistance is not applied again).

        """
        self.tool = tool
        self.connector = connector
        self.battery = battery
        self.prm, self._pst0 = packed(tool, connector, cutoff_pressure_pa, battery=battery,
                                      current=current, terminal_of=terminal_of)
        self.pst = self._pst0.copy()
        self.sample_period_s = float(self.prm[P.T_SAMPLE])
        self.rtol, self.atol = tolerances(tool, physical_current=self.prm[P.PHYS_I] > 0.5)
        self._work = make_work(N_STATES)
        self.stats = np.zeros(N_STATS, dtype=np.int64)
        self._no_record = np.empty((0, driver.N_COLS))   # the driver records no rows here
        self._u = np.zeros(3)
        v0 = tool.battery.nominal_voltage_v if voltage_v is None else float(voltage_v)
        self._trigger = 0.0
        self._retract = 0.0
        self._voltage = v0
        self.reset()

    def reset(self):
        """Return states, energy, clock-relative latches and the sensor to rest (not the pack)."""
        self.x = initial_state(self.tool)
        if hasattr(self, 'pst'):
            # the pack keeps its charge across a reset; its counters restart with x
            self.pst[PS.LAST_Q] = 0.0
            self.pst[PS.LAST_Q2] = 0.0
        self.est = initial_electronics()
        # keep the sample clock where it is: a reset does not move time
        if hasattr(self, '_k'):
            self.est[E.SAMPLE] = self._k
        self._k = int(self.est[E.SAMPLE])
        self.h = 1e-6
        reset_memory(self._work[-1])
        self._u[:] = 0.0
        self._u[U.VOLTAGE] = self._voltage

    @property
    def t(self):
        """Model time [s]: the time of the next sample to run."""
        return self.est[E.SAMPLE] * self.sample_period_s

    def set_input(self, *, trigger=None, retract=None, voltage_v=None):
        """Set the inputs applied from the next sample on; None leaves one unchanged."""
        if trigger is not None:
            self._trigger = 1.0 if trigger else 0.0
        if retract is not None:
            self._retract = 1.0 if retract else 0.0
        if voltage_v is not None:
            v = float(voltage_v)
            if not math.isfinite(v) or v < 0.0:
                raise ValueError('voltage must be finite and >= 0 V, got %r' % voltage_v)
            self._voltage = v

    def set_cutoff(self, pressure_pa):
        """
        Set the cutoff set point [Pa, gauge] from the next sample on.

        The latch compares each sample's sensor reading with it, so a set point below the
        pressure already reached cuts the motor off at the next sample of a held trigger.
        """
        p = float(pressure_pa)
        if not (math.isfinite(p) and p > 0.0):
            raise ValueError('cutoff set point must be finite and > 0 Pa, got %r'
                             % (pressure_pa,))
        self.prm[P.P_CUT] = p

    def inject_faults(self, faults):
        """
        Replace the injected faults (faults.Fault each; empty: healthy) from now on.

        Onsets count from the model time of the call (``t``), as a test bench injects a
        fault "in 2 s"; a fault already in effect is replaced by its new set, each target
        restored first (faults.install).  Returns the faults as installed.
        """
        self._faults = fault_set.install(self.prm, faults, t0_s=-self.t)
        self._faults_t0 = self.t
        return self._faults

    def renew_parameters(self, prm):
        """
        Take new healthy packed parameters ``prm`` (the tool at other temperatures).

        The cutoff set point in force and the injected faults stay, on their schedule:
        each fault acts on the new healthy values.
        """
        cutoff = self.prm[P.P_CUT]
        self.prm[:] = prm
        self.prm[P.P_CUT] = cutoff
        if getattr(self, '_faults', ()):
            fault_set.install(self.prm, self._faults, t0_s=-self._faults_t0)

    def active_faults(self):
        """Return the injected faults' ground truth now (faults.truth, onsets from injection)."""
        faults = getattr(self, '_faults', ())
        return fault_set.truth(faults, self.t - getattr(self, '_faults_t0', 0.0))

    @property
    def cutoff_pressure_pa(self):
        """Return the cutoff set point [Pa, gauge]."""
        return float(self.prm[P.P_CUT])

    def step_until(self, t, max_samples=None):
        """
        Run every sample whose time is at or before t; return the number run.

        ``max_samples`` bounds the work of one call (a real-time shell that fell behind
        jumps its clock instead, see ``skip_to``).
        """
        target = math.floor(t / self.sample_period_s + 1e-9) + 1
        n = target - int(self.est[E.SAMPLE])
        if max_samples is not None:
            n = min(n, int(max_samples))
        if n <= 0:
            return 0
        sched = np.array([0.0])
        status, self.h, done, _ = driver.run(
            self.x, self.est, self.pst, n, sched, np.array([self._trigger]),
            np.array([self._voltage]),
            np.array([self._retract]), self.prm, self.rtol, self.atol,
            self.tool.solver.max_step_s, self.h, self.stats, self._work,
            self._no_record, 0, 0, -1.0, self._u)
        self._k = int(self.est[E.SAMPLE])
        check_status(status, self.t)
        return done

    def skip_to(self, t):
        """Jump the sample clock forward to t without integrating (state held)."""
        k = math.floor(t / self.sample_period_s + 1e-9)
        if k > self.est[E.SAMPLE]:
            self.est[E.SAMPLE] = k
            self._k = k

    def outputs(self):
        """
        Return the state and derived outputs at model time ``t`` (SI, gauge pressures).

        The electronics of the sample at ``t`` (sensor reading, cutoff latch, motor drive)
        are evaluated, on a copy, with the inputs now set: the dict is the row an offline
        run records at ``t``, so a shell that publishes it agrees with ``simulate`` sample
        for sample, also on the sample where the motor switches.
        """
        x = self.x
        t = self.t
        est = self.est.copy()
        u = np.empty(3)
        u[U.MOTOR_ON] = electronics.update(est, t, self._trigger, self._retract, x[S.P_CYL],
                                           self.pst[PS.V_MIN], self.prm)
        pack_on = self.prm[P.PACK_ON] > 0.5
        u[U.VOLTAGE] = self.pst[PS.EMF] if pack_on else self._voltage
        u[U.RETURN] = self._retract
        y = np.empty(N_OUTPUTS)  # per call: kernels release the GIL, no shared buffer
        outputs_into(x, u, self.prm, y)
        out = {
            't': float(t),
            'pump_pressure_pa': float(x[S.P_PUMP]),
            'cylinder_pressure_pa': float(x[S.P_CYL]),
            'sensor_pa': float(est[E.SENSOR]),
            'ram_position_m': float(x[S.X_RAM]),
            'ram_velocity_m_s': float(x[S.V_RAM]),
            'ram_force_n': float(y[Y.RAM_FORCE]),
            'motor_angle_rad': float(x[S.THETA_M]),
            'motor_speed_rad_s': float(x[S.OMEGA_M]),
            'motor_torque_nm': float(y[Y.LOAD_TORQUE]),
            'motor_current_a': float(y[Y.CURRENT]),
            'terminal_voltage_v': float(y[Y.TERMINAL_V]),
            'energy_j': float(x[S.ENERGY]),
            'motor_on': bool(est[E.MOTOR_ON] > 0.5),
            'latched': bool(est[E.LATCHED] > 0.5),
            'trigger': bool(self._trigger > 0.5),
            'retract': bool(self._retract > 0.5),
            'voltage_v': self._voltage,
            'cutoff_time_s': float(est[E.CUTOFF_T]) if est[E.CUTOFF_T] >= 0 else None,
            'trigger_time_s': float(est[E.TRIGGER_T]) if est[E.TRIGGER_T] >= 0 else None,
            'uv_latched': bool(est[E.UV_LATCHED] > 0.5),
            'uv_cutoff_time_s': (float(est[E.UV_CUTOFF_T]) if est[E.UV_CUTOFF_T] >= 0
                                 else None),
        }
        if pack_on:
            out.update(self.pack_outputs())
        return out

    def pack_outputs(self):
        """
        Return the pack's charge by coulomb counting and its cells' voltages.

        ``battery_charge_ah`` is what the smallest series group holds (its cells' SoC
        times their capacity), ``battery_capacity_ah`` that group's full charge,
        ``cell_voltage_v`` each cell's terminal voltage at the last sample (series-major).
        Empty without a pack.
        """
        if self.battery is None:
            return {}
        pst, bat = self.pst, self.battery
        n_par, cap = bat.pack.parallel, bat.cell.capacity_ah
        factor = bat.pack.capacity_factor
        groups = [range(g * n_par, (g + 1) * n_par) for g in range(bat.pack.series)]
        full = [sum(cap * factor[c] for c in grp) for grp in groups]
        held = [sum(cap * factor[c] * pst[PS.SOC + c] for c in grp) for grp in groups]
        g = int(np.argmin(held))
        return {'battery_charge_ah': float(max(held[g], 0.0)),
                'battery_capacity_ah': float(full[g]),
                'battery_temperature_c': float(bat.state.temperature_c),
                'cell_voltage_v': tuple(float(v) for v in
                                        pst[PS.CELL_V:PS.CELL_V + bat.pack.n_cells])}
