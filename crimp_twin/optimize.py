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
Design optimisation: the Pareto front of energy against crimp time, under constraints.

The reduced model (model/reduced.py) screens a grid of designs; the full model confirms
every design on the screened front, and the reported front and best design are the full
model's.  Constraints (each against the tool as is, evaluated with the same model):

* crimp time no longer than as is;
* peak motor torque of Eq. 22, T_m = pi d_pp^2 p_pmax e / (4 R_GT), no higher than as is
  (0.5 % tolerance: the printed Table 2 diameters are rounded, sim 9 is 0.05 % above);
* a length and mass budget for the gear train and the pump piston (``budget``).

When the gear ratio varies and the efficiency does not, the efficiency follows the gear
ratio as Table 2 has it (one stage more, a lower efficiency), interpolated linearly.
"""

import itertools
import math

import numpy as np

from .config import apply_overrides
from .model.params import ParamError, ToolParams
from .sweep import (check_design_count, design_overrides, doc_value,  # noqa: F401
                    efficiency_of_ratio, run_sweep, table2)

DEFAULT_VARY = (('gear.ratio', 7.5, 30.0), ('pump.piston_diameter_m', 5.6e-3, 11.3e-3))
TORQUE_TOLERANCE = 0.005
# The paper's cost of its recommended design (R_GT 25, d_pp 10.287 mm) against the tool
# as is: "approximately 10 mm and 0.15 kg" (Parameter investigation).  The budget model
# (assumed, docs/optimize.md): length grows with the gear train's stages, ~ln R_GT; mass
# half with the stages and half with the piston bore's area, ~d_pp^2; both scaled so that
# the recommended design costs exactly the paper's figures.
PAPER_DESIGN = {'gear.ratio': 25.0, 'gear.efficiency': 0.90,
                'pump.piston_diameter_m': 10.287e-3}
PAPER_EXTRA_LENGTH_MM = 10.0
PAPER_EXTRA_MASS_KG = 0.15


def parse_vary(specs):
    """Parse ``['KEY=LO:HI', ...]`` into [(key, lo, hi)]; the paper's pair when empty."""
    if not specs:
        return list(DEFAULT_VARY)
    out = []
    for spec in specs:
        key, sep, rng = spec.partition('=')
        lo, sep2, hi = rng.partition(':')
        try:
            lo, hi = float(lo), float(hi)
        except ValueError:
            raise ParamError('--vary %r: expected KEY=LO:HI with numbers' % spec) from None
        if not (sep and sep2 and key.strip()) or not (math.isfinite(lo) and math.isfinite(hi)
                                                      and lo < hi):
            raise ParamError('--vary %r: expected KEY=LO:HI with LO < HI' % spec)
        out.append((key.strip(), lo, hi))
    if len({k for k, _, _ in out}) != len(out):
        raise ParamError('--vary: each key once')
    return out


def check_vary(doc, vary):
    """
    Refuse, before any design runs, a range whose ends the tool cannot have.

    Each end of each range is applied alone to the tool as is and validated (an unknown
    key, a gear ratio of 0, a negative diameter ...): one line naming the range.
    """
    for key, lo, hi in vary:
        for end in (lo, hi):
            try:
                ToolParams.from_mapping(apply_overrides(doc, [(key, end)]))
            except ParamError as exc:
                raise ParamError('--vary %s=%g:%g: %s' % (key, lo, hi, exc)) from None


def motor_torque_nm(tool: ToolParams):
    """Peak motor torque of Eq. 22 at the cutoff pressure (p_pmax) [N m]."""
    pu = tool.pump
    return (math.pi * pu.piston_diameter_m ** 2 * tool.electronics.cutoff_pressure_pa
            * pu.eccentric_m / (4.0 * tool.gear.ratio))


class Budget:
    """Extra length [mm] and mass [kg] of a design's gear train and piston against as is."""

    def __init__(self, ratio0, diameter0):
        self.r0, self.d0 = ratio0, diameter0
        self.len_per_ln = PAPER_EXTRA_LENGTH_MM / math.log(PAPER_DESIGN['gear.ratio'] / ratio0)
        self.mass_per_ln = 0.5 * PAPER_EXTRA_MASS_KG / math.log(
            PAPER_DESIGN['gear.ratio'] / ratio0)
        self.mass_per_area = 0.5 * PAPER_EXTRA_MASS_KG / (
            PAPER_DESIGN['pump.piston_diameter_m'] ** 2 - diameter0 ** 2)

    def extra(self, ratio, diameter):
        """Return (extra length mm, extra mass kg); negative when smaller than as is."""
        ln = math.log(ratio / self.r0)
        return (self.len_per_ln * ln,
                self.mass_per_ln * ln + self.mass_per_area * (diameter ** 2 - self.d0 ** 2))


def screening_designs(doc, vary, points, reading, torque_cap_nm):
    """
    Grid of ``points`` per varied key; returns designs with their ``parameters``.

    When the piston diameter varies, a design above the Eq. 22 torque cap has its
    diameter reduced onto the cap (constraint repair): the best designs lie on the cap,
    where the crimp time is shortest for the torque, and a grid would otherwise miss the
    thin band between the torque cap and the crimp-time limit.  Duplicates are dropped.
    """
    keys = [k for k, _, _ in vary]
    axes = [np.linspace(lo, hi, points) for _, lo, hi in vary]
    table = table2()[1]
    designs, seen = [], set()
    for combo in itertools.product(*axes):
        params = {k: float(v) for k, v in zip(keys, combo)}
        if 'gear.ratio' in params and 'gear.efficiency' not in params:
            params['gear.efficiency'] = efficiency_of_ratio(params['gear.ratio'], table)
        if 'pump.piston_diameter_m' in params:
            tool = ToolParams.from_mapping(apply_overrides(doc, list(params.items())))
            torque = motor_torque_nm(tool)
            if torque > torque_cap_nm:
                params['pump.piston_diameter_m'] *= math.sqrt(torque_cap_nm / torque)
        key = tuple(round(v, 12) for v in params.values())
        if key not in seen:
            seen.add(key)
            designs.append(_design(doc, params, reading))
    return designs


def _design(doc, params, reading, name=None):
    name = name or ', '.join('%s=%.5g' % kv for kv in params.items())
    return {'name': name, 'parameters': dict(params), 'reading': reading,
            'overrides': design_overrides(doc, params, reading)}


def pareto(rows):
    """Return the indices of the rows not dominated in (energy_j, crimp_time_s), by energy."""
    order = sorted(range(len(rows)), key=lambda i: (rows[i]['energy_j'], rows[i]['crimp_time_s']))
    front, best_t = [], math.inf
    for i in order:
        if rows[i]['crimp_time_s'] < best_t:
            front.append(i)
            best_t = rows[i]['crimp_time_s']
    return front


def _assess(doc, design, row, ref, budget, limits, time_slack=0.0):
    """
    Add the constraint figures to ``row``; return True when the design meets them all.

    ``time_slack`` widens the crimp-time limit (the screening's margin for the reduced
    model's error; the full model's confirmation uses none).
    """
    tool = ToolParams.from_mapping(apply_overrides(doc, design['overrides']))
    torque = motor_torque_nm(tool)
    length, mass = budget.extra(tool.gear.ratio, tool.pump.piston_diameter_m)
    row.update({'parameters': design['parameters'], 'motor_torque_nm': torque,
                'extra_length_mm': length, 'extra_mass_kg': mass})
    checks = {
        'completed': bool(row.get('completed')) and not row.get('error'),
        'valid': 'validity' not in (row.get('reason') or ''),
        'time': bool(row.get('completed'))
        and row['crimp_time_s'] <= ref['crimp_time_s'] * (1.0 + time_slack),
        'torque': torque <= ref['motor_torque_nm'] * (1.0 + TORQUE_TOLERANCE),
        'length': length <= limits['extra_length_mm'] + 1e-9,
        'mass': mass <= limits['extra_mass_kg'] + 1e-9,
    }
    row['violates'] = [k for k, ok in checks.items() if not ok]
    return not row['violates']


def optimize(doc, connector, *, vary=None, points=21, reading='physical', jobs=None,
             max_extra_length_mm=PAPER_EXTRA_LENGTH_MM, max_extra_mass_kg=PAPER_EXTRA_MASS_KG,
             margin=0.01, progress=None, scheduler=None):
    """
    Screen a grid with the reduced model, confirm its front with the full model.

    Parameters
    ----------
    doc : dict
        Raw parameter document of the tool as is.
    connector : str
        Application load.
    vary : list of (key, lo, hi), optional
        Parameters and ranges (default: gear ratio and piston diameter, DEFAULT_VARY).
    points : int
        Grid points per varied parameter.
    reading : str
        The reading of the design study (crimp_twin.sweep.READINGS): how the pump
        losses follow the piston diameter, and for 'as-computed' the paper's slip (the
        Eq. 22 torque constraint stays the analytic one of the design's piston).
    jobs : int, optional
        Local dask workers for the full-model confirmations.
    max_extra_length_mm, max_extra_mass_kg : float
        The length and mass budget against the tool as is (default: the paper's cost of
        its recommended design).
    margin : float
        The screening takes the crimp-time limit this much wider, and confirms designs
        within this fraction of the screened front too, so that the reduced model's error
        does not drop a design of the true front.
    progress : file, optional
        Progress bar stream for the confirmations.
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://host:8786``): the full-model
        confirmations run on that cluster (``run_sweep``: its connection and refusals),
        ``jobs`` is then ignored; the reduced-model screening stays in this process.

    Returns
    -------
    dict
        ``front`` (designs with ``parameters``, ``energy_j``, ``crimp_time_s``, by
        energy), ``best_energy`` (the lowest-energy design that meets the constraints,
        None if none does), ``as_is``, ``paper_design``, ``screened`` (every screened
        row), ``constraints`` and counts.

    """
    vary = parse_vary(None) if vary is None else vary
    if points < 2:
        raise ParamError('points: need at least 2 per varied parameter, got %r' % points)
    check_design_count(points ** len(vary), '--points %d on %d parameters (%d^%d)'
                       % (points, len(vary), points, len(vary)))
    base = ToolParams.from_mapping(doc)
    base.connector(connector)
    check_vary(doc, vary)
    budget = Budget(base.gear.ratio, base.pump.piston_diameter_m)
    limits = {'extra_length_mm': float(max_extra_length_mm),
              'extra_mass_kg': float(max_extra_mass_kg)}
    as_is = _design(doc, {k: doc_value(doc, k) for k, _, _ in vary}, reading, 'tool as is')
    as_is['overrides'] = []
    paper = _design(doc, dict(PAPER_DESIGN), reading, "paper's recommended design")
    screen = screening_designs(doc, vary, points, reading, motor_torque_nm(base))
    # reduced model: screening, as is and the paper's design (one process: ~10 ms each)
    red = run_sweep(doc, connector, [as_is, paper] + screen, jobs=1, model='reduced')
    ref_red = dict(red[0], motor_torque_nm=motor_torque_nm(base))
    feasible = []
    for design, row in zip(screen, red[2:]):
        if _assess(doc, design, row, ref_red, budget, limits, time_slack=margin):
            feasible.append(row)
    front_idx = pareto(feasible)
    candidates = [feasible[i] for i in front_idx]
    # near-front designs: not dominated by more than the margin
    for row in feasible:
        if row in candidates:
            continue
        if not any(f['energy_j'] < (1 - margin) * row['energy_j']
                   and f['crimp_time_s'] < (1 - margin) * row['crimp_time_s']
                   for f in candidates):
            candidates.append(row)
    by_name = {d['name']: d for d in screen}
    confirm = [as_is, paper] + [by_name[r['name']] for r in candidates]
    full = run_sweep(doc, connector, confirm, jobs=jobs, model='full', progress=progress,
                     scheduler=scheduler)
    ref_full = dict(full[0], motor_torque_nm=motor_torque_nm(base))
    _assess(doc, as_is, full[0], ref_full, budget, limits)
    _assess(doc, paper, full[1], ref_full, budget, limits)
    confirmed = []
    for design, row, screened in zip(confirm[2:], full[2:], candidates):
        row['reduced'] = {'energy_j': screened['energy_j'],
                          'crimp_time_s': screened['crimp_time_s']}
        if _assess(doc, design, row, ref_full, budget, limits):
            confirmed.append(row)
    front = [confirmed[i] for i in pareto(confirmed)]
    best = min(confirmed, key=lambda r: r['energy_j']) if confirmed else None
    full[1]['reduced'] = {'energy_j': red[1]['energy_j'], 'crimp_time_s': red[1]['crimp_time_s']}
    return {
        'connector': connector, 'reading': reading,
        'vary': [{'key': k, 'lo': lo, 'hi': hi} for k, lo, hi in vary],
        'constraints': dict(limits, crimp_time_s=ref_full['crimp_time_s'],
                            motor_torque_nm=ref_full['motor_torque_nm'] * (1 + TORQUE_TOLERANCE)),
        'front': front, 'best_energy': best, 'as_is': full[0], 'paper_design': full[1],
        'screened': red[2:], 'n_screened': len(screen), 'n_feasible': len(feasible),
        'n_confirmed': len(candidates), 'n_confirmed_feasible': len(confirmed),
        # screened designs outside the reduced model's validity: screened with the full
        # model instead (``sweep.model_summary``)
        'screened_full': [r['name'] for r in red[2:] if r.get('fallback')],
        'screened_full_reason': next((r['fallback'] for r in red[2:] if r.get('fallback')),
                                     None),
    }
