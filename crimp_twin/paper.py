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
Every quantitative result the paper publishes, and the twin's value of each.

One table for calibration (``role`` 'fitted': the tool as it is) and validation
(``role`` 'predicted': the other Table 2 designs, never calibration inputs).  Sources are
the paper's sections; derived values say from which printed numbers.  ``measure`` runs
the twin (the as-is crimp, the rigs, the recommended design and the Table 2 sweep) and
``rows`` compares.  ROS-free; the ``paper`` command and scripts/make_docs.py are shells.
"""

import dataclasses
import math
from typing import Optional

from .config import apply_overrides
from .model import rigs
from .model.crimp import run_crimp
from .model.params import ToolParams

CONNECTOR = '750mcm_cu_splice'
AS_IS = {'gear.ratio': 10.587, 'gear.efficiency': 0.96, 'pump.piston_diameter_m': 6.693e-3}
RECOMMENDED = {'gear.ratio': 25.0, 'gear.efficiency': 0.90, 'pump.piston_diameter_m': 10.287e-3}
SIMULATION_8 = {'gear.ratio': 20.0, 'gear.efficiency': 0.92, 'pump.piston_diameter_m': 9.195e-3}


@dataclasses.dataclass(frozen=True)
class Published:
    """One published number: ``kind`` 'value' (within tolerance) or 'max' (at most)."""

    key: str
    quantity: str
    unit: str
    paper: float
    role: str
    tolerance_pct: Optional[float]
    source: str
    kind: str = 'value'


PUBLISHED = (
    Published('as_is_energy_j', 'as-is energy per crimp (750 MCM Cu splice)', 'J', 2625.0,
              'fitted', 5.0, 'Conclusion'),
    Published('as_is_crimp_time_s', 'as-is crimp time', 's', 11.4, 'fitted', 5.0,
              'Conclusion'),
    Published('as_is_ram_force_kn', 'as-is ram force at cutoff', 'kN', 110.0, 'fitted', 5.0,
              'Tool description (rated force)'),
    Published('as_is_ram_travel_mm', 'as-is ram travel in the crimp', 'mm', 36.0, 'fitted',
              5.0, 'derived: Table 1, 1.717 mm = 4.77 % of full scale'),
    Published('as_is_mean_motor_torque_nm', 'as-is mean motor torque', 'N m', 0.09, 'fitted',
              10.0, 'Fig. 18 text'),
    Published('as_is_crimps_per_charge', 'as-is crimps per M18 CP2.0 charge', '1', 49.0,
              'fitted', 5.0, 'Conclusion'),
    Published('closed_140_cam_torque_pp_nm', 'closed volume, 140 bar: cam torque '
              'oscillation (peak to peak)', 'N m', 2.4, 'fitted', 10.0,
              'Pump validation (Fig. 9)'),
    Published('closed_420_cam_torque_pp_nm', 'closed volume, 420 bar: cam torque '
              'oscillation (peak to peak)', 'N m', 6.4, 'fitted', 10.0,
              'Pump validation (Fig. 9)'),
    Published('closed_ripple_ratio', 'closed volume: pressure ripple at 420 bar over 140 bar',
              '1', 1.5, 'fitted', 10.0,
              'derived: Pump validation, "magnitude of 1.2 bar" and "1.8 bar" (garbled text; '
              'the ratio holds in either reading)'),
    Published('cylinder_transition_s', 'cylinder extension (no load): low-to-high pressure '
              'transition', 's', 4.0, 'fitted', 10.0, 'Cylinder validation (Fig. 11)'),
    Published('cylinder_no_load_pressure_bar', 'cylinder extension: no-load pressure', 'bar',
              7.0, 'fitted', None, 'Cylinder validation: under 1 % of the 700 bar sensor',
              kind='max'),
    Published('recommended_energy_j', 'recommended design (ratio 25, eta 0.90, 10.287 mm): '
              'energy per crimp', 'J', 1850.0, 'predicted', 10.0, 'Conclusion, Table 2'),
    Published('recommended_crimp_time_s', 'recommended design: crimp time', 's', 10.4,
              'predicted', 10.0, 'Conclusion'),
    Published('recommended_crimps_per_charge', 'recommended design: crimps per charge', '1',
              70.0, 'predicted', 10.0, 'Conclusion'),
    Published('recommended_energy_saving_pct', 'recommended design: energy saving', '%',
              29.5, 'predicted', 10.0, 'Conclusion (2625 J to 1850 J)'),
    Published('sim8_mean_motor_torque_nm', 'simulation 8 (ratio 20): mean motor torque', 'N m',
              0.05, 'predicted', 10.0, 'Fig. 18 text'),
    Published('table2_energy_falls', 'Table 2: energy falls as gear ratio and piston grow '
              '(1 = yes)', '1', 1.0, 'predicted', 0.0, 'Figs. 16-17 text'),
    Published('table2_time_falls', 'Table 2: crimp time falls as gear ratio and piston grow '
              '(1 = yes)', '1', 1.0, 'predicted', 0.0, 'Figs. 16-17 text'),
)

FITTED_KEYS = tuple(p.key for p in PUBLISHED if p.role == 'fitted')


def _tool(doc, overrides=()):
    return ToolParams.from_mapping(apply_overrides(doc, list(overrides)) if overrides else doc)


def measure_as_is(doc):
    """Return the twin's value of every 'fitted' quantity (the tool as it is)."""
    tool = _tool(doc)
    a, _ = run_crimp(tool, CONNECTOR)
    cyl = rigs.cylinder(tool).summary
    c140 = rigs.pump_closed(tool, 140e5).summary
    c420 = rigs.pump_closed(tool, 420e5).summary
    return {
        'as_is_energy_j': a.energy_j, 'as_is_crimp_time_s': a.crimp_time_s,
        'as_is_ram_force_kn': a.ram_force_at_cutoff_n / 1e3,
        'as_is_ram_travel_mm': a.ram_travel_m * 1e3,
        'as_is_mean_motor_torque_nm': a.mean_motor_torque_nm,
        'as_is_crimps_per_charge': a.crimps_per_charge,
        'closed_140_cam_torque_pp_nm': c140['cam_torque_pp_nm'],
        'closed_420_cam_torque_pp_nm': c420['cam_torque_pp_nm'],
        'closed_ripple_ratio': c420['pressure_ripple_bar'] / c140['pressure_ripple_bar'],
        'cylinder_transition_s': cyl['transition_time_s'],
        'cylinder_no_load_pressure_bar': cyl['free_travel_pressure_bar'],
        'as_is_completed': float(a.completed), 'cylinder_completed': float(cyl['completed']),
    }


def measure(doc, *, reading='paper', jobs=1):
    """Return the twin's value of every published quantity; predictions by ``reading``."""
    from .sweep import design_overrides, monotonic_decrease, reading_slip, run_sweep, table2
    out = measure_as_is(doc)
    rec, _ = run_crimp(_tool(doc, design_overrides(doc, RECOMMENDED, reading)), CONNECTOR,
                       slip=reading_slip(doc, reading))
    connector, designs, _ = table2(doc=doc, reading=reading)
    rows = run_sweep(doc, connector, designs, jobs=jobs)
    # the paper's trend: simulation 2 onwards (simulation 1, ratio 0.5, is outside it)
    trend = [r for r in rows if r['name'] != 'simulation 1']
    sim8 = [r for r in rows if r['name'] == 'simulation 8'][0]
    out.update({
        'recommended_energy_j': rec.energy_j, 'recommended_crimp_time_s': rec.crimp_time_s,
        'recommended_crimps_per_charge': rec.crimps_per_charge,
        'recommended_energy_saving_pct': (1.0 - rec.energy_j / out['as_is_energy_j']) * 100,
        'sim8_mean_motor_torque_nm': sim8.get('mean_motor_torque_nm', math.nan),
        'table2_energy_falls': float(monotonic_decrease(trend, 'energy_j')),
        'table2_time_falls': float(monotonic_decrease(trend, 'crimp_time_s')),
        'table2_rows': rows,
    })
    return out


def residual(pub, twin):
    """(twin - paper) in units of the tolerance; 0 inside a 'max' bound."""
    if pub.kind == 'max':
        return max(0.0, twin - pub.paper) / pub.paper
    return (twin - pub.paper) / (pub.tolerance_pct / 100.0 * abs(pub.paper))


def within(pub, twin):
    if not math.isfinite(twin):
        return False
    if pub.kind == 'max':
        return twin <= pub.paper
    return abs(twin - pub.paper) <= pub.tolerance_pct / 100.0 * abs(pub.paper) + 1e-12


def rows(measured):
    """One dict per published quantity: the paper, the twin and whether it is within."""
    out = []
    for pub in PUBLISHED:
        if pub.key not in measured:
            continue
        twin = float(measured[pub.key])
        diff = (twin - pub.paper) / pub.paper * 100.0 if pub.paper else math.nan
        out.append({'key': pub.key, 'quantity': pub.quantity, 'unit': pub.unit,
                    'paper': pub.paper, 'twin': twin, 'difference_pct': diff,
                    'role': pub.role, 'tolerance_pct': pub.tolerance_pct,
                    'kind': pub.kind, 'within': within(pub, twin), 'source': pub.source})
    return out


# The residuals of the paper calibration: every 'fitted' number but the crimps per charge,
# which is the pack energy over the energy per crimp (no information of its own).
CALIBRATION_KEYS = tuple(k for k in FITTED_KEYS if k != 'as_is_crimps_per_charge')


def calibration_residuals(doc):
    """Residuals (in tolerances) of the 'fitted' numbers for ``doc``, and the figures."""
    measured = measure_as_is(doc)
    by_key = {p.key: p for p in PUBLISHED}
    r = [residual(by_key[k], measured[k]) for k in CALIBRATION_KEYS]
    return r, measured
