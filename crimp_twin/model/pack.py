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
Battery pack: Thevenin cells, five in series, P in parallel, and the pack's electronics.

Each cell is a Thevenin equivalent circuit (the model of PyBaMM's
``pybamm.equivalent_circuit.Thevenin``): open-circuit voltage OCV(SoC, T), a series
resistance R0(SoC, T) and one RC pair R1 / C1, with

    v_cell = OCV(SoC, T) - v1 - R0 i,   dv1/dt = i / C1 - v1 / (R1 C1),
    dSoC/dt = -i / (3600 Q_Ah),          R(T) = R(T_ref) exp(E_a/R (1/T - 1/T_ref)),

the OCV linear in T by its temperature coefficient, tau1 = R1 C1 independent of T (C1
scales inversely with R1).  The cells of one series group share its voltage: a group is a
parallel connection of Thevenin sources e_k = OCV_k - v1_k behind R0_k, so its current
splits as i_k = a_k + b_k I (b_k = G_k / sum G, a_k = G_k (e_k - e_bar), G_k = 1 / R0_k,
e_bar = sum G e / sum G) and the group is the source e_bar behind 1 / sum G.  The pack is
the five groups in series plus the contact, fuse-link, FET and wiring resistance: the EMF
E = sum e_bar behind R = sum 1 / sum G + R_contact.

How the pack is integrated with the rest: the motor sees the terminal voltage E - R I
inside every Rodas4 step (rhs.py: the R I sag is in the right-hand side and its
Jacobian); the integrator also integrates the pack current I and I^2 (states.S.CHARGE,
CHARGE_SQ).  At each electronics sample (1 kHz) ``sample`` moves the slow states, SoC and
v1 of every cell, by the sample's charge: SoC exactly by coulomb counting, v1 by the
exact solution of its linear ODE under the sample's mean current.  Their time constants
(tau1 tens of seconds, SoC hours) are 10^4 samples and more, so holding E and R over one
sample changes the terminal voltage by under 1e-5 of itself (test_pack checks the cell
against PyBaMM).  The energy books of the pack follow from the same charges:
chemical = at the terminals + R0 heat + contact heat + energy into the RC pairs, exactly.

The pack's electronics: an under-voltage cutoff that reads every cell's terminal voltage
under load at each sample and ends the drive when the lowest stays below the cutoff for
the debounce time (electronics.update).  No over-current limit: the maker publishes none
for the pack, and the cells' continuous rating (20-22 A) is no cutoff.
"""

import dataclasses
import math
from typing import Tuple

import numpy as np

from ._jit import kernel
from .params import check_number, check_sections, param_field, ParamError, parse_entry, Validated
from .states import K, MAX_CELLS, MAX_OCV, N_PACK_STATE, P, PS, S

KELVIN = 273.15
SERIES = 5   # every M18 pack: 5 cells in series (18 V nominal, 21 V full)
MAX_PARALLEL = MAX_CELLS // SERIES


# -- compiled kernels -------------------------------------------------------------------

@kernel
def interp(prm, base_x, base_y, n, x):
    """Linear interpolation in the table prm[base_x:base_x+n] -> prm[base_y:...], clamped."""
    if x <= prm[base_x]:
        return prm[base_y]
    for j in range(1, n):
        x1 = prm[base_x + j]
        if x <= x1:
            x0 = prm[base_x + j - 1]
            w = (x - x0) / (x1 - x0)
            return prm[base_y + j - 1] + w * (prm[base_y + j] - prm[base_y + j - 1])
    return prm[base_y + n - 1]


@kernel
def arrhenius(ea_k, t_k, tref_k):
    """Arrhenius factor exp(E_a/R (1/T - 1/T_ref)) of a resistance [1]."""
    return math.exp(ea_k * (1.0 / t_k - 1.0 / tref_k))


@kernel
def cell_ocv(prm, soc):
    """Open-circuit voltage of a cell at SoC and the pack's temperature [V]."""
    b = P.PK
    n = int(prm[b + K.N_TAB])
    ocv = interp(prm, b + K.TAB_SOC, b + K.TAB_OCV, n, soc)
    return ocv + prm[b + K.DOCV_DT] * (prm[b + K.T_CELL] - prm[b + K.T_REF])


@kernel
def cell_r0(prm, cell, soc):
    """Series resistance R0 of cell ``cell`` at SoC and the pack's temperature [ohm]."""
    b = P.PK
    n = int(prm[b + K.N_TAB])
    r0 = interp(prm, b + K.TAB_SOC, b + K.TAB_R0, n, soc)
    return (r0 * prm[b + K.RF + cell]
            * arrhenius(prm[b + K.EA_R0], prm[b + K.T_CELL], prm[b + K.T_REF]))


@kernel
def cell_r1(prm, cell):
    """RC pair resistance R1 of cell ``cell`` at the pack's temperature [ohm]."""
    b = P.PK
    return (prm[b + K.R1] * prm[b + K.RF + cell]
            * arrhenius(prm[b + K.EA_R1], prm[b + K.T_CELL], prm[b + K.T_REF]))


@kernel
def group_source(pst, prm, g, n_par):
    """Series group g as a source: (sum G, e_bar) of its parallel cells [S, V]."""
    sg = 0.0
    sge = 0.0
    for j in range(n_par):
        c = g * n_par + j
        soc = pst[PS.SOC + c]
        gk = 1.0 / cell_r0(prm, c, soc)
        sg += gk
        sge += gk * (cell_ocv(prm, soc) - pst[PS.V1 + c])
    return sg, sge / sg


@kernel
def refresh(pst, prm):
    """Set the pack's EMF and resistance (PS.EMF, PS.R_EFF) from its cells' states."""
    b = P.PK
    n_ser = int(prm[b + K.N_SER])
    n_par = int(prm[b + K.N_PAR])
    emf = 0.0
    res = prm[b + K.R_CONTACT]
    for g in range(n_ser):
        sg, ebar = group_source(pst, prm, g, n_par)
        emf += ebar
        res += 1.0 / sg
    pst[PS.EMF] = emf
    pst[PS.R_EFF] = res


@kernel
def stored_rc(pst, prm):
    """Energy stored in the cells' RC capacitors, sum C1 v1^2 / 2 [J]."""
    b = P.PK
    n = int(prm[b + K.N_SER]) * int(prm[b + K.N_PAR])
    tau = prm[b + K.TAU1]
    e = 0.0
    for c in range(n):
        v1 = pst[PS.V1 + c]
        e += 0.5 * tau / cell_r1(prm, c) * v1 * v1
    return e


@kernel
def sample(pst, x, dt, current_now, prm):
    """
    Move the cells over one sample of length dt by the charge the integrator counted.

    ``x`` is the state at the end of the sample (S.CHARGE and S.CHARGE_SQ since the last
    call are the sample's charge and integral of I^2); ``current_now`` the pack current
    at its end [A], for the cells' terminal voltages (PS.CELL_V, PS.V_MIN).  SoC falls by
    the coulombs of each cell; v1 follows its exact solution under the sample's mean cell
    current; the heat, the chemical energy and the energy into the RC pairs are booked
    with the E and R the right-hand side used over the sample.  Ends with ``refresh``.
    """
    b = P.PK
    n_ser = int(prm[b + K.N_SER])
    n_par = int(prm[b + K.N_PAR])
    tau = prm[b + K.TAU1]
    dq = x[S.CHARGE] - pst[PS.LAST_Q]
    dq2 = x[S.CHARGE_SQ] - pst[PS.LAST_Q2]
    pst[PS.LAST_Q] = x[S.CHARGE]
    pst[PS.LAST_Q2] = x[S.CHARGE_SQ]
    decay = math.exp(-dt / tau)
    vmin = 1e300
    for g in range(n_ser):
        # the group's split, with the states of the start of the sample
        sg = 0.0
        sge = 0.0
        for j in range(n_par):
            c = g * n_par + j
            soc = pst[PS.SOC + c]
            r0 = cell_r0(prm, c, soc)
            ocv = cell_ocv(prm, soc)
            pst[PS.CELL_I + c] = r0          # scratch: R0 and OCV of the sample's start
            pst[PS.CELL_V + c] = ocv
            gk = 1.0 / r0
            sg += gk
            sge += gk * (ocv - pst[PS.V1 + c])
        ebar = sge / sg
        for j in range(n_par):
            c = g * n_par + j
            r0 = pst[PS.CELL_I + c]
            ocv = pst[PS.CELL_V + c]
            v1 = pst[PS.V1 + c]
            gk = 1.0 / r0
            bk = gk / sg
            ak = gk * (ocv - v1 - ebar)
            q = ak * dt + bk * dq                       # cell charge [A s]
            q2 = ak * ak * dt + 2.0 * ak * bk * dq + bk * bk * dq2
            pst[PS.CHEM_J] += ocv * q
            pst[PS.HEAT_R0_J] += r0 * q2
            pst[PS.RC_IN_J] += v1 * q
            # RC pair under the mean current i_m: v1(s) = R1 i_m + (v1_0 - R1 i_m) e^-s/tau
            r1 = cell_r1(prm, c)
            vinf = r1 * q / dt
            d0 = v1 - vinf
            v1n = vinf + d0 * decay
            # heat int v1^2 / R1 ds, exact for that solution
            heat = (vinf * vinf * dt + 2.0 * vinf * d0 * tau * (1.0 - decay)
                    + d0 * d0 * 0.5 * tau * (1.0 - decay * decay)) / r1
            pst[PS.HEAT_RC_J] += heat
            pst[PS.V1 + c] = v1n
            soc = pst[PS.SOC + c] - q / prm[b + K.CAP + c]
            pst[PS.SOC + c] = soc
    pst[PS.HEAT_CONTACT_J] += prm[b + K.R_CONTACT] * dq2
    # the cells' terminal voltages at the end of the sample, under current_now
    for g in range(n_ser):
        sg, ebar = group_source(pst, prm, g, n_par)
        vg = ebar - current_now / sg
        for j in range(n_par):
            c = g * n_par + j
            soc = pst[PS.SOC + c]
            e = cell_ocv(prm, soc) - pst[PS.V1 + c]
            pst[PS.CELL_I + c] = (e - vg) / cell_r0(prm, c, soc)
            pst[PS.CELL_V + c] = vg
            if vg < vmin:
                vmin = vg
    pst[PS.V_MIN] = vmin
    refresh(pst, prm)


@kernel
def drive_profile(pst, prm, t_pts, i_pts, dt, cell, out_v):
    """
    Drive the pack alone by a piecewise-linear current through (t_pts, i_pts) [s, A].

    Each segment is cut into samples of about ``dt`` [s]; each sample's charge and
    integral of I^2 are those of the linear current (what the integrator's quadratures
    give the driver), then ``sample`` moves the cells.  ``out_v[j]`` receives the terminal
    voltage of cell ``cell`` at t_pts[j] [V].  The pack without the tool: the model the
    PyBaMM oracle checks (test_pack_pybamm).
    """
    x = np.zeros(S.CHARGE_SQ + 1)
    pst[PS.LAST_Q] = 0.0
    pst[PS.LAST_Q2] = 0.0
    out_v[0] = pst[PS.CELL_V + cell]
    for j in range(t_pts.shape[0] - 1):
        span = t_pts[j + 1] - t_pts[j]
        m = max(1, int(round(span / dt)))
        h = span / m
        for k in range(m):
            i0 = i_pts[j] + (i_pts[j + 1] - i_pts[j]) * k / m
            i1 = i_pts[j] + (i_pts[j + 1] - i_pts[j]) * (k + 1) / m
            x[S.CHARGE] += 0.5 * (i0 + i1) * h
            x[S.CHARGE_SQ] += (i0 * i0 + i0 * i1 + i1 * i1) * h / 3.0
            sample(pst, x, h, i1, prm)
        out_v[j + 1] = pst[PS.CELL_V + cell]


# -- parameters -------------------------------------------------------------------------

def _numbers(where, value, check):
    return tuple(check_number('%s[%d]' % (where, j), v, check) for j, v in enumerate(value))


@dataclasses.dataclass(frozen=True)
class CellParams(Validated):
    """One cell type: capacity, OCV and R0 tables over SoC, one RC pair, Arrhenius law."""

    capacity_ah: float = param_field('A h', 'pos')
    soc_grid: Tuple[float, ...] = dataclasses.field(metadata={'unit': 'list 1'})
    ocv_v: Tuple[float, ...] = dataclasses.field(metadata={'unit': 'list V'})
    r0_ohm: Tuple[float, ...] = dataclasses.field(metadata={'unit': 'list ohm'})
    r1_ohm: float = param_field('ohm', 'pos')
    tau1_s: float = param_field('s', 'pos')
    reference_temperature_c: float = param_field('degC', 'any')
    temperature_min_c: float = param_field('degC', 'any')
    temperature_max_c: float = param_field('degC', 'any')
    activation_temperature_r0_k: float = param_field('K', 'nonneg')
    activation_temperature_r1_k: float = param_field('K', 'nonneg')
    ocv_temperature_coefficient_v_per_k: float = param_field('V/K', 'any')
    discharge_cutoff_v: float = param_field('V', 'pos')
    section: str = dataclasses.field(default='cell', repr=False, compare=False)

    def _check_relations(self):
        s = self.section
        n = len(self.soc_grid)
        if not 2 <= n <= MAX_OCV:
            raise ParamError('%s.soc_grid: needs 2 to %d points, got %d' % (s, MAX_OCV, n))
        for name in ('ocv_v', 'r0_ohm'):
            if len(getattr(self, name)) != n:
                raise ParamError('%s.%s: needs one value per soc_grid point (%d), got %d'
                                 % (s, name, n, len(getattr(self, name))))
        soc = _numbers('%s.soc_grid' % s, self.soc_grid, 'nonneg')
        if soc[0] != 0.0 or soc[-1] != 1.0 or any(b <= a for a, b in zip(soc, soc[1:])):
            raise ParamError('%s.soc_grid: must increase strictly from 0 to 1, got %r'
                             % (s, list(soc)))
        ocv = _numbers('%s.ocv_v' % s, self.ocv_v, 'pos')
        bad = [j for j in range(1, n) if ocv[j] <= ocv[j - 1]]
        if bad:
            raise ParamError('%s.ocv_v: must increase strictly with SoC (an OCV that is not '
                             'monotone has no SoC for a voltage), not at point %d: %r after '
                             '%r' % (s, bad[0], ocv[bad[0]], ocv[bad[0] - 1]))
        _numbers('%s.r0_ohm' % s, self.r0_ohm, 'pos')
        if not self.temperature_min_c < self.temperature_max_c:
            raise ParamError('%s.temperature_max_c: must be above temperature_min_c (%r), '
                             'got %r' % (s, self.temperature_min_c, self.temperature_max_c))
        if not (self.temperature_min_c <= self.reference_temperature_c
                <= self.temperature_max_c):
            raise ParamError('%s.reference_temperature_c: must be within the temperature '
                             'range, got %r' % (s, self.reference_temperature_c))
        if not self.discharge_cutoff_v < ocv[-1]:
            raise ParamError('%s.discharge_cutoff_v: must be below the full OCV (%r V), '
                             'got %r' % (s, ocv[-1], self.discharge_cutoff_v))

    def check_temperature(self, where, t_c):
        """Refuse a cell temperature outside the range the tables hold for."""
        t_c = check_number(where, t_c, 'any')
        if not self.temperature_min_c <= t_c <= self.temperature_max_c:
            raise ParamError('%s: %r degC is outside the cell data (%s.temperature_min_c '
                             '%r to temperature_max_c %r)'
                             % (where, t_c, self.section, self.temperature_min_c,
                                self.temperature_max_c))
        return t_c

    def ocv_at(self, soc, t_c):
        """Open-circuit voltage at SoC and temperature [V] (the compiled law, in Python)."""
        return (float(np.interp(soc, self.soc_grid, self.ocv_v))
                + self.ocv_temperature_coefficient_v_per_k
                * (t_c - self.reference_temperature_c))

    def arrhenius(self, ea_k, t_c):
        """Arrhenius factor of a resistance at t_c [1]."""
        return math.exp(ea_k * (1.0 / (t_c + KELVIN)
                                - 1.0 / (self.reference_temperature_c + KELVIN)))

    def r0_at(self, soc, t_c):
        """R0 at SoC and temperature [ohm]."""
        return (float(np.interp(soc, self.soc_grid, self.r0_ohm))
                * self.arrhenius(self.activation_temperature_r0_k, t_c))

    def r1_at(self, t_c):
        """R1 at temperature [ohm]."""
        return self.r1_ohm * self.arrhenius(self.activation_temperature_r1_k, t_c)

    def soc_at_ocv(self, volts, t_c):
        """Return the SoC whose OCV is ``volts`` at t_c (the OCV is monotone) [1]."""
        shift = self.ocv_temperature_coefficient_v_per_k * (t_c - self.reference_temperature_c)
        ocv = np.asarray(self.ocv_v) + shift
        if not ocv[0] <= volts <= ocv[-1]:
            raise ParamError('%s: %r V is outside the OCV table (%.3f to %.3f V)'
                             % (self.section, volts, ocv[0], ocv[-1]))
        return float(np.interp(volts, ocv, self.soc_grid))


@dataclasses.dataclass(frozen=True)
class PackParams(Validated):
    """An M18 pack: 5 cells in series, P in parallel, contacts, its electronics."""

    series: float = param_field('1', 'pos')
    parallel: float = param_field('1', 'pos')
    contact_resistance_ohm: float = param_field('ohm', 'nonneg')
    drive_draw_a: float = param_field('A', 'nonneg')
    cutoff_cell_voltage_v: float = param_field('V', 'pos')
    cutoff_debounce_s: float = param_field('s', 'pos')
    capacity_factor: Tuple[float, ...] = dataclasses.field(
                                                           metadata={'unit': 'list 1'})
    resistance_factor: Tuple[float, ...] = dataclasses.field(
                                                             metadata={'unit': 'list 1'})
    section: str = dataclasses.field(default='pack', repr=False, compare=False)

    def _check_relations(self):
        s = self.section
        if self.series != SERIES:
            raise ParamError('%s.series: an M18 pack has %d cells in series (18 V nominal), '
                             'got %r' % (s, SERIES, self.series))
        if self.parallel != int(self.parallel) or not 1 <= self.parallel <= MAX_PARALLEL:
            raise ParamError('%s.parallel: must be a whole number of cells from 1 to %d, '
                             'got %r' % (s, MAX_PARALLEL, self.parallel))
        object.__setattr__(self, 'series', int(self.series))
        object.__setattr__(self, 'parallel', int(self.parallel))
        for name in ('capacity_factor', 'resistance_factor'):
            values = getattr(self, name)
            if len(values) != self.n_cells:
                raise ParamError('%s.%s: needs one value per cell (%d, series-major), got %d'
                                 % (s, name, self.n_cells, len(values)))
            _numbers('%s.%s' % (s, name), values, 'pos')

    @property
    def n_cells(self):
        return int(self.series) * int(self.parallel)


@dataclasses.dataclass(frozen=True)
class PackState:
    """Where a pack starts: each cell's state of charge and the cells' temperature."""

    soc: Tuple[float, ...]
    temperature_c: float


@dataclasses.dataclass(frozen=True)
class Pack:
    """
    A battery pack: its cell type, its build and electronics, its state.

    ``paper_state`` is the pack state read for the paper's measurement (the calibration's
    18 V): with the pack in the loop the motor's own resistance is
    ``motor.resistance_ohm`` less the pack's at that state (``lumped_share_ohm``), the
    share of the lumped fit that the pack now models itself.
    """

    name: str
    cell: CellParams
    pack: PackParams
    state: PackState
    paper_state: PackState

    SECTIONS = ('pack_name', 'cell', 'pack', 'state', 'paper_state')

    @classmethod
    def from_mapping(cls, mapping):
        """Build from a whole pack document (already parsed from YAML); refuse bad input."""
        check_sections(mapping, 'pack file', cls.SECTIONS)
        if not isinstance(mapping['pack_name'], str) or not mapping['pack_name'].strip():
            raise ParamError('pack_name: expected the name of the pack')
        cell = CellParams.from_mapping(mapping['cell'], 'cell')
        pk = PackParams.from_mapping(mapping['pack'], 'pack')
        state = parse_state(mapping['state'], 'state', cell, pk)
        paper = parse_state(mapping['paper_state'], 'paper_state', cell, pk)
        obj = cls(name=mapping['pack_name'], cell=cell, pack=pk, state=state,
                  paper_state=paper)
        if not pk.cutoff_cell_voltage_v < cell.ocv_v[-1]:
            raise ParamError('pack.cutoff_cell_voltage_v: must be below the full OCV '
                             '(%r V), got %r' % (cell.ocv_v[-1], pk.cutoff_cell_voltage_v))
        return obj

    def with_state(self, *, soc=None, temperature_c=None):
        """Return a copy in another state (SoC scalar or per cell); validated."""
        doc = {'soc': {'value': list(self.state.soc) if soc is None else soc,
                       'unit': '1', 'provenance': 'assumed: set'},
               'temperature_c': {'value': (self.state.temperature_c if temperature_c is None
                                           else temperature_c),
                                 'unit': 'degC', 'provenance': 'assumed: set'}}
        return dataclasses.replace(self, state=parse_state(doc, 'state', self.cell,
                                                           self.pack))

    def resistance_ohm(self, state=None):
        """Pack resistance (cells' R0 and contacts) in ``state`` (default: its own) [ohm]."""
        st = self.state if state is None else state
        p = self.pack.parallel
        total = self.pack.contact_resistance_ohm
        for g in range(self.pack.series):
            cond = sum(1.0 / (self.cell.r0_at(st.soc[g * p + j], st.temperature_c)
                              * self.pack.resistance_factor[g * p + j]) for j in range(p))
            total += 1.0 / cond
        return total

    def lumped_share_ohm(self):
        """Return the share of ``motor.resistance_ohm`` that is the pack (at paper_state)."""
        return self.resistance_ohm(self.paper_state)

    def open_circuit_v(self, state=None):
        """Pack open-circuit voltage in ``state`` (RC pairs at rest) [V]."""
        st = self.state if state is None else state
        p = self.pack.parallel
        return sum(np.mean([self.cell.ocv_at(st.soc[g * p + j], st.temperature_c)
                            for j in range(p)]) for g in range(self.pack.series))

    def capacity_ah(self):
        """Capacity of the pack, the smallest group's [A h]."""
        p = self.pack.parallel
        return min(sum(self.cell.capacity_ah * self.pack.capacity_factor[g * p + j]
                       for j in range(p)) for g in range(self.pack.series))

    def pack_into(self, prm):
        """Write the pack block and the pack's switches into packed parameters ``prm``."""
        c, pk, st = self.cell, self.pack, self.state
        b = P.PK
        prm[b:b + K.RF + MAX_CELLS] = 0.0
        prm[b + K.N_SER] = pk.series
        prm[b + K.N_PAR] = pk.parallel
        prm[b + K.R_CONTACT] = pk.contact_resistance_ohm
        prm[b + K.T_CELL] = st.temperature_c + KELVIN
        prm[b + K.T_REF] = c.reference_temperature_c + KELVIN
        prm[b + K.EA_R0] = c.activation_temperature_r0_k
        prm[b + K.EA_R1] = c.activation_temperature_r1_k
        prm[b + K.R1] = c.r1_ohm
        prm[b + K.TAU1] = c.tau1_s
        prm[b + K.DOCV_DT] = c.ocv_temperature_coefficient_v_per_k
        n = len(c.soc_grid)
        prm[b + K.N_TAB] = n
        prm[b + K.TAB_SOC:b + K.TAB_SOC + n] = c.soc_grid
        prm[b + K.TAB_OCV:b + K.TAB_OCV + n] = c.ocv_v
        prm[b + K.TAB_R0:b + K.TAB_R0 + n] = c.r0_ohm
        for j in range(pk.n_cells):
            prm[b + K.CAP + j] = 3600.0 * c.capacity_ah * pk.capacity_factor[j]
            prm[b + K.RF + j] = pk.resistance_factor[j]
        prm[P.PHYS_I] = 1.0
        prm[P.PACK_ON] = 1.0
        prm[P.I_DRIVE] = pk.drive_draw_a
        prm[P.UV_CUT] = pk.cutoff_cell_voltage_v
        prm[P.UV_DEBOUNCE] = pk.cutoff_debounce_s
        share = self.lumped_share_ohm()
        if not prm[P.R_F] - share > 0.0:
            raise ParamError('pack: the resistance of the pack at its paper_state (%.4g ohm) '
                             'leaves no motor resistance of motor.resistance_ohm (%.4g ohm)'
                             % (share, prm[P.R_F]))
        prm[P.R_F] -= share

    def initial_state(self, prm):
        """Pack state at rest (RC pairs relaxed), EMF and resistance set; from ``prm``."""
        pst = np.zeros(N_PACK_STATE)
        for j, soc in enumerate(self.state.soc):
            pst[PS.SOC + j] = soc
        refresh(pst, prm)
        for j in range(self.pack.n_cells):
            pst[PS.CELL_V + j] = cell_ocv(prm, pst[PS.SOC + j])
        pst[PS.V_MIN] = min(pst[PS.CELL_V:PS.CELL_V + self.pack.n_cells])
        pst[PS.STORED0_J] = stored_rc(pst, prm)
        return pst


def parse_state(mapping, where, cell, pk):
    """Return a PackState from ``{soc, temperature_c}``, SoC in [0, 1], T in the data."""
    if not isinstance(mapping, dict):
        raise ParamError('%s: expected a mapping with soc and temperature_c' % where)
    extra = sorted(set(mapping) - {'soc', 'temperature_c'})
    if extra:
        raise ParamError('%s.%s: unknown key (valid keys: soc, temperature_c)'
                         % (where, extra[0]))
    for key in ('soc', 'temperature_c'):
        if key not in mapping:
            raise ParamError('%s.%s: missing key' % (where, key))
    entry = mapping['soc']
    # one SoC for every cell, or a list of one per cell (series-major)
    many = isinstance(entry, dict) and isinstance(entry.get('value'), list)
    if many and entry.get('unit') == '1':
        entry = dict(entry, unit='list 1')
    soc = parse_entry(entry, '%s.soc' % where, 'list 1' if many else '1')
    if not many:
        soc = (soc,) * pk.n_cells
    if len(soc) != pk.n_cells:
        raise ParamError('%s.soc: needs one value per cell (%d) or one for all, got %d'
                         % (where, pk.n_cells, len(soc)))
    for j, v in enumerate(soc):
        v = check_number('%s.soc[%d]' % (where, j), v, 'any')
        if not 0.0 <= v <= 1.0:
            raise ParamError('%s.soc: must be in [0, 1], got %r' % (where, v))
    t_c = parse_entry(mapping['temperature_c'], '%s.temperature_c' % where, 'degC')
    t_c = cell.check_temperature('%s.temperature_c' % where, t_c)
    return PackState(soc=tuple(float(v) for v in soc), temperature_c=t_c)
