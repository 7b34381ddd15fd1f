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
A whole charge: crimp after crimp from one pack state until the pack stops the tool.

Each crimp runs with the full model (the pack in the Rodas4 integration, model/pack.py)
or the reduced one (the pack as a quasi-static source behind the reduced model's field
circuit, below), at the temperatures of its start (model/thermal.py says why that hold
is sound); then the retract and the rest to the next trigger press move the pack (its
idle draw, the RC pairs' exact relaxation: one ``pack.sample`` of the rest's length)
and the thermal network (one matrix exponential) exactly.  The charge ends at the first
crimp that does not complete: the pack's under-voltage cutoff, no cutoff pressure within
the time limit, or a cell emptied; that crimp is reported and never counted.

The reduced model with a pack: the field current is quasi-static in the reduced model,
i_f = (V - K_b omega) / R_F, so a pack of EMF E behind R_p is the same circuit with
V = E and R_F the motor's own resistance plus R_p (the drive's draw I_d adds I_d R_p of
sag).  E and R_p are taken at the crimp's midpoint (a first pass at the crimp's start
predicts the pack's state half-way); the crimp's charge int i_f dt + I_d t and its
int I^2 dt then move the cells by one exact ``pack.sample``.  The under-voltage cutoff
reads the cells at the crimp's end, under its highest current (the current rises with
the pressure): a lowest cell below the cutoff there ends the crimp, not counted.
"""

import dataclasses
import math
import time
from typing import Optional

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from .cluster import connect_scheduler
# load_thermal is config's (node/heat.py, test_node_heat and scripts/charge_study.py take it
# from here: their owners may import it from config)
from .config import DEFAULT_CONNECTOR, DEFAULT_THERMAL_FILE, load_thermal  # noqa: F401
from .model import pack as pack_model
from .model import thermal as th
from .model.crimp import run_crimp
from .model.params import ParamError
from .model.reduced import reduced_crimp
from .model.simulate import packed
from .model.states import PS, S, Y
from .plotting import pyplot
from .sweep import local_cluster

MODELS = ('full', 'reduced')
# Bounds on what one charge may be asked to run: an XC5.0 gives about 120 crimps, a
# 12 Ah pack would give 300; a day's work.
MAX_CRIMPS = 1000
MAX_HOURS = 24.0
# Longest piece of a rest or a reduced crimp moved by one exact pack.sample [s].
MOVE_STEP_S = 0.5
# The winding's insulation limit (class F, 155 degC): a charge stops before it.
WINDING_MAX_C = 155.0


@dataclasses.dataclass(frozen=True)
class Cadence:
    """
    The operator's rhythm: what happens between one crimp's cutoff and the next trigger.

    ``rest_s`` runs from the cutoff to the next trigger press and includes the retract
    (``retract_s``, the ram's return on its spring through the return valve, about 2 s
    per the tool file's return valve).  The default 30 s: an operator opens the head,
    takes out the crimped splice and places the next connector and the dies.  Or
    ``cadence_s``: one trigger press every cadence_s seconds, the rest being what the
    crimp leaves.  ``idle_draw_a``: the tool's electronics awake between crimps.
    """

    rest_s: float = 30.0
    retract_s: float = 2.0
    idle_draw_a: float = 0.02
    cadence_s: Optional[float] = None

    def __post_init__(self):
        for name in ('rest_s', 'retract_s', 'idle_draw_a'):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ParamError('%s: must be a finite number >= 0, got %r' % (name, v))
        if self.cadence_s is None and self.rest_s < self.retract_s:
            raise ParamError('rest: %g s is shorter than the retract (%g s): the ram would '
                             'not be back for the next crimp' % (self.rest_s, self.retract_s))
        if self.cadence_s is not None:
            c = self.cadence_s
            if not (isinstance(c, (int, float)) and math.isfinite(c) and c > self.retract_s):
                raise ParamError('cadence: %r s overlaps crimps: one crimp and its retract '
                                 '(%g s) need more than that' % (c, self.retract_s))
        if self.rest_s > MAX_HOURS * 3600.0:
            raise ParamError('rest: %g s is longer than a charge may run (%g h)'
                             % (self.rest_s, MAX_HOURS))

    def rest_after(self, crimp_time_s, crimp):
        """Return the rest after a crimp of ``crimp_time_s``; refuse a cadence it overlaps."""
        if self.cadence_s is None:
            return self.rest_s
        rest = self.cadence_s - crimp_time_s
        if rest < self.retract_s:
            raise ParamError('cadence: %g s overlaps crimp %d (%.2f s of crimp and %g s of '
                             'retract)' % (self.cadence_s, crimp, crimp_time_s,
                                           self.retract_s))
        return rest


@dataclasses.dataclass(frozen=True)
class Condition:
    """One charge to simulate: a tool, a pack in its start state, the air, the rhythm."""

    name: str
    tool: object                 # model.params.ToolParams
    battery: object              # model.pack.Pack, in its start state
    thermal: object              # model.thermal.ThermalParams
    connector: str = DEFAULT_CONNECTOR
    ambient_c: float = 25.0
    winding_c: Optional[float] = None   # start temperatures (default: the ambient)
    oil_c: Optional[float] = None
    cadence: Cadence = Cadence()
    model: str = 'full'
    hold_temperatures: bool = False     # winding and oil at their calibration values
    max_crimps: int = 400
    max_hours: float = 12.0
    # the motor's own resistance at the calibration (default: motor.resistance_ohm less
    # this pack's share; an aged pack gives the new pack's value, see ``aged``)
    motor_own_ohm: Optional[float] = None

    def check(self):
        """Refuse bad input with the field and the reason; return self."""
        if self.model not in MODELS:
            raise ParamError('model: must be one of %s, got %r'
                             % ('/'.join(MODELS), self.model))
        self.tool.connector(self.connector)
        o = self.thermal.oil
        for where, t_c in (('ambient', self.ambient_c),
                           ('winding temperature', self.winding_c),
                           ('oil temperature', self.oil_c)):
            if t_c is not None:
                o.check_temperature(where, t_c)
        self.battery.cell.check_temperature('ambient', self.ambient_c)
        if not (isinstance(self.max_crimps, int) and 1 <= self.max_crimps <= MAX_CRIMPS):
            raise ParamError('max crimps: must be a whole number from 1 to %d, got %r'
                             % (MAX_CRIMPS, self.max_crimps))
        h = self.max_hours
        if not (isinstance(h, (int, float)) and math.isfinite(h) and 0.0 < h <= MAX_HOURS):
            raise ParamError('max hours: must be above 0 and at most %g, got %r'
                             % (MAX_HOURS, h))
        return self


def aged(battery, tool, resistance_factor=2.0, capacity_factor=0.8):
    """
    Return (``battery`` aged, the motor's own resistance to keep with it [ohm]).

    Every cell's resistances (R0 and R1) and capacity are scaled.  The motor's own
    resistance stays the one of the new pack's split of the lumped fit
    (motor.resistance_ohm less Pack.lumped_share_ohm of the new pack): pass it as
    ``Condition.motor_own_ohm``, else the aged pack's larger share would shrink it.
    """
    pk = battery.pack
    old = dataclasses.replace(
        pk, resistance_factor=tuple(resistance_factor * f for f in pk.resistance_factor),
        capacity_factor=tuple(capacity_factor * f for f in pk.capacity_factor))
    name = '%s, aged (R x%g, capacity x%g)' % (battery.name, resistance_factor,
                                               capacity_factor)
    own = tool.motor.resistance_ohm - battery.lumped_share_ohm()
    return dataclasses.replace(battery, pack=old, name=name), own


# -- the pack carried from crimp to crimp ------------------------------------------------

class _Carried:
    """A pack whose state (SoC, RC pairs) is carried over from the previous crimp."""

    def __init__(self, battery, pst):
        self.battery = battery
        self.pst = pst

    def __getattr__(self, name):
        # everything but the state is the pack's own (name, cell, pack, lumped share, ...)
        return getattr(self.battery, name)

    def open_circuit_v(self, state=None):
        """Open-circuit voltage at the carried SoC (the RC pairs at rest) [V]."""
        if state is None:
            n = self.battery.pack.n_cells
            state = pack_model.PackState(
                soc=tuple(float(v) for v in self.pst[PS.SOC:PS.SOC + n]),
                temperature_c=self.battery.state.temperature_c)
        return self.battery.open_circuit_v(state)

    def pack_into(self, prm):
        self.battery.pack_into(prm)

    def initial_state(self, prm):
        pst = self.pst.copy()
        pst[PS.LAST_Q] = 0.0
        pst[PS.LAST_Q2] = 0.0
        pack_model.refresh(pst, prm)
        pst[PS.STORED0_J] = pack_model.stored_rc(pst, prm)
        return pst


def _move_pack(pst, prm, dt, charge_as, charge_sq, current_end):
    """Move the cells by a charge over dt exactly (pack.sample); return the books' deltas."""
    keys = (PS.CHEM_J, PS.HEAT_R0_J, PS.HEAT_RC_J, PS.HEAT_CONTACT_J)
    before = [pst[k] for k in keys]
    stored0 = pack_model.stored_rc(pst, prm)
    if dt > 0.0:
        # in pieces of at most MOVE_STEP_S, each under the mean current: exact for the
        # RC pairs and the charge, and the OCV of the books follows the SoC within the
        # interval (at the empty end the OCV falls 0.1 V per cell over one crimp)
        n = max(1, int(math.ceil(dt / MOVE_STEP_S)))
        x = np.zeros(S.CHARGE_SQ + 1)
        pst[PS.LAST_Q] = 0.0
        pst[PS.LAST_Q2] = 0.0
        for j in range(1, n + 1):
            x[S.CHARGE] = charge_as * j / n
            x[S.CHARGE_SQ] = charge_sq * j / n
            pack_model.sample(pst, x, dt / n, current_end, prm)
    chem, r0, rc, contact = [pst[k] - b for k, b in zip(keys, before)]
    heat = r0 + rc + contact
    stored = pack_model.stored_rc(pst, prm) - stored0
    return {'chemical_j': chem, 'pack_heat_j': heat, 'terminal_j': chem - heat - stored}


def sustained_minimum(v, window):
    """Lowest value of ``v`` held for ``window`` samples (min of the running maximum)."""
    v = np.asarray(v, dtype=float)
    if v.size == 0:
        return math.nan
    if v.size <= window:
        return float(v.max())
    return float(sliding_window_view(v, window).max(axis=1).min())


def energy_left_j(battery, pst, n_cells, t_c):
    """Chemical energy left in the cells at rest, sum Q_k int_0^SoC_k OCV ds [J]."""
    cell = battery.cell
    knots = np.asarray(cell.soc_grid)
    total = 0.0
    for k in range(n_cells):
        soc = min(1.0, max(0.0, pst[PS.SOC + k]))
        s = np.append(knots[knots < soc], soc)   # the OCV is linear between the knots
        v = np.array([cell.ocv_at(x, t_c) for x in s])
        cap = 3600.0 * cell.capacity_ah * battery.pack.capacity_factor[k]
        total += cap * float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(s)))
    return total


# -- one crimp ---------------------------------------------------------------------------

def _full_crimp(tool_k, cond, battery, pst):
    summ, res = run_crimp(tool_k, cond.connector, battery=_Carried(battery, pst))
    pb = summ.pack
    on = res.motor_on > 0.5
    ts = tool_k.electronics.sample_period_s
    window = max(1, int(round(battery.pack.cutoff_debounce_s / ts)))
    v_min = sustained_minimum(res.y[on, Y.TERMINAL_V], window)
    return summ, res.pack_state.copy(), res.prm, {
        'chemical_j': pb['chemical_j'], 'pack_heat_j': pb['pack_heat_j'],
        'terminal_j': pb['terminal_j'], 'min_terminal_v': v_min,
        'duration_s': float(res.t_end), 'wall_s': float(res.wall_time_s)}


def _reduced_crimp(tool_k, cond, battery, pst, prm, guess=None):
    i_d = battery.pack.drive_draw_a
    own = tool_k.motor.resistance_ohm - battery.lumped_share_ohm()
    start = time.perf_counter()
    p = pst.copy()
    pack_model.refresh(p, prm)
    table = None
    # the pack at the crimp's midpoint, predicted by the previous crimp's charge (the
    # first crimp runs once at the pack's present state to predict it)
    for _ in range(1 if guess is not None else 2):
        if guess is not None:
            p = pst.copy()
            _move_pack(p, prm, 0.5 * guess[0], 0.5 * guess[1], 0.5 * guess[2], guess[3])
        emf, r_p = p[PS.EMF], p[PS.R_EFF]
        motor = dataclasses.replace(tool_k.motor, resistance_ohm=own + r_p)
        tool_r = dataclasses.replace(tool_k, motor=motor)
        summ, check, cur = reduced_crimp(tool_r, cond.connector, voltage_v=emf - r_p * i_d,
                                         table=table, currents=True)
        table = cur['table']
        t = summ.crimp_time_s
        q = cur['charge_as'] + i_d * t
        q2 = cur['charge_sq_a2s'] + 2.0 * i_d * cur['charge_as'] + i_d * i_d * t
        guess = (t, q, q2, cur['current_end_a'] + i_d)
    books = _move_pack(pst, prm, guess[0], guess[1], guess[2], guess[3])
    books['min_terminal_v'] = float(pst[PS.EMF] - pst[PS.R_EFF] * guess[3])
    books['duration_s'] = guess[0]
    books['wall_s'] = time.perf_counter() - start
    reason = summ.reason
    completed = summ.completed
    if completed and pst[PS.V_MIN] < battery.pack.cutoff_cell_voltage_v:
        completed = False
        reason = ("under-voltage cutoff: a cell at %.2f V under the crimp's final %.1f A, "
                  'below %.2f V' % (pst[PS.V_MIN], guess[3],
                                    battery.pack.cutoff_cell_voltage_v))
    if completed and not check.valid:
        # outside its validity the reduced figures are wrong by more than the documented
        # error (docs/reduced.md): the charge stops there rather than count them
        completed = False
        reason = ("outside the reduced model's validity (%s): the rest of this charge "
                  'needs --model full' % check.reason)
    summ = dataclasses.replace(summ, completed=completed, reason=reason)
    books['guess'] = guess
    return summ, books


def _heats(summ, books):
    """Split one crimp's heat over the tool's nodes: (winding, housing, oil) [J]."""
    loss = summ.losses_j
    shaft = loss['shaft_work_j']
    housing = loss['gear_j'] + loss['motor_damping_j']
    winding = max(0.0, books['terminal_j'] - shaft - loss['motor_damping_j'])
    # what entered the pump and was not work on the connector ends as the oil's heat
    # by the end of the retract (the spring's and the compressed oil's energy are
    # throttled through the return valve)
    oil = max(0.0, shaft - loss['gear_j'] - loss['application_work_j'])
    return winding, housing, oil


# -- the charge --------------------------------------------------------------------------

ROW_FIELDS = ['crimp', 'completed', 'reason', 'crimp_time_s', 'energy_cells_j',
              'energy_tool_j', 'pack_heat_j', 'min_terminal_v', 'soc_after',
              'cell_max_c', 'winding_c', 'housing_c', 'oil_c', 'rest_s', 'wall_time_s']


def run_charge(cond: Condition, progress=None):
    """
    Simulate one charge; return its result (a dict: condition, rows, totals).

    ``progress`` (callable) receives each row as it is done.  Ctrl-C ends the charge
    where it is: the result says ``complete: false`` and ``ended_by: interrupted``.
    """
    cond.check()
    battery = cond.battery
    thermal = cond.thermal
    n_cells = battery.pack.n_cells
    net = th.Network(thermal, n_cells)
    amb = float(cond.ambient_c)
    temps = np.full(net.n, amb)
    temps[th.W] = amb if cond.winding_c is None else cond.winding_c
    temps[th.OIL] = amb if cond.oil_c is None else cond.oil_c
    if cond.hold_temperatures:
        temps[th.W] = thermal.motor.calibration_temperature_c
        temps[th.OIL] = thermal.oil.calibration_temperature_c
        temps[th.H] = temps[th.W]
    cells0 = battery.with_state(temperature_c=float(temps[th.CELL0:].mean()))
    share = battery.lumped_share_ohm()
    tool0 = th.adjusted(cond.tool, thermal, temps[th.W], temps[th.OIL], share,
                        cond.motor_own_ohm)
    _, pst = packed(tool0, cond.connector, battery=cells0)
    e0 = energy_left_j(battery, pst, n_cells, temps[th.CELL0:].mean())
    rows = []
    clock = 0.0
    wall0 = time.perf_counter()
    ended_by = None
    complete = True
    used = 0.0
    guess = None
    try:
        for k in range(1, cond.max_crimps + 1):
            t_cell = float(temps[th.CELL0:].mean())
            try:
                cells = battery.with_state(temperature_c=t_cell)
            except ParamError:
                ended_by = ('the pack is above its temperature limit (%.1f degC > %g degC): '
                            'it stops the tool' % (temps[th.CELL0:].max(),
                                                   battery.cell.temperature_max_c))
                break
            if temps[th.W] > WINDING_MAX_C:
                ended_by = 'the winding is above its insulation limit (%g degC)' % WINDING_MAX_C
                break
            if temps[th.OIL] > thermal.oil.temperature_max_c:
                ended_by = 'the oil is above its limit (%g degC)' % thermal.oil.temperature_max_c
                break
            tool_k = th.adjusted(cond.tool, thermal, temps[th.W], temps[th.OIL], share,
                                 cond.motor_own_ohm)
            prm, _ = packed(tool_k, cond.connector, battery=cells)
            if cond.model == 'full':
                summ, pst_new, prm, books = _full_crimp(tool_k, cond, cells, pst)
                pst = pst_new
            else:
                summ, books = _reduced_crimp(tool_k, cond, cells, pst, prm, guess)
                guess = books['guess']
            used += books['chemical_j']
            completed = summ.completed
            reason = summ.reason
            empty = [j for j in range(n_cells) if pst[PS.SOC + j] < 0.0]
            if completed and empty:
                completed = False
                reason = 'the pack is empty: cell %d below 0 %% state of charge' % empty[0]
            # the crimp's heat, as constant powers over its duration
            dur = max(books['duration_s'], 1e-9)
            q = np.zeros(net.n)
            q[th.W], q[th.H], q[th.OIL] = _heats(summ, books)
            r0 = [battery.cell.r0_at(min(1.0, max(0.0, pst[PS.SOC + j])), t_cell)
                  * battery.pack.resistance_factor[j] for j in range(n_cells)]
            shares = th.cell_heat_shares(r0, battery.pack.parallel)
            q[th.CELL0:] = books['pack_heat_j'] * shares
            if not cond.hold_temperatures:
                temps = net.advance(temps, dur, amb, q / dur)
            else:
                temps[th.CELL0:] = net.advance(temps, dur, amb, q / dur)[th.CELL0:]
            clock += books['duration_s']
            row = {'crimp': k, 'completed': bool(completed), 'reason': reason,
                   'crimp_time_s': float(summ.crimp_time_s),
                   'energy_cells_j': float(books['chemical_j']),
                   'energy_tool_j': float(books['terminal_j']),
                   'pack_heat_j': float(books['pack_heat_j']),
                   'min_terminal_v': float(books['min_terminal_v']),
                   'soc_after': float(min(pst[PS.SOC:PS.SOC + n_cells])),
                   'cell_max_c': float(temps[th.CELL0:].max()),
                   'winding_c': float(temps[th.W]), 'housing_c': float(temps[th.H]),
                   'oil_c': float(temps[th.OIL]), 'rest_s': 0.0,
                   'wall_time_s': float(books['wall_s'])}
            if not completed:
                rows.append(row)
                ended_by = reason
                break
            rest = cond.cadence.rest_after(summ.crimp_time_s, k)
            if clock + rest > cond.max_hours * 3600.0:
                rows.append(row)
                ended_by = 'the time limit of the charge (%g h)' % cond.max_hours
                complete = False
                break
            i_idle = cond.cadence.idle_draw_a
            rb = _move_pack(pst, prm, rest, i_idle * rest, i_idle * i_idle * rest, i_idle)
            used += rb['chemical_j']
            q = np.zeros(net.n)
            if rest > 0.0:
                q[th.H] = rb['terminal_j'] / rest
                q[th.CELL0:] = rb['pack_heat_j'] * shares / rest
            if not cond.hold_temperatures:
                temps = net.advance(temps, rest, amb, q)
            else:
                temps[th.CELL0:] = net.advance(temps, rest, amb, q)[th.CELL0:]
            clock += rest
            row['rest_s'] = float(rest)
            rows.append(row)
            if progress is not None:
                progress(row)
        else:
            ended_by = 'the crimp limit of the charge (%d crimps)' % cond.max_crimps
            complete = False
    except KeyboardInterrupt:
        ended_by = 'interrupted'
        complete = False
    wall = time.perf_counter() - wall0
    counted = sum(1 for r in rows if r['completed'])
    first = next((r for r in rows if r['completed']), None)
    last = next((r for r in reversed(rows) if r['completed']), None)
    left = energy_left_j(battery, pst, n_cells, temps[th.CELL0:].mean())
    totals = {
        'crimps_per_charge': counted, 'complete': complete, 'ended_by': ended_by,
        'energy_used_j': float(used), 'energy_at_start_j': float(e0),
        'energy_left_j': float(left), 'tool_time_s': float(clock),
        'wall_time_s': float(wall),
        'speed_vs_tool': float(clock / wall) if wall > 0 else math.inf,
        'divided_by_first_crimp': (float(cond.tool.battery.pack_energy_j
                                         / first['energy_tool_j']) if first else math.nan),
        'first': first, 'last': last,
        'end_temperatures_c': {'winding': float(temps[th.W]), 'housing': float(temps[th.H]),
                               'oil': float(temps[th.OIL]),
                               'cell_max': float(temps[th.CELL0:].max())},
    }
    return {'condition': describe(cond), 'rows': rows, 'totals': totals}


def describe(cond):
    """Return the condition as plain data (JSON)."""
    st = cond.battery.state
    return {'name': cond.name, 'pack': cond.battery.name, 'model': cond.model,
            'connector': cond.connector, 'ambient_c': cond.ambient_c,
            'winding_c': cond.winding_c, 'oil_c': cond.oil_c,
            'soc': list(st.soc), 'cell_c': st.temperature_c,
            'rest_s': cond.cadence.rest_s, 'retract_s': cond.cadence.retract_s,
            'cadence_s': cond.cadence.cadence_s, 'idle_draw_a': cond.cadence.idle_draw_a,
            'hold_temperatures': cond.hold_temperatures,
            'cutoff_rule': ('the pack ends the drive when its lowest cell stays below %.2f V '
                            'under load for %.0f ms; a crimp that does not reach the '
                            'cutoff pressure or empties a cell is not counted'
                            % (cond.battery.pack.cutoff_cell_voltage_v,
                               1e3 * cond.battery.pack.cutoff_debounce_s))}


def not_run(cond):
    """Return the result of a charge that Ctrl-C stopped before it began."""
    nan = math.nan
    return {'condition': describe(cond), 'rows': [], 'totals': {
        'crimps_per_charge': 0, 'complete': False, 'ended_by': 'interrupted',
        'energy_used_j': 0.0, 'energy_at_start_j': nan, 'energy_left_j': nan,
        'tool_time_s': 0.0, 'wall_time_s': 0.0, 'speed_vs_tool': nan,
        'divided_by_first_crimp': nan, 'first': None, 'last': None,
        'end_temperatures_c': {'winding': nan, 'housing': nan, 'oil': nan,
                               'cell_max': nan}}}


def run_charges(conditions, *, jobs=1, scheduler=None, progress=None):
    """
    Run several charges, here (``jobs`` 1) or on a local or remote dask cluster.

    Ctrl-C returns what is done: the charge under way ends as ``run_charge`` ends it
    (here), the ones not begun or not returned are ``not_run`` results.
    """
    out = [None] * len(conditions)
    try:
        if scheduler is None and (jobs == 1 or len(conditions) <= 1):
            for i, c in enumerate(conditions):
                out[i] = run_charge(c)
                if progress is not None:
                    progress(i + 1, len(conditions))
        else:
            _run_dask(conditions, out, jobs, scheduler, progress)
    except KeyboardInterrupt:
        pass
    return [r if r is not None else not_run(c) for r, c in zip(out, conditions)]


def _run_dask(conditions, out, jobs, scheduler, progress):
    # dask only for a parallel run (the optional extra crimp_twin[dask])
    from distributed import as_completed, Client

    if scheduler is None:
        cluster = local_cluster(min(jobs, len(conditions)))
        client = Client(cluster)
    else:
        cluster = None
        client = connect_scheduler(scheduler)
    try:
        futures = {client.submit(run_charge, c, pure=False): i
                   for i, c in enumerate(conditions)}
        for n, fut in enumerate(as_completed(futures), 1):
            out[futures[fut]] = fut.result()
            if progress is not None:
                progress(n, len(conditions))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def plot_charge(results, path_or_file):
    """Write the series against crimp number: time, energy, voltage, temperatures."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True)
    for res in results:
        rows = res['rows']
        n = [r['crimp'] for r in rows]
        label = res['condition']['name']
        axes[0, 0].plot(n, [r['crimp_time_s'] for r in rows], '.-', label=label)
        axes[0, 1].plot(n, [r['energy_cells_j'] for r in rows], '.-', label=label + ', cells')
        axes[0, 1].plot(n, [r['energy_tool_j'] for r in rows], ':', label=label + ', tool')
        axes[1, 0].plot(n, [r['min_terminal_v'] for r in rows], '.-', label=label)
        axes[1, 1].plot(n, [r['winding_c'] for r in rows], '-', label=label + ', winding')
        axes[1, 1].plot(n, [r['oil_c'] for r in rows], '--', label=label + ', oil')
        axes[1, 1].plot(n, [r['cell_max_c'] for r in rows], ':', label=label + ', cell')
        bad = [r for r in rows if not r['completed']]
        for r in bad:
            axes[0, 0].plot(r['crimp'], r['crimp_time_s'], 'x', color='tab:red', ms=9)
    for ax, what in ((axes[0, 0], 'crimp time [s]'), (axes[0, 1], 'energy per crimp [J]'),
                     (axes[1, 0], 'min terminal voltage [V]'),
                     (axes[1, 1], 'temperature [degC]')):
        ax.set_ylabel(what)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    for ax in axes[1]:
        ax.set_xlabel('crimp number (x: the last crimp, not completed, not counted)')
    fig.tight_layout()
    fig.savefig(path_or_file, format='png', dpi=90)
    plt.close(fig)
