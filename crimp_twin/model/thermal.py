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
Thermal states of the tool and its pack: winding, housing, oil and every cell.

The network (every node a lumped heat capacity C, every path a conductance G):

    C_w dT_w/dt = q_w - G_wh (T_w - T_h)                      winding
    C_h dT_h/dt = q_h + G_wh (T_w - T_h) - G_ha (T_h - T_a)   motor housing and gear train
    C_o dT_o/dt = q_o - G_oa (T_o - T_a)                      oil (and the steel it wets)
    C_c dT_k/dt = q_k - G_ca (T_k - T_a)                      each cell k

is linear with constant coefficients, so over an interval of constant heat inputs q it
has the exact solution T(t) = T_inf + exp(A t) (T_0 - T_inf), T_inf the steady state of
those inputs (``Network.advance``): a rest of any length costs one matrix exponential.

What the temperatures change in the tool (``adjusted``): the motor's own resistance
follows copper's coefficient from the winding's calibration temperature; the oil's
kinematic viscosity follows the Walther equation (ASTM D341),
log10 log10(nu + 0.7) = A - B log10(T), fitted to the grade's table, and the pump's
laminar leakage conductance (c^3 / (12 mu L)) goes with 1 / mu while the piston's viscous
shear damping (mu L / h) goes with mu, both from the oil's calibration temperature.  The
cells' resistances follow their own Arrhenius law (pack.py) at the cells' temperature.

Why the thermal states move per crimp, outside the stiff hydraulic integration: their
time constants are C / G, from C_w / G_wh (about half a minute) to the oil's and the
cells' (ten minutes and more), against a crimp of about 10 s, during which the winding
warms by about 1 K and the oil by well under 1 K.  The crimp is therefore run at the
temperatures of its start, held constant; the crimp's heat then moves the network as
constant powers over the crimp's duration.  docs/charge.md gives the error of that
hold, measured by running a crimp at its start's and at its end's temperatures.
"""

import dataclasses
import math
from typing import Tuple

import numpy as np

from .params import check_number, check_sections, param_field, ParamError, Validated

KELVIN = 273.15
WALTHER_SHIFT_CST = 0.7   # ASTM D341: log log (nu + 0.7), nu in mm^2/s (cSt)


@dataclasses.dataclass(frozen=True)
class MotorThermal(Validated):
    """Winding and housing: two nodes, the winding's resistance by copper's coefficient."""

    winding_heat_capacity_j_per_k: float = param_field('J/K', 'pos')
    housing_heat_capacity_j_per_k: float = param_field('J/K', 'pos')
    winding_to_housing_w_per_k: float = param_field('W/K', 'pos')
    housing_to_ambient_w_per_k: float = param_field('W/K', 'pos')
    resistance_coefficient_per_k: float = param_field('1/K', 'nonneg')
    calibration_temperature_c: float = param_field('degC', 'any')
    section: str = dataclasses.field(default='motor', repr=False, compare=False)


@dataclasses.dataclass(frozen=True)
class OilThermal(Validated):
    """The oil as one node; its viscosity by Walther's equation over the grade's table."""

    heat_capacity_j_per_k: float = param_field('J/K', 'pos')
    to_ambient_w_per_k: float = param_field('W/K', 'pos')
    density_kg_per_m3: float = param_field('kg/m^3', 'pos')
    table_temperature_c: Tuple[float, ...] = dataclasses.field(metadata={'unit': 'list degC'})
    table_viscosity_cst: Tuple[float, ...] = dataclasses.field(metadata={'unit': 'list cSt'})
    temperature_min_c: float = param_field('degC', 'any')
    temperature_max_c: float = param_field('degC', 'any')
    calibration_temperature_c: float = param_field('degC', 'any')
    section: str = dataclasses.field(default='oil', repr=False, compare=False)
    # (A, B) of log10 log10(nu + 0.7) = A - B log10(T_K), fitted to the table at load
    walther: Tuple[float, float] = dataclasses.field(default=(0.0, 0.0), init=False,
                                                     repr=False, compare=False)

    def _check_relations(self):
        s = self.section
        t = [check_number('%s.table_temperature_c[%d]' % (s, j), v, 'any')
             for j, v in enumerate(self.table_temperature_c)]
        nu = [check_number('%s.table_viscosity_cst[%d]' % (s, j), v, 'pos')
              for j, v in enumerate(self.table_viscosity_cst)]
        if len(t) < 2 or len(t) != len(nu):
            raise ParamError('%s.table_viscosity_cst: needs one value per table temperature '
                             '(at least two), got %d for %d' % (s, len(nu), len(t)))
        if any(b <= a for a, b in zip(t, t[1:])):
            raise ParamError('%s.table_temperature_c: must increase strictly, got %r'
                             % (s, t))
        if any(b >= a for a, b in zip(nu, nu[1:])):
            raise ParamError('%s.table_viscosity_cst: must fall strictly as the oil warms, '
                             'got %r' % (s, nu))
        if not self.temperature_min_c < self.temperature_max_c:
            raise ParamError('%s.temperature_max_c: must be above temperature_min_c' % s)
        if not self.temperature_min_c <= self.calibration_temperature_c <= \
                self.temperature_max_c:
            raise ParamError("%s.calibration_temperature_c: must lie within the oil's "
                             'range %r to %r degC' % (s, self.temperature_min_c,
                                                      self.temperature_max_c))
        object.__setattr__(self, 'walther', walther_fit(t, nu))

    def check_temperature(self, where, t_c):
        """Refuse an oil temperature outside the range the viscosity law is held for."""
        t_c = check_number(where, t_c, 'any')
        if not self.temperature_min_c <= t_c <= self.temperature_max_c:
            raise ParamError('%s: %r degC is outside the oil data (oil.temperature_min_c %r '
                             'to temperature_max_c %r)'
                             % (where, t_c, self.temperature_min_c, self.temperature_max_c))
        return t_c

    def viscosity_cst(self, t_c):
        """Kinematic viscosity at t_c [mm^2/s] (Walther / ASTM D341)."""
        a, b = self.walther
        return 10.0 ** (10.0 ** (a - b * math.log10(t_c + KELVIN))) - WALTHER_SHIFT_CST

    def viscosity_pa_s(self, t_c):
        """Dynamic viscosity at t_c [Pa s] (the density held at its value)."""
        return self.viscosity_cst(t_c) * 1e-6 * self.density_kg_per_m3

    def viscosity_ratio(self, t_c):
        """mu(t_c) / mu(calibration temperature) [1]."""
        return self.viscosity_cst(t_c) / self.viscosity_cst(self.calibration_temperature_c)


@dataclasses.dataclass(frozen=True)
class CellThermal(Validated):
    """Each cell one node, heated by its own losses, cooled through the pack to ambient."""

    heat_capacity_j_per_k: float = param_field('J/K', 'pos')
    to_ambient_w_per_k: float = param_field('W/K', 'pos')
    section: str = dataclasses.field(default='cell', repr=False, compare=False)


@dataclasses.dataclass(frozen=True)
class ThermalParams:
    """The whole thermal model: motor, oil, cells."""

    motor: MotorThermal
    oil: OilThermal
    cell: CellThermal

    SECTIONS = ('motor', 'oil', 'cell')

    @classmethod
    def from_mapping(cls, mapping):
        """Build from a thermal document (parsed YAML); refuse anything else."""
        check_sections(mapping, 'thermal file', cls.SECTIONS)
        return cls(motor=MotorThermal.from_mapping(mapping['motor'], 'motor'),
                   oil=OilThermal.from_mapping(mapping['oil'], 'oil'),
                   cell=CellThermal.from_mapping(mapping['cell'], 'cell'))


def walther_fit(t_c, nu_cst):
    """Least-squares (A, B) of Walther's equation through the points (t_c, nu) [1, 1]."""
    t = np.asarray(t_c, dtype=float) + KELVIN
    y = np.log10(np.log10(np.asarray(nu_cst, dtype=float) + WALTHER_SHIFT_CST))
    m = np.vstack([np.ones_like(t), -np.log10(t)]).T
    (a, b), *_ = np.linalg.lstsq(m, y, rcond=None)
    return float(a), float(b)


# -- the tool at a temperature ----------------------------------------------------------

def adjusted(tool, thermal: ThermalParams, winding_c, oil_c, pack_share_ohm=0.0,
             own_ohm=None):
    """
    Return ``tool`` with its winding at ``winding_c`` and its oil at ``oil_c`` [degC].

    ``motor.resistance_ohm`` is a lumped fit: the motor's own resistance plus, where a
    pack is in the loop, the pack's share ``pack_share_ohm`` (pack.Pack.lumped_share_ohm),
    which the pack replaces by its own.  Copper's coefficient applies to the motor's own
    part alone: R = share + (R_fit - share) (1 + alpha (T_w - T_cal)).  The leakage
    conductance scales with mu_cal / mu, the piston's viscous damping with mu / mu_cal.
    ``own_ohm`` sets the motor's own resistance at the calibration temperature (default
    R_fit - share): an aged pack has a larger share than the pack of the fit, and the
    motor's own resistance must not shrink for it.
    """
    m, o = thermal.motor, thermal.oil
    o.check_temperature('oil temperature', oil_c)
    r_fit = tool.motor.resistance_ohm
    own = r_fit - pack_share_ohm if own_ohm is None else own_ohm
    factor = 1.0 + m.resistance_coefficient_per_k * (winding_c - m.calibration_temperature_c)
    if not factor > 0.0:
        raise ParamError('winding temperature: %r degC makes the winding resistance '
                         'non-positive' % (winding_c,))
    ratio = o.viscosity_ratio(oil_c)
    pu = tool.pump
    motor = dataclasses.replace(tool.motor, resistance_ohm=pack_share_ohm + own * factor)
    pump = dataclasses.replace(
        pu, leakage_conductance_per_circumference_m2_per_pa_s=(
            pu.leakage_conductance_per_circumference_m2_per_pa_s / ratio),
        piston_damping_per_circumference_n_s_per_m2=(
            pu.piston_damping_per_circumference_n_s_per_m2 * ratio))
    return dataclasses.replace(tool, motor=motor, pump=pump)


# -- the network --------------------------------------------------------------------------

W, H, OIL, CELL0 = 0, 1, 2, 3   # node indices: winding, housing, oil, first cell


class Network:
    """The linear network of ``ThermalParams`` with ``n_cells`` cells, advanced exactly."""

    def __init__(self, thermal: ThermalParams, n_cells):
        m, o, c = thermal.motor, thermal.oil, thermal.cell
        n = CELL0 + int(n_cells)
        self.n = n
        self.n_cells = int(n_cells)
        cap = np.empty(n)
        g = np.zeros((n, n))   # conductance matrix, ambient excluded
        g_amb = np.zeros(n)    # conductance of each node to ambient
        cap[W], cap[H], cap[OIL] = (m.winding_heat_capacity_j_per_k,
                                    m.housing_heat_capacity_j_per_k, o.heat_capacity_j_per_k)
        cap[CELL0:] = c.heat_capacity_j_per_k
        g[W, H] = g[H, W] = m.winding_to_housing_w_per_k
        g_amb[H] = m.housing_to_ambient_w_per_k
        g_amb[OIL] = o.to_ambient_w_per_k
        g_amb[CELL0:] = c.to_ambient_w_per_k
        lap = np.diag(g.sum(axis=1) + g_amb) - g
        self.cap = cap
        self.g_amb = g_amb
        self.a = -lap / cap[:, None]     # dT/dt = A T + (g_amb T_a + q) / C
        self._lap = lap
        # A = -C^-1 L with L symmetric: C^-1/2 L C^-1/2 = U diag(lam) U^T, so
        # exp(A t) = C^-1/2 U diag(exp(-lam t)) U^T C^1/2, one decomposition for every t
        r = 1.0 / np.sqrt(cap)
        lam, u = np.linalg.eigh(r[:, None] * lap * r[None, :])
        self._lam = lam
        self._left = r[:, None] * u
        self._right = u.T * np.sqrt(cap)[None, :]

    def steady(self, ambient_c, heat_w):
        """Steady temperatures under constant heat inputs ``heat_w`` (per node) [degC]."""
        return np.linalg.solve(self._lap, self.g_amb * ambient_c + np.asarray(heat_w))

    def propagator(self, dt):
        """exp(A dt), by the decomposition of the symmetric form of A."""
        return (self._left * np.exp(-self._lam * dt)[None, :]) @ self._right

    def advance(self, temps, dt, ambient_c, heat_w=None):
        """Return the temperatures after ``dt`` [s] of constant heat inputs [W], exactly."""
        temps = np.asarray(temps, dtype=float)
        if dt <= 0.0:
            return temps.copy()
        q = np.zeros(self.n) if heat_w is None else np.asarray(heat_w, dtype=float)
        t_inf = self.steady(ambient_c, q)
        return t_inf + self.propagator(dt) @ (temps - t_inf)

    def time_constants_s(self):
        """Return the time constants, -1 / eigenvalues of A, ascending [s]."""
        return np.sort(1.0 / self._lam)


def cell_heat_shares(r0_per_cell, parallel):
    """
    Return each cell's share of the pack's heat (series-major cells, ``parallel`` a group).

    In a group the cells share the voltage, so cell k carries G_k / sum G of the group's
    current and dissipates R0_k (G_k / sum G)^2 I^2; every group carries I.  The shares
    of the R0 heat; the RC pairs and the pack's links are split in the same proportion.
    """
    r0 = np.asarray(r0_per_cell, dtype=float)
    w = np.empty_like(r0)
    for lo in range(0, r0.size, parallel):
        g = 1.0 / r0[lo:lo + parallel]
        w[lo:lo + parallel] = r0[lo:lo + parallel] * (g / g.sum()) ** 2
    return w / w.sum()


__all__ = ['CellThermal', 'MotorThermal', 'Network', 'OilThermal', 'ThermalParams',
           'adjusted', 'cell_heat_shares', 'walther_fit']
