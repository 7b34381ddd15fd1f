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

"""One crimp: trigger pressed at t = 0 and held until the cutoff, summarised."""

import dataclasses
import math

import numpy as np

from .params import ToolParams
from .simulate import InputSchedule, simulate
from .states import S, Y

# Pressure that ends the low-pressure (free travel) phase, as a fraction of the cutoff.
TRANSITION_FRACTION = 0.05
# How long the run continues after the cutoff, to show the motor running down [s].
POST_CUTOFF_S = 0.1


@dataclasses.dataclass
class CrimpSummary:
    """Figures of one crimp (SI units, pressures gauge)."""

    connector: str
    voltage_v: float
    completed: bool
    reason: str
    crimp_time_s: float
    energy_j: float
    cutoff_cylinder_pressure_pa: float
    peak_pump_pressure_pa: float
    peak_cylinder_pressure_pa: float
    ram_travel_m: float
    ram_force_at_cutoff_n: float
    mean_motor_torque_nm: float
    mean_motor_speed_rad_s: float
    transition_time_s: float
    crimps_per_charge: float
    losses_j: dict
    simulated_time_s: float
    wall_time_s: float
    real_time_factor: float
    steps: int

    def as_dict(self):
        return dataclasses.asdict(self)


def _integral(power_w, t):
    return float(np.trapezoid(power_w, t)) if t.size > 1 else 0.0


def summarise(tool: ToolParams, connector: str, voltage_v: float, res, time_limit_s):
    """Build a CrimpSummary from a SimResult of a crimp started at t = 0."""
    t = res.t
    cut = res.cutoff_time_s
    completed = math.isfinite(cut)
    if completed:
        k = int(np.searchsorted(t, cut - 1e-9))
        k = min(k, t.size - 1)
        reason = 'cutoff at %.1f bar (sensed)' % (res.sensor_pa[k] / 1e5)
        t_crimp = cut - (res.trigger_time_s if math.isfinite(res.trigger_time_s) else 0.0)
    else:
        k = t.size - 1
        reason = ('no cutoff within the %.1f s time limit (stall, flat battery or load '
                  'above the rated force)' % time_limit_s)
        t_crimp = float(t[-1])
    on = res.motor_on > 0.5
    energy = float(res.x[-1, S.ENERGY])
    p_cut = tool.electronics.cutoff_pressure_pa
    above = np.nonzero(res.x[:, S.P_CYL] >= TRANSITION_FRACTION * p_cut)[0]
    trans = float(t[above[0]]) if above.size else float('nan')
    losses = {
        'gear_j': _integral(res.y[:, Y.P_GEAR_LOSS], t),
        'piston_damping_j': _integral(res.y[:, Y.P_PISTON_LOSS], t),
        'seal_friction_j': _integral(res.y[:, Y.P_SEAL_LOSS], t),
        'leakage_j': _integral(res.y[:, Y.P_LEAK_LOSS], t),
        'ram_damping_j': _integral(res.y[:, Y.P_RAM_LOSS], t),
        'motor_damping_j': _integral(res.y[:, Y.P_MOTOR_LOSS], t),
        'application_work_j': _integral(res.y[:, Y.P_LOAD], t),
        'shaft_work_j': _integral(res.y[:, Y.P_SHAFT], t),
    }
    return CrimpSummary(
        connector=connector, voltage_v=float(voltage_v), completed=completed, reason=reason,
        crimp_time_s=float(t_crimp), energy_j=energy,
        cutoff_cylinder_pressure_pa=float(res.x[k, S.P_CYL]),
        peak_pump_pressure_pa=float(res.x[:, S.P_PUMP].max()),
        peak_cylinder_pressure_pa=float(res.x[:, S.P_CYL].max()),
        ram_travel_m=float(res.x[k, S.X_RAM]),
        ram_force_at_cutoff_n=float(res.y[k, Y.RAM_FORCE]),
        mean_motor_torque_nm=float(res.y[on, Y.LOAD_TORQUE].mean()) if on.any() else 0.0,
        mean_motor_speed_rad_s=float(res.x[on, S.OMEGA_M].mean()) if on.any() else 0.0,
        transition_time_s=trans,
        crimps_per_charge=tool.battery.pack_energy_j / energy if energy > 0 else float('inf'),
        losses_j=losses, simulated_time_s=float(res.t_end), wall_time_s=res.wall_time_s,
        real_time_factor=res.t_end / res.wall_time_s if res.wall_time_s > 0 else float('inf'),
        steps=int(res.stats['steps']))


def run_crimp(tool: ToolParams, connector: str, *, voltage_v=None, time_limit_s=None,
              cutoff_pressure_pa=None, rtol=None, atol_scale=None):
    """
    Press the trigger at t = 0 until the cutoff (or the time limit); summarise.

    Returns
    -------
    (CrimpSummary, SimResult)

    """
    voltage_v = tool.battery.nominal_voltage_v if voltage_v is None else float(voltage_v)
    limit = tool.solver.time_limit_s if time_limit_s is None else float(time_limit_s)
    res = simulate(tool, connector, InputSchedule.constant(trigger=True, voltage_v=voltage_v),
                   limit, stop_after_cutoff=POST_CUTOFF_S, cutoff_pressure_pa=cutoff_pressure_pa,
                   rtol=rtol, atol_scale=atol_scale)
    return summarise(tool, connector, voltage_v, res, limit), res
