#!/usr/bin/env python3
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
The pack in the loop, in figures: the as-is crimp with a pack, its current, the oracle.

    python scripts/pack_study.py [--pack cp2.0] [--no-pybamm] [--bench N] [--json FILE]
    python scripts/pack_study.py --doc     # docs/pack.json and the tables of docs/pack.md

Prints the as-is crimp with the ideal 18 V source (the paper's reading, Eq. 5) and with
the pack at its stated state (energy at the tool and from the cells, pack heat, minimum
terminal voltage, crimp time, against the paper's 2625 J / 11.4 s); the published current
(peak, peak after start-up, RMS) of both; the pack's books (closure residual); the
cell model against PyBaMM's Thevenin model on the crimp's current and on fifty crimps
with rests (RMS and largest voltage error, heat error); with ``--bench N`` the per-step
cost of N crimps with and without the pack.  PyBaMM is a test dependency
(requirements.txt); ``--no-pybamm`` leaves the oracle out.  ``--doc`` runs it all (the
oracle and a bench of 9 crimps each) and writes docs/pack.json and the generated section of
docs/pack.md from it (test_pack checks that the two agree and that the crimp figures are
those of a fresh run).
"""

import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR  # noqa: E402, I100
from crimp_twin.config import DEFAULT_PACK, load_pack, load_tool  # noqa: E402
from crimp_twin.model import pack as pk  # noqa: E402
from crimp_twin.model.crimp import run_crimp  # noqa: E402
from crimp_twin.model.simulate import packed  # noqa: E402
from crimp_twin.model.states import PS, S, Y  # noqa: E402
sys.path.insert(0, os.path.join(ROOT, 'scripts'))
from docblock import write_json, write_study_doc  # noqa: E402, I100

PAPER_ENERGY_J = 2625.0
PAPER_TIME_S = 11.4
STARTUP_S = 0.2          # the start-up inrush, left out of the 'after start-up' peak
# fifty crimps with rests: the crimp's current averaged over blocks of COARSE_S (the
# oracle's second profile; coarse so that PyBaMM solves it in about a second), on the
# XC5.0 (a CP2.0 holds 48 crimps of 149 A s from full), from a nearly full pack (PyBaMM
# stops at SoC 1), the twin's cells stepped every FIFTY_DT_S (its slow states are exact
# under a block's constant current)
N_CRIMPS = 50
REST_S = 20.0
COARSE_S = 0.5
FIFTY_PACK = 'xc5.0'
FIFTY_SOC = 0.95
FIFTY_DT_S = 5e-3


def current_figures(res):
    """Peak, peak after start-up and RMS (while on) of the published current [A]."""
    on = res.motor_on > 0.5
    i = res.y[:, Y.CURRENT]
    late = on & (res.t >= STARTUP_S)
    return {'peak_a': float(i.max()), 'peak_after_startup_a': float(i[late].max()),
            'rms_a': float(np.sqrt(np.mean(i[on] ** 2))), 'mean_a': float(i[on].mean())}


def ball_figures(summary):
    """Return the balls' landings in the budget: count, energy, closures with and without."""
    b = summary.energy_budget
    out = {'ball_landings': b['ball_landings'], 'ball_impacts_j': b['ball_impacts_j'],
           'budget_closure_pct': b['closure_pct'],
           'budget_closure_without_impacts_pct':
               ((b['sum_j'] - b['ball_impacts_j']) / b['electrical_j'] - 1.0) * 100.0}
    if summary.pack:
        chem = summary.pack['chemical_j']
        out['closure_with_tool_without_impacts_pct'] = (
            summary.pack['closure_with_tool_pct'] + b['ball_impacts_j'] / chem * 100.0)
    return out


def crimp_figures(tool, battery):
    """Run the as-is crimp with the ideal source (Eq. 5) and with ``battery`` in the loop."""
    ideal, ires = run_crimp(tool, CONNECTOR)
    summ, res = run_crimp(tool, CONNECTOR, battery=battery)
    on = res.motor_on > 0.5
    books = summ.pack
    figs = {
        'ideal': {'energy_j': ideal.energy_j, 'crimp_time_s': ideal.crimp_time_s,
                  'steps': ideal.steps, 'current': current_figures(ires),
                  'min_terminal_v': float(ires.y[ires.motor_on > 0.5, Y.TERMINAL_V].min())},
        'pack': {'pack': battery.name, 'soc': battery.state.soc[0],
                 'temperature_c': battery.state.temperature_c,
                 'motor_resistance_ohm': float(res.prm[1]),
                 'pack_resistance_ohm': battery.resistance_ohm(),
                 'open_circuit_v': battery.open_circuit_v(),
                 'completed': summ.completed, 'reason': summ.reason,
                 'energy_at_tool_j': summ.energy_j, 'energy_from_cells_j': books['chemical_j'],
                 'pack_heat_j': books['pack_heat_j'], 'heat_r0_j': books['heat_r0_j'],
                 'heat_rc_j': books['heat_rc_j'], 'heat_contact_j': books['heat_contact_j'],
                 'rc_stored_j': books['rc_stored_j'], 'residual_pct': books['residual_pct'],
                 'closure_with_tool_pct': books['closure_with_tool_pct'],
                 'min_terminal_v': float(res.y[on, Y.TERMINAL_V].min()),
                 'min_terminal_after_startup_v': float(
                     res.y[on & (res.t >= STARTUP_S), Y.TERMINAL_V].min()),
                 'min_cell_v_end': float(res.pack_state[PS.V_MIN]),
                 'soc_end': float(res.pack_state[PS.SOC]),
                 'charge_a_s': float(res.final_state[S.CHARGE]),
                 'crimp_time_s': summ.crimp_time_s, 'steps': summ.steps,
                 'current': current_figures(res)},
        'paper': {'energy_j': PAPER_ENERGY_J, 'crimp_time_s': PAPER_TIME_S},
    }
    figs['ideal'].update(ball_figures(ideal))
    figs['pack'].update(ball_figures(summ))
    return figs, res


def crimp_profile(res):
    """Return the crimp's pack current as a piecewise-linear profile (t [s], i [A])."""
    return res.t.copy(), res.y[:, Y.CURRENT].copy()


def fifty_crimps(t, i, n=N_CRIMPS, rest_s=REST_S, block_s=COARSE_S):
    """``n`` crimps of the profile (t, i), averaged over blocks, each followed by a rest."""
    edges = np.arange(0.0, t[-1] + block_s, block_s)
    q = np.concatenate([[0.0], np.cumsum(0.5 * (i[1:] + i[:-1]) * np.diff(t))])
    mean = np.diff(np.interp(edges, t, q)) / np.diff(edges)   # the blocks' mean current
    one_t, one_i = [], []
    for k, m in enumerate(mean):
        # a step of each block's mean, its edges 1 ms wide (PyBaMM and the twin alike)
        one_t += [edges[k] + 1e-3, edges[k + 1]]
        one_i += [m, m]
    one_t = np.array([0.0] + one_t + [edges[-1] + 1e-3])
    one_i = np.array([0.0] + one_i + [0.0])
    period = edges[-1] + rest_s
    ts = np.concatenate([one_t + k * period for k in range(n)] + [[n * period]])
    cs = np.concatenate([one_i] * n + [[0.0]])
    return ts, cs


def twin_cell(battery, t, i, dt=1e-3):
    """Drive the twin's cells by pack current i(t); cell 0's voltage at t, heat [V, J]."""
    prm, _ = packed(load_tool(), CONNECTOR, battery=battery)
    pst = battery.initial_state(prm)
    v = np.empty(t.size)
    pk.drive_profile(pst, prm, np.ascontiguousarray(t), np.ascontiguousarray(i), dt, 0, v)
    n = battery.pack.n_cells
    # the cells' share (the pack's cells are equal): R0 heat and what the RC pairs took in,
    # as PyBaMM books its irreversible heat (I^2 R0 + I v1)
    heat = (pst[PS.HEAT_R0_J] + pst[PS.RC_IN_J]) / n
    return v, heat, float(pst[PS.SOC])


def pybamm_cell(battery, t, i):
    """Solve PyBaMM's Thevenin model with the twin's cell: voltage at t, heat [V, J]."""
    os.environ.setdefault('PYBAMM_DISABLE_TELEMETRY', 'true')
    import pybamm
    c, st = battery.cell, battery.state
    p = battery.pack.parallel
    tref = c.reference_temperature_c + pk.KELVIN
    shift = c.ocv_temperature_coefficient_v_per_k * (st.temperature_c
                                                     - c.reference_temperature_c)
    soc_grid = np.array(c.soc_grid)
    ocv_tab = np.array(c.ocv_v) + shift
    r0_tab = np.array(c.r0_ohm)

    def arrhenius(ea, t_cell_c):
        return pybamm.exp(ea * (1.0 / (t_cell_c + pk.KELVIN) - 1.0 / tref))

    def ocv(sto):
        return pybamm.Interpolant(soc_grid, ocv_tab, sto, 'twin OCV')

    def r0(t_cell, current, soc):
        return (pybamm.Interpolant(soc_grid, r0_tab, soc, 'twin R0')
                * arrhenius(c.activation_temperature_r0_k, t_cell))

    def r1(t_cell, current, soc):
        return c.r1_ohm * arrhenius(c.activation_temperature_r1_k, t_cell)

    def c1(t_cell, current, soc):
        return c.tau1_s / r1(t_cell, current, soc)

    def dudt(ocv_v, t_cell):
        return pybamm.Scalar(0.0)

    values = pybamm.ParameterValues('ECM_Example')
    kelvin = st.temperature_c + pk.KELVIN
    values.update({
        'Cell capacity [A.h]': c.capacity_ah, 'Nominal cell capacity [A.h]': c.capacity_ah,
        'Initial SoC': st.soc[0], 'Initial temperature [K]': kelvin,
        'Ambient temperature [K]': kelvin,
        # isothermal, as the twin's pack: thermal masses no heat can move
        'Cell thermal mass [J/K]': 1e15, 'Jig thermal mass [J/K]': 1e15,
        'Open-circuit voltage [V]': ocv, 'R0 [Ohm]': r0, 'R1 [Ohm]': r1, 'C1 [F]': c1,
        'Entropic change [V/K]': dudt, 'Element-1 initial overpotential [V]': 0.0,
        'Upper voltage cut-off [V]': 10.0, 'Lower voltage cut-off [V]': 0.01,
        'Current function [A]': pybamm.Interpolant(t, i / p, pybamm.t, 'pack current',
                                                   interpolator='linear'),
    })
    model = pybamm.equivalent_circuit.Thevenin()
    solver = pybamm.IDAKLUSolver(rtol=1e-8, atol=1e-10)
    sim = pybamm.Simulation(model, parameter_values=values, solver=solver)
    sol = sim.solve([float(t[0]), float(t[-1])], t_interp=t)
    v = sol['Voltage [V]'](t)
    q = sol['Irreversible heat generation [W]'](t)
    heat = float(np.trapezoid(q, t))
    return v, heat, float(sol['SoC'](t)[-1])


def oracle(battery, t, i, dt=1e-3):
    """Compare twin and PyBaMM on one profile: voltage errors and heat error in %."""
    vt, ht, st = twin_cell(battery, t, i, dt)
    vp, hp, sp = pybamm_cell(battery, t, i)
    err = (vt[1:] - vp[1:]) / vp[1:]
    return {'points': int(t.size), 'duration_s': float(t[-1] - t[0]),
            'rms_pct': float(np.sqrt(np.mean(err ** 2)) * 100.0),
            'max_pct': float(np.abs(err).max() * 100.0),
            'heat_twin_j': ht, 'heat_pybamm_j': hp,
            'heat_pct': float((ht - hp) / hp * 100.0),
            'soc_end_twin': st, 'soc_end_pybamm': sp}


def bench(tool, battery, n):
    """
    Time n crimps per step with the ideal source and with the pack, interleaved [us].

    The two alternate, so that a machine whose load drifts loads both alike; the figure
    is the median of the n pairs' ratios.
    """
    per = {'ideal': [], 'pack': []}
    for bat in (None, battery):
        run_crimp(tool, CONNECTOR, battery=bat)     # compiled and warm
    for _ in range(n):
        for name, bat in (('ideal', None), ('pack', battery)):
            s, _ = run_crimp(tool, CONNECTOR, battery=bat)
            per[name].append(s.wall_time_s / s.steps * 1e6)
    out = {name: {'us_per_step_median': float(np.median(v)),
                  'us_per_step_min': float(np.min(v)), 'runs': n} for name, v in per.items()}
    ratios = np.array(per['pack']) / np.array(per['ideal'])
    out['pack_over_ideal_pct'] = float((np.median(ratios) - 1.0) * 100.0)
    out['load_average'] = os.getloadavg()[0]
    return out


DOC_JSON = os.path.join(ROOT, 'docs', 'pack.json')
DOC_MD = os.path.join(ROOT, 'docs', 'pack.md')
BEGIN = '<!-- BEGIN GENERATED by scripts/pack_study.py --doc -->'
END = '<!-- END GENERATED -->'


def doc_lines(figs):
    """Return the generated section of docs/pack.md from the figures (``main``'s JSON)."""
    i, p, pa = figs['ideal'], figs['pack'], figs['paper']
    lines = [
        'The as-is crimp (750 MCM splice), %s at SoC %.2f and %.0f degC (its paper state: '
        'open-circuit %.2f V, pack resistance %.4f ohm, motor and drive %.4f ohm):'
        % (p['pack'], p['soc'], p['temperature_c'], p['open_circuit_v'],
           p['pack_resistance_ohm'], p['motor_resistance_ohm']),
        '',
        '| | paper | ideal 18 V, Eq. 5 (`paper`) | pack in the loop |',
        '|---|---|---|---|',
        '| crimp time [s] | %.1f | %.3f | %.3f |'
        % (pa['crimp_time_s'], i['crimp_time_s'], p['crimp_time_s']),
        '| energy at the tool [J] | %.0f | %.1f | %.1f |'
        % (pa['energy_j'], i['energy_j'], p['energy_at_tool_j']),
        '| energy from the cells [J] | | | %.1f |' % p['energy_from_cells_j'],
        '| pack heat: R0 / RC / contacts [J] | | | %.1f / %.1f / %.1f |'
        % (p['heat_r0_j'], p['heat_rc_j'], p['heat_contact_j']),
        '| energy left in the RC pairs [J] | | | %.1f |' % p['rc_stored_j'],
        '| pack books residual (chemical less the terminals, heat and store) | | | %.2g %% |'
        % p['residual_pct'],
        '| whole chain: chemical less pack and every item of the tool budget (without the '
        'ball impacts) | | | %+.4f %% (%+.4f %%) |'
        % (p['closure_with_tool_pct'], p['closure_with_tool_without_impacts_pct']),
        '| check-valve ball impacts (in the tool budget) [mJ], landings | | %.2f, %d '
        '| %.2f, %d |' % (i['ball_impacts_j'] * 1e3, i['ball_landings'],
                          p['ball_impacts_j'] * 1e3, p['ball_landings']),
        '| tool budget closure (sum / electrical - 1): with the impacts (without) | | '
        '%+.4f %% (%+.4f %%) | %+.4f %% (%+.4f %%) |'
        % (i['budget_closure_pct'], i['budget_closure_without_impacts_pct'],
           p['budget_closure_pct'], p['budget_closure_without_impacts_pct']),
        '| minimum terminal voltage [V] (after the first %.1f s) | | %.2f | %.2f (%.2f) |'
        % (STARTUP_S, i['min_terminal_v'], p['min_terminal_v'],
           p['min_terminal_after_startup_v']),
        '| published current: peak (after %.1f s) [A] | | %.1f (%.1f) | %.1f (%.1f) |'
        % (STARTUP_S, i['current']['peak_a'], i['current']['peak_after_startup_a'],
           p['current']['peak_a'], p['current']['peak_after_startup_a']),
        '| published current: RMS / mean while on [A] | | %.1f / %.1f | %.1f / %.1f |'
        % (i['current']['rms_a'], i['current']['mean_a'], p['current']['rms_a'],
           p['current']['mean_a']),
        '| charge drawn [A s], SoC after | | | %.1f, %.4f |' % (p['charge_a_s'], p['soc_end']),
        '| integrator steps | | %d | %d |' % (i['steps'], p['steps']),
    ]
    oracles = [(key, title) for key, title in (
        ('oracle_crimp', 'the current of the as-is crimp (%s)' % p['pack']),
        ('oracle_fifty', 'fifty crimps with %.0f s rests (%s, from SoC %.2f, blocks of '
         '%.2f s)' % (REST_S, FIFTY_PACK, FIFTY_SOC, COARSE_S))) if key in figs]
    if oracles:
        lines += ['', 'PyBaMM `equivalent_circuit.Thevenin` with the same cell (bounds: '
                  '0.5 % RMS, 1 % max, heat 2 %):', '',
                  '| profile | points | RMS voltage error | max voltage error | heat twin / '
                  'PyBaMM | heat error |', '|---|---|---|---|---|---|']
    for key, title in oracles:
        o = figs[key]
        lines.append('| %s | %d | %.2g %% | %.2g %% | %.2f / %.2f J | %+.2g %% |'
                     % (title, o['points'], o['rms_pct'], o['max_pct'], o['heat_twin_j'],
                        o['heat_pybamm_j'], o['heat_pct']))
    if 'bench' in figs:
        b = figs['bench']
        lines += ['', 'Cost per integrator step, %d crimps each, interleaved (one machine at '
                  'load average %.1f, at the time of the run): median ideal %.2f us, pack '
                  '%.2f us; the median of the ratios of the pairs %+.1f %%.'
                  % (b['ideal']['runs'], b['load_average'], b['ideal']['us_per_step_median'],
                     b['pack']['us_per_step_median'], b['pack_over_ideal_pct'])]
    return lines


def write_doc(figs):
    """Write docs/pack.json and the generated section of docs/pack.md."""
    write_study_doc(figs, doc_lines(figs), doc_json=DOC_JSON, doc_md=DOC_MD, begin=BEGIN,
                    end=END)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--pack', default=DEFAULT_PACK, help='pack name or file (default %(default)s)')
    ap.add_argument('--no-pybamm', action='store_true', help='leave the PyBaMM oracle out')
    ap.add_argument('--bench', type=int, default=0, metavar='N',
                    help='time N crimps with and without the pack')
    ap.add_argument('--json', help='write the figures to this file')
    ap.add_argument('--doc', action='store_true',
                    help='write docs/pack.json and docs/pack.md (with the oracle, --bench 9)')
    args = ap.parse_args(argv)
    if args.doc:
        args.no_pybamm, args.bench = False, args.bench or 9
    tool = load_tool()
    battery = load_pack(args.pack)
    figs, res = crimp_figures(tool, battery)
    if not args.no_pybamm:
        t, i = crimp_profile(res)
        start = time.perf_counter()
        figs['oracle_crimp'] = oracle(battery, t, i)
        figs['oracle_crimp']['wall_s'] = time.perf_counter() - start
        full = load_pack(FIFTY_PACK, soc=FIFTY_SOC)
        t50, i50 = fifty_crimps(t, i)
        start = time.perf_counter()
        figs['oracle_fifty'] = oracle(full, t50, i50, FIFTY_DT_S)
        figs['oracle_fifty']['pack'] = full.name
        figs['oracle_fifty']['wall_s'] = time.perf_counter() - start
    if args.bench:
        figs['bench'] = bench(tool, battery, args.bench)
    print(json.dumps(figs, indent=1, sort_keys=True))
    if args.json:
        write_json(args.json, figs)
    if args.doc:
        write_doc(figs)
    return 0


if __name__ == '__main__':
    sys.exit(main())
