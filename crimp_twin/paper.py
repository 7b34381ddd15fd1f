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

from .config import apply_overrides, bounded_parameters, DEFAULT_CONNECTOR as CONNECTOR
from .model import fluid, rigs
from .model.crimp import run_crimp
from .model.params import pack, ToolParams
from .model.states import P
from .sweep import (check_reading, design_overrides, monotonic_decrease, nonphysical, reading_slip,
                    READINGS, run_sweep, table2)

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


def measure_as_is(doc, battery=None):
    """
    Return the twin's value of every 'fitted' quantity (the tool as it is).

    ``battery`` (pack.Pack): the crimp and the rigs draw from that pack in the loop (its
    own state) with the physical current, instead of the ideal source with Eq. 5.  The
    paper's energy per crimp is then the energy the cells give up (the 18 V read as the
    pack's EMF, as its 129.6 kJ = 18 V x 2.0 Ah per charge), and crimps per charge the
    pack's capacity over the crimp's charge.
    """
    tool = _tool(doc)
    a, _ = run_crimp(tool, CONNECTOR, battery=battery)
    cyl = rigs.cylinder(tool, battery=battery).summary
    c140 = rigs.pump_closed(tool, 140e5, battery=battery).summary
    c420 = rigs.pump_closed(tool, 420e5, battery=battery).summary
    energy = a.energy_j if battery is None else a.pack['chemical_j']
    return {
        'as_is_energy_j': energy, 'as_is_crimp_time_s': a.crimp_time_s,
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
        # what the verdicts of the misses compute with (``verdicts``)
        'context': {
            'as_is_mean_motor_speed_rad_s': a.mean_motor_speed_rad_s,
            'as_is_energy_budget': a.energy_budget,
            'closed_140_mean_pressure_bar': c140['mean_pressure_bar'],
            'closed_420_mean_pressure_bar': c420['mean_pressure_bar'],
            'closed_140_ripple_bar': c140['pressure_ripple_bar'],
            'closed_420_ripple_bar': c420['pressure_ripple_bar'],
            'cylinder_flow_m3_s': cyl['free_speed_flow_m_s'] * tool.cylinder.ram_area_m2,
            'cylinder_travel_m': cyl['ram_travel_m'],
            'ram_area_m2': tool.cylinder.ram_area_m2,
            'eccentric_m': tool.pump.eccentric_m,
            'piston_area_m2': tool.pump.piston_area_m2,
            'gear_ratio': tool.gear.ratio,
            'no_load_motor_speed_rad_s': tool.battery.nominal_voltage_v
            / tool.motor.back_emf_v_s_per_rad,
            'pack_energy_j': tool.battery.pack_energy_j,
            'air_fraction': tool.fluid.air_fraction,
            'air_fraction_bounds': _bounds(doc, 'fluid.air_fraction'),
            'beta_ratio': _beta_ratio(tool, c140['mean_pressure_bar'] * 1e5,
                                      c420['mean_pressure_bar'] * 1e5),
            'air_fraction_for_ripple_ratio': _air_for_beta_ratio(
                tool, c140['mean_pressure_bar'] * 1e5, c420['mean_pressure_bar'] * 1e5,
                _published('closed_ripple_ratio').paper),
        },
    }


def _published(key):
    return [p for p in PUBLISHED if p.key == key][0]


def _bounds(doc, key):
    found = bounded_parameters(doc).get(key)
    return [found[1], found[2]] if found else None


def _beta_ratio(tool, p_lo, p_hi, air_fraction=None):
    """beta(p_hi) / beta(p_lo) of the oil (Eq. 11), optionally at another air fraction."""
    prm = pack(tool, CONNECTOR)
    if air_fraction is not None:
        prm[P.ALPHA] = air_fraction
    return fluid.bulk_modulus(p_hi, prm)[0] / fluid.bulk_modulus(p_lo, prm)[0]


def _air_for_beta_ratio(tool, p_lo, p_hi, ratio, top=0.5):
    """Return the air fraction whose beta(p_hi) / beta(p_lo) is ``ratio`` (nan above ``top``)."""
    if _beta_ratio(tool, p_lo, p_hi, top) < ratio or _beta_ratio(tool, p_lo, p_hi, 0.0) > ratio:
        return math.nan
    lo, hi = 0.0, top
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _beta_ratio(tool, p_lo, p_hi, mid) < ratio else (lo, mid)
    return 0.5 * (lo + hi)


def measure_design_study(doc, reading, *, jobs=1, as_is_energy_j=None):
    """
    Return the design-study figures of one ``reading`` (crimp_twin.sweep.READINGS).

    The recommended design (its summary figures and energy budget) and the Table 2
    sweep; ``as_is_energy_j`` (default: a crimp of ``doc``) is the base of the saving.
    No parameter of ``doc`` moves with the reading: 'as-computed' adds only its slip.
    """
    rec, _ = run_crimp(_tool(doc, design_overrides(doc, RECOMMENDED, reading)), CONNECTOR,
                       slip=reading_slip(doc, reading))
    if as_is_energy_j is None:
        as_is_energy_j = run_crimp(_tool(doc), CONNECTOR)[0].energy_j
    connector, designs, _ = table2(doc=doc, reading=reading)
    table = run_sweep(doc, connector, designs, jobs=jobs)
    # the paper's trend: simulation 2 onwards (simulation 1, ratio 0.5, is outside it)
    trend = [r for r in table if r['name'] != 'simulation 1']
    sim8 = [r for r in table if r['name'] == 'simulation 8'][0]
    return {
        'recommended_energy_j': rec.energy_j, 'recommended_crimp_time_s': rec.crimp_time_s,
        'recommended_crimps_per_charge': rec.crimps_per_charge,
        'recommended_energy_saving_pct': (1.0 - rec.energy_j / as_is_energy_j) * 100,
        'sim8_mean_motor_torque_nm': sim8.get('mean_motor_torque_nm', math.nan),
        'table2_energy_falls': float(monotonic_decrease(trend, 'energy_j')),
        'table2_time_falls': float(monotonic_decrease(trend, 'crimp_time_s')),
        'recommended_mean_motor_speed_rad_s': rec.mean_motor_speed_rad_s,
        'recommended_mean_motor_torque_nm': rec.mean_motor_torque_nm,
        'recommended_energy_budget': rec.energy_budget,
        'recommended_nonphysical': nonphysical(rec.energy_j,
                                               rec.losses_j['application_work_j']),
        'table2_rows': table,
        'nonphysical_rows': [r['name'] for r in table if r.get('nonphysical')],
    }


DESIGN_KEYS = tuple(p.key for p in PUBLISHED if p.role == 'predicted')


def nonphysical_line(readings):
    """
    Say which design-study rows drew less energy than their connector work, or None.

    ``readings``: the ``measure(...)['readings']`` of each reading; the recommended
    design counts as a row of its own.
    """
    parts = []
    for reading, m in readings.items():
        names = list(m.get('nonphysical_rows') or [])
        if m.get('recommended_nonphysical'):
            names.append('the recommended design')
        if names:
            parts.append('%s: %s' % (reading, ', '.join(names)))
    if not parts:
        return None
    return ('non-physical (electrical energy below the connector work of the same crimp): %s'
            % '; '.join(parts))


def measure(doc, *, reading='paper', jobs=1, readings=None):
    """
    Return the twin's value of every published quantity, the design study by reading.

    ``readings`` (default: all of crimp_twin.sweep.READINGS) are run and kept under
    ``'readings'``; ``reading`` (one of them) gives the top-level predicted values.
    """
    readings = tuple(readings or READINGS)
    for r in readings + (reading,):
        check_reading(r)
    if reading not in readings:
        readings += (reading,)
    out = measure_as_is(doc)
    out['readings'] = {r: measure_design_study(doc, r, jobs=jobs,
                                               as_is_energy_j=out['as_is_energy_j'])
                       for r in readings}
    out['reading'] = reading
    primary = out['readings'][reading]
    out.update({k: primary[k] for k in DESIGN_KEYS})
    out['table2_rows'] = primary['table2_rows']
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


def _compare(pub, twin):
    twin = float(twin)
    diff = (twin - pub.paper) / pub.paper * 100.0 if pub.paper else math.nan
    return {'twin': twin, 'difference_pct': diff, 'within': within(pub, twin)}


def rows(measured):
    """
    One dict per published quantity: the paper, the twin and whether it is within.

    A design-study row also has ``readings``: the twin under each reading that was
    measured (crimp_twin.sweep.READINGS), each with its difference and ``within``.  A row
    that misses its tolerance (under any reading) has a ``verdict``: the conflict and its
    arithmetic in one sentence (``verdicts``); else ``verdict`` is None.
    """
    said = verdicts(measured)
    out = []
    for pub in PUBLISHED:
        if pub.key not in measured:
            continue
        row = {'key': pub.key, 'quantity': pub.quantity, 'unit': pub.unit,
               'paper': pub.paper}
        row.update(_compare(pub, measured[pub.key]))
        row.update({'role': pub.role, 'tolerance_pct': pub.tolerance_pct, 'kind': pub.kind,
                    'source': pub.source})
        missed = not row['within']
        if pub.role == 'predicted' and measured.get('readings'):
            row['readings'] = {r: _compare(pub, m[pub.key])
                               for r, m in measured['readings'].items()}
            missed = missed or not all(v['within'] for v in row['readings'].values())
        row['verdict'] = (said.get(pub.key) or _generic_verdict(pub, row)) if missed else None
        out.append(row)
    return out


def _generic_verdict(pub, row):
    return ("the twin gives %.4g %s against the paper's %.4g (%+.1f %%, tolerance +-%g %%)"
            % (row['twin'], pub.unit, pub.paper, row['difference_pct'], pub.tolerance_pct))


def _by_reading(measured, key, fmt):
    """Return 'physical X, paper Y, as-computed Z' of one figure of the design study."""
    return ', '.join('%s %s' % (r, fmt % m[key]) for r, m in measured['readings'].items())


def _first_rise(table, key):
    """Return 'simulation k (a to b)' where ``key`` first stops falling (Table 2), or None."""
    trend = [r for r in table if r['name'] != 'simulation 1']
    for prev, row in zip(trend, trend[1:]):
        a, b = prev.get(key, math.nan), row.get(key, math.nan)
        if not (b < a):
            return '%s (%.4g to %.4g)' % (row['name'], a, b)
    return None


def verdicts(measured):
    """
    Return the reason of each miss, one sentence with its arithmetic, by published key.

    Computed from the measured figures (``measure``) and the tool's parameters in
    ``measured['context']``; a key missing here gets the generic sentence of ``rows``.
    """
    ctx = measured.get('context') or {}
    out = {}
    if ctx:
        e, ap = ctx['eccentric_m'], ctx['piston_area_m2']
        p140 = ctx['closed_140_mean_pressure_bar'] * 1e5
        p420 = ctx['closed_420_mean_pressure_bar'] * 1e5
        t140 = _published('closed_140_cam_torque_pp_nm').paper
        t420 = _published('closed_420_cam_torque_pp_nm').paper
        torque = (
            'a closed volume swings the cam torque by about 2 e A_p p (%.2f and %.2f N m at '
            "%.0f and %.0f bar with the fitted e = %.3f mm), so the paper's %.1f and %.1f N m "
            'need e = %.3f and %.3f mm: their ratio %.2f is not the pressure ratio %.2f, and '
            'no single eccentric meets both' % (
                2 * e * ap * p140, 2 * e * ap * p420, p140 / 1e5, p420 / 1e5, e * 1e3, t140,
                t420, t140 / (2 * ap * p140) * 1e3, t420 / (2 * ap * p420) * 1e3,
                t420 / t140, p420 / p140))
        out['closed_140_cam_torque_pp_nm'] = torque
        out['closed_420_cam_torque_pp_nm'] = torque
        need = ctx['air_fraction_for_ripple_ratio']
        lo_hi = ctx['air_fraction_bounds'] or [math.nan, math.nan]
        out['closed_ripple_ratio'] = (
            'the ripple of a closed volume follows the bulk modulus, beta(%.0f bar) / '
            'beta(%.0f bar) = %.3f at the fitted air fraction %.4f (twin ripples %.2f and '
            '%.2f bar); the ratio %.1f needs %s (bounds %.2f-%.2f), which the other fitted '
            'numbers do not allow' % (
                p420 / 1e5, p140 / 1e5, ctx['beta_ratio'], ctx['air_fraction'],
                ctx['closed_140_ripple_bar'], ctx['closed_420_ripple_bar'],
                _published('closed_ripple_ratio').paper,
                'an air fraction of %.3f' % need if math.isfinite(need)
                else 'more air than any fraction up to 0.5 gives', lo_hi[0], lo_hi[1]))
        q = ctx['cylinder_flow_m3_s']
        vol = ctx['cylinder_travel_m'] * ctx['ram_area_m2']
        t_pub = _published('cylinder_transition_s').paper
        disp = 2.0 * e * ap  # per cam revolution
        cam = (vol / t_pub) / disp * 2.0 * math.pi
        out['cylinder_transition_s'] = (
            'the free travel of %.1f mm (A_r x = %.1f cm^3) fills at the no-load flow of '
            '%.2f cm^3/s in %.1f s; %g s needs %.2f cm^3/s, %.1f times that flow, or %.0f '
            'motor rad/s with the fitted pump (2 e A_p = %.1f mm^3 per cam revolution, '
            'ratio %.3f) against a no-load speed of %.0f rad/s' % (
                ctx['cylinder_travel_m'] * 1e3, vol * 1e6, q * 1e6,
                measured['cylinder_transition_s'], t_pub, vol / t_pub * 1e6,
                vol / t_pub / q, cam * ctx['gear_ratio'], disp * 1e9, ctx['gear_ratio'],
                ctx['no_load_motor_speed_rad_s']))
    if not measured.get('readings'):
        return out
    rd = measured['readings']
    phys = rd.get('physical') or next(iter(rd.values()))
    budget = phys['recommended_energy_budget']
    bound = budget['lower_bound_j']
    e_pub = _published('recommended_energy_j').paper
    slip = {r: -m['recommended_energy_budget']['as_computed_slip_j'] for r, m in rd.items()}
    slipped = [r for r, v in slip.items() if v > 0.0]
    out['recommended_energy_j'] = (
        '%s J; a lossless motor, drive and pump needs %.0f J for this crimp (%.0f J '
        "delivered at the cylinder / eta %.2f), so the paper's %.0f J is %.1f %% from that "
        'bound%s' % (
            _by_reading(measured, 'recommended_energy_j', '%.0f'), bound,
            budget['delivered_at_cylinder_j'], RECOMMENDED['gear.efficiency'], e_pub,
            (e_pub / bound - 1.0) * 100.0,
            ''.join(', and %s lies below it because its slip creates %.0f J (hydraulic work '
                    'the cam torque does not carry)' % (r, slip[r]) for r in slipped)))
    pack = ctx.get('pack_energy_j', math.nan)
    n_pub = _published('recommended_crimps_per_charge').paper
    out['recommended_crimps_per_charge'] = (
        "crimps per charge are the pack's %.1f kJ over the energy per crimp: %s; %g needs "
        '%.0f J per crimp' % (pack / 1e3, _by_reading(
            measured, 'recommended_crimps_per_charge', '%.1f'), n_pub, pack / n_pub))
    s_pub = _published('recommended_energy_saving_pct').paper
    e_as = measured['as_is_energy_j']
    out['recommended_energy_saving_pct'] = (
        'saving = 1 - E / %.0f J: %s %%; %g %% needs %.0f J, %.0f J below the lossless bound '
        'of %.0f J' % (e_as, _by_reading(measured, 'recommended_energy_saving_pct', '%+.1f'),
                       s_pub, e_as * (1 - s_pub / 100), bound - e_as * (1 - s_pub / 100),
                       bound))
    w0 = ctx.get('as_is_mean_motor_speed_rad_s', math.nan)
    t0 = measured['as_is_crimp_time_s']
    t_pub = _published('recommended_crimp_time_s').paper
    out['recommended_crimp_time_s'] = (
        'Eq. 22 keeps the flow per motor revolution of the tool as is, so the time follows '
        "the mean motor speed: %s rad/s against %.0f as is give %s s; the paper's %g s "
        'needs about %.0f rad/s' % (
            _by_reading(measured, 'recommended_mean_motor_speed_rad_s', '%.0f'), w0,
            _by_reading(measured, 'recommended_crimp_time_s', '%.2f'), t_pub, w0 * t0 / t_pub))
    ratio = ctx.get('gear_ratio', math.nan) / SIMULATION_8['gear.ratio']
    out['sim8_mean_motor_torque_nm'] = (
        'with d_pp^2 / R_GT held by Eq. 22 the pressure torque at the motor stays that of '
        "the tool as is (%.3f N m); %s N m; the paper's 0.05 N m is %.2f of its 0.09, close "
        'to the gear-ratio ratio %.3f / 20 = %.2f that a load torque T_s R_as / '
        '(eta R_GT^2) gives' % (
            measured['as_is_mean_motor_torque_nm'],
            _by_reading(measured, 'sim8_mean_motor_torque_nm', '%.3f'),
            0.05 / 0.09, ctx.get('gear_ratio', math.nan), ratio))
    for key, col, what in (('table2_energy_falls', 'energy_j', 'energy [J]'),
                           ('table2_time_falls', 'crimp_time_s', 'crimp time [s]')):
        rises = ['%s first rises at %s' % (r, _first_rise(m['table2_rows'], col))
                 for r, m in rd.items() if _first_rise(m['table2_rows'], col)]
        falls = [r for r, m in rd.items() if not _first_rise(m['table2_rows'], col)]
        out[key] = ('from simulation 2 to 10 the %s %s%s' % (
            what, '; '.join(rises) or 'falls under every reading',
            ('; it falls throughout under %s' % ' and '.join(falls)) if falls and rises
            else ''))
    return out


# The residuals of the paper calibration: every 'fitted' number but the crimps per charge,
# which is the pack energy over the energy per crimp (no information of its own).
CALIBRATION_KEYS = tuple(k for k in FITTED_KEYS if k != 'as_is_crimps_per_charge')


def calibration_residuals(doc, battery=None):
    """Residuals (in tolerances) of the 'fitted' numbers for ``doc``, and the figures."""
    measured = measure_as_is(doc, battery=battery)
    by_key = {p.key: p for p in PUBLISHED}
    r = [residual(by_key[k], measured[k]) for k in CALIBRATION_KEYS]
    return r, measured
