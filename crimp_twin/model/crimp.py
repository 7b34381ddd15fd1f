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
from typing import Optional

import numpy as np

from .pack import stored_rc
from .params import ToolParams
from .simulate import InputSchedule, simulate
from .states import K, P, PS, S, Y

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
    energy_budget: dict = dataclasses.field(default_factory=dict)
    pack: Optional[dict] = None     # pack_budget, with a pack in the loop
    relief_volume_m3: float = 0.0   # oil the relief valve let out of the cylinder [m^3]
    relief_open_time_s: float = math.nan  # first time it passed flow, nan if never [s]
    faults: tuple = ()              # the injected faults (faults.Fault.as_dict each)

    def as_dict(self):
        return dataclasses.asdict(self)


def _integral(power_w, t):
    return float(np.trapezoid(power_w, t)) if t.size > 1 else 0.0


# The energy budget of a crimp (``energy_budget``): where the electrical energy goes, in
# the order of the power flow from the battery to the connector.
BUDGET_ITEMS = (
    ('no_load_j', 'no-load draw of motor and drive (V i_o, Eq. 5)'),
    ('motor_drive_loss_j', 'motor and drive loss (V c_is T_L - T_L omega; includes the '
                           "rotor's run-down, which the static Eq. 5 does not charge)"),
    ('gear_loss_j', 'gear-train loss (1/eta - 1) abs(T_s) omega_s'),
    ('seal_friction_j', 'piston seal friction'),
    ('viscous_damping_j', 'viscous damping of piston (c_p) and ram (c_r)'),
    ('leakage_j', 'leakage past the piston'),
    ('valve_throttling_j', 'throttling in the check valves (and the return valve)'),
    ('ball_impacts_j', 'check-valve ball impacts (plastic landings on seat and stop)'),
    ('oil_compression_j', 'oil compression in the pump chamber and the cylinder'),
    ('spring_j', 'return spring (stored)'),
    ('connector_work_j', 'work on the connector'),
    ('other_j', 'piston inertia, ram kinetic energy, end stops, reservoir pressure'),
    ('as_computed_slip_j', 'energy the as-computed slip creates (negative; 0 for the '
                           'physics)'),
)
# The closure the budget must meet: the items sum to the electrical energy within this.
BUDGET_CLOSURE_PCT = 0.5


def energy_budget(tool: ToolParams, res):
    """
    Where the electrical energy of a run goes, and the physical lower bound of it.

    Every item but the spring (a state function) is the time integral of its power in
    ``res.y`` (states.Y); the powers sum to V i at every instant (the continuity of the
    pump chamber times p_p, of the cylinder times p_c, Eq. 16 times v_r), so the items
    sum to the electrical energy (the integrator's own quadrature) up to the sampling of
    the powers.  ``lower_bound_j`` is the energy delivered at the cylinder (connector
    work, oil compression in the cylinder, spring) over the gear efficiency: the energy
    of the same crimp with a lossless motor, drive and pump.

    ``ball_impacts_j`` is not a power: it is what the plastic landings of the check-valve
    balls took out of them (their kinetic energy, and the spring energy of the move onto
    the seat or stop), booked by the integrator at each landing
    (``SimResult.ball_impacts_j``, ``integrator.land_balls``); ``ball_landings`` counts
    them.  The balls' own energy is the work of the pressure on them (Eq. 13), which the
    pump continuity (Eq. 8) does not draw from the oil: it does not pass through the
    electrical energy, and its share of it, a few millionths, is far inside the
    closure's tolerance (docs/model.md, energy budget).

    Returns
    -------
    dict
        The BUDGET_ITEMS [J], ``details`` (the parts of the lumped items [J]),
        ``ball_landings``, ``electrical_j``, ``sum_j``, ``closure_pct`` (sum over
        electrical, minus 1, in %), ``delivered_at_cylinder_j`` and ``lower_bound_j``.

    """
    t, y, x = res.t, res.y, res.x

    def integral(*cols):
        return sum(_integral(y[:, c], t) for c in cols)

    cy = tool.cylinder
    x_r, v_r = x[:, S.X_RAM], x[:, S.V_RAM]
    spring = 0.5 * cy.spring_rate_n_per_m * ((x_r[-1] + cy.spring_preload_m) ** 2
                                             - (x_r[0] + cy.spring_preload_m) ** 2)
    ram_ke = 0.5 * cy.ram_mass_kg * (v_r[-1] ** 2 - v_r[0] ** 2)
    om, i_f = x[:, S.OMEGA_M], x[:, S.I_F]
    m = tool.motor
    details = {
        # the rotor's kinetic energy and the winding's magnetic energy (stored; both in
        # the motor and drive loss item): the spin-up, and the run-down after the cutoff
        'rotor_kinetic_j': 0.5 * m.inertia_kg_m2 * float(om[-1] ** 2 - om[0] ** 2),
        'winding_magnetic_j': 0.5 * m.inductance_h * float(i_f[-1] ** 2 - i_f[0] ** 2),
        'piston_damping_j': integral(Y.P_PISTON_LOSS),
        'ram_damping_j': integral(Y.P_RAM_LOSS),
        'oil_compression_pump_j': integral(Y.P_COMP_PUMP),
        'oil_compression_cylinder_j': integral(Y.P_COMP_CYL),
        'piston_inertia_j': integral(Y.P_PISTON_INERTIA),
        'ram_kinetic_j': float(ram_ke),
        'end_stops_j': -integral(Y.P_STOP),
        'reservoir_j': integral(Y.P_RESERVOIR),
        # the ball impacts' kinetic part (the rest: the spring energy of the landings' moves)
        'ball_impacts_kinetic_j': float(getattr(res, 'ball_impacts_kinetic_j', 0.0)),
    }
    items = {
        'no_load_j': integral(Y.P_NO_LOAD),
        'motor_drive_loss_j': integral(Y.POWER) - integral(Y.P_NO_LOAD, Y.P_SHAFT),
        'gear_loss_j': integral(Y.P_GEAR_LOSS),
        'seal_friction_j': integral(Y.P_SEAL_LOSS),
        'viscous_damping_j': details['piston_damping_j'] + details['ram_damping_j'],
        'leakage_j': integral(Y.P_LEAK_LOSS),
        'valve_throttling_j': integral(Y.P_THROTTLE),
        'ball_impacts_j': float(getattr(res, 'ball_impacts_j', 0.0)),
        'oil_compression_j': (details['oil_compression_pump_j']
                              + details['oil_compression_cylinder_j']),
        'spring_j': float(spring),
        'connector_work_j': integral(Y.P_LOAD),
        'other_j': (details['piston_inertia_j'] + details['ram_kinetic_j']
                    + details['end_stops_j'] + details['reservoir_j']),
        'as_computed_slip_j': -integral(Y.P_SLIP),
    }
    electrical = float(x[-1, S.ENERGY] - x[0, S.ENERGY])
    total = sum(items.values())
    delivered = (items['connector_work_j'] + details['oil_compression_cylinder_j']
                 + items['spring_j'])
    out = dict(items)
    out.update({
        'details': details, 'ball_landings': int(res.stats.get('ball_landings', 0)),
        'electrical_j': electrical, 'sum_j': total,
        'closure_pct': (total / electrical - 1.0) * 100.0 if electrical > 0 else math.nan,
        'delivered_at_cylinder_j': delivered,
        'lower_bound_j': delivered / tool.gear.efficiency,
    })
    return out


def pack_budget(res, tool=None):
    """
    Return the pack's books of a run with the pack in the loop (``battery``) [J].

    ``chemical_j`` (sum of OCV q over the cells) is what the cells gave up; it goes to the
    tool's terminals (``terminal_j``, the integrator's S.ENERGY), the R0 heat, the contact
    heat and the RC pairs (heat v1^2 / R1 plus the change of C1 v1^2 / 2).
    ``residual_pct`` is the physics residual: chemical energy less every sink and store,
    over the chemical energy, in %.  With ``tool``, ``closure_with_tool_pct`` closes the
    whole chain: the chemical energy against the pack's sinks and stores plus every item
    of the tool's ``energy_budget`` (up to the sampling of its powers).  Returns None
    without a pack.
    """
    p, p0 = res.pack_state, res.pack_state0
    if p is None:
        return None
    if tool is not None:
        # the whole chain: chemical energy = pack heat and store + the tool's budget items
        tool_sum = energy_budget(tool, res)['sum_j']
    terminal = float(res.final_state[S.ENERGY] - res.x[0, S.ENERGY])
    chem = p[PS.CHEM_J] - p0[PS.CHEM_J]
    stored = _rc_stored(res) - p0[PS.STORED0_J]
    heat = {'heat_r0_j': p[PS.HEAT_R0_J] - p0[PS.HEAT_R0_J],
            'heat_rc_j': p[PS.HEAT_RC_J] - p0[PS.HEAT_RC_J],
            'heat_contact_j': p[PS.HEAT_CONTACT_J] - p0[PS.HEAT_CONTACT_J]}
    sinks = terminal + sum(heat.values()) + stored
    out = {'chemical_j': float(chem), 'terminal_j': terminal, 'rc_stored_j': float(stored)}
    out.update({k: float(v) for k, v in heat.items()})
    out['pack_heat_j'] = float(sum(heat.values()))
    out['residual_pct'] = float((chem - sinks) / chem * 100.0) if chem > 0 else math.nan
    if tool is not None and chem > 0:
        whole = sinks - terminal + tool_sum
        out['closure_with_tool_pct'] = float((chem - whole) / chem * 100.0)
    return out


def _rc_stored(res):
    return stored_rc(res.pack_state, res.prm)


def _crimps_per_charge(tool, res, energy):
    """
    Crimps from a full charge: the pack's usable energy over the crimp's (ideal source).

    With the pack in the loop: the pack's capacity (its smallest series group's) over the
    crimp's charge, by coulomb counting.
    """
    if res.pack_state is not None:
        q = float(res.final_state[S.CHARGE] - res.x[0, S.CHARGE])
        n_ser, n_par = int(res.prm[P.PK + K.N_SER]), int(res.prm[P.PK + K.N_PAR])
        cap = min(sum(res.prm[P.PK + K.CAP + g * n_par + j] for j in range(n_par))
                  for g in range(n_ser))
        return cap / q if q > 0 else float('inf')
    return tool.battery.pack_energy_j / energy if energy > 0 else float('inf')


def summarise(tool: ToolParams, connector: str, voltage_v: float, res, time_limit_s,
              faults=()):
    """Build a CrimpSummary from a SimResult of a crimp started at t = 0 (with ``faults``)."""
    t = res.t
    cut = res.cutoff_time_s
    completed = math.isfinite(cut)
    uv = getattr(res, 'uv_cutoff_time_s', math.nan)
    if not completed and math.isfinite(uv):
        k = min(int(np.searchsorted(t, uv - 1e-9)), t.size - 1)
        reason = ('under-voltage cutoff: a cell below %.2f V under load for %.0f ms, at '
                  '%.1f bar' % (res.prm[P.UV_CUT], res.prm[P.UV_DEBOUNCE] * 1e3,
                                res.sensor_pa[k] / 1e5))
        t_crimp = uv - (res.trigger_time_s if math.isfinite(res.trigger_time_s) else 0.0)
    elif completed:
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
        crimps_per_charge=_crimps_per_charge(tool, res, energy),
        losses_j=losses, simulated_time_s=float(res.t_end), wall_time_s=res.wall_time_s,
        real_time_factor=res.t_end / res.wall_time_s if res.wall_time_s > 0 else float('inf'),
        steps=int(res.stats['steps']), energy_budget=energy_budget(tool, res),
        pack=pack_budget(res, tool), relief_volume_m3=_integral(res.y[:, Y.Q_RELIEF], t),
        relief_open_time_s=_first(t, res.y[:, Y.Q_RELIEF] > 0.0),
        faults=tuple(f.as_dict() for f in faults))


def _first(t, mask):
    idx = np.nonzero(mask)[0]
    return float(t[idx[0]]) if idx.size else math.nan


def run_crimp(tool: ToolParams, connector: str, *, voltage_v=None, time_limit_s=None,
              cutoff_pressure_pa=None, rtol=None, atol_scale=None, slip=None, battery=None,
              current='paper', faults=()):
    """
    Press the trigger at t = 0 until the cutoff (or the time limit); summarise.

    ``faults`` (faults.Fault each) are injected into the run, onsets from t = 0.

    ``slip`` (reading.Slip) runs the as-computed reading of the design study (it and the
    paper's tables use the ideal source with Eq. 5's current, ``current='paper'``, the
    paper's reading); ``battery`` (pack.Pack) puts a pack in the loop instead, with the
    physical current (simulate.simulate).

    Returns
    -------
    (CrimpSummary, SimResult)

    """
    voltage_v = tool.battery.nominal_voltage_v if voltage_v is None else float(voltage_v)
    if battery is not None:
        voltage_v = battery.open_circuit_v()    # the summary's voltage: the pack's at rest
    limit = tool.solver.time_limit_s if time_limit_s is None else float(time_limit_s)
    res = simulate(tool, connector, InputSchedule.constant(trigger=True, voltage_v=voltage_v),
                   limit, stop_after_cutoff=POST_CUTOFF_S, cutoff_pressure_pa=cutoff_pressure_pa,
                   rtol=rtol, atol_scale=atol_scale, slip=slip, battery=battery,
                   current=current, faults=faults)
    return summarise(tool, connector, voltage_v, res, limit, faults), res
