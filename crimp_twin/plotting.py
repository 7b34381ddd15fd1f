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

"""Figures of the offline tools (matplotlib, Agg backend: no screen needed)."""

import math

import numpy as np

from .model.crimp import BUDGET_ITEMS
from .model.states import S, Y
from .paper import PUBLISHED


def pyplot():
    # matplotlib (slow to import) only when a figure is drawn
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def plot_crimp(result, summary, path_or_file, title=None):
    """Write the crimp figure: ram position and energy (Fig. 14), pressures, current."""
    plt = pyplot()
    t = result.t
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    ax = axes[0]
    ax.plot(t, result.x[:, S.X_RAM] * 1e3, color='tab:blue', label='ram position')
    ax.set_ylabel('ram position [mm]', color='tab:blue')
    ax2 = ax.twinx()
    ax2.plot(t, result.x[:, S.ENERGY], color='tab:red', label='energy')
    ax2.set_ylabel('energy [J]', color='tab:red')
    ax.set_title(title or 'crimp: %s, %.1f V' % (summary.connector, summary.voltage_v))
    ax = axes[1]
    ax.plot(t, result.x[:, S.P_PUMP] / 1e5, color='tab:orange', lw=0.6, label='pump')
    ax.plot(t, result.x[:, S.P_CYL] / 1e5, color='tab:green', lw=1.2, label='cylinder')
    ax.set_ylabel('pressure, gauge [bar]')
    ax.set_ylim(-5, max(50.0, 1.1 * float(np.max(result.x[:, S.P_PUMP])) / 1e5))
    ax.legend(loc='upper left')
    ax = axes[2]
    ax.plot(t, result.y[:, Y.CURRENT], color='tab:purple', lw=0.5)
    ax.set_ylabel('motor current [A]')
    ax.set_xlabel('time [s]')
    for a in axes:
        a.grid(True, alpha=0.3)
        if summary.completed and math.isfinite(summary.crimp_time_s):
            a.axvline(summary.crimp_time_s, color='k', ls='--', lw=0.8)
    text = ('%.2f s, %.0f J, %.1f kN at cutoff, %.0f crimps per charge'
            % (summary.crimp_time_s, summary.energy_j, summary.ram_force_at_cutoff_n / 1e3,
               summary.crimps_per_charge))
    if not summary.completed:
        text = 'NOT COMPLETED: ' + summary.reason
    fig.text(0.5, 0.005, text, ha='center', va='bottom')
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    fig.savefig(path_or_file, dpi=110, format='png')
    plt.close(fig)


def plot_sweep(rows, path_or_file, paper_points=()):
    """
    Energy and crimp time against gear ratio (the paper's Figs. 16-17), and the budgets.

    With energy budgets in the rows (full model) a third panel stacks each design's
    budget (crimp_twin.model.crimp.BUDGET_ITEMS), marks its physical lower bound and the
    paper's energy points (the recommended design's 1850 J against its bound).
    """
    plt = pyplot()
    ok = [r for r in rows if r.get('completed')]
    budgets = [r for r in ok if r.get('energy_budget')]
    fig, axes = plt.subplots(1, 3 if budgets else 2, figsize=(19 if budgets else 11, 5.2),
                             gridspec_kw={'width_ratios': [1, 1, 1.3]} if budgets else None)
    ratio = [r['gear_ratio'] for r in ok]
    for ax, key, label in ((axes[0], 'energy_j', 'energy per crimp [J]'),
                           (axes[1], 'crimp_time_s', 'crimp time [s]')):
        ax.plot(ratio, [r[key] for r in ok], 'o-', label='twin')
        bound = [r for r in rows if not r.get('completed') and not r.get('error')]
        if bound:
            ax.plot([r['gear_ratio'] for r in bound], [r[key] for r in bound], '^',
                    color='tab:red', label='twin, no cutoff by the time limit (lower bound)')
        for name, point in paper_points:
            ax.plot(point['gear_ratio'], point[key], 's', ms=9, mfc='none', mew=2,
                    label='paper: %s' % name)
        ax.set_xlabel('gear ratio (piston diameter linked by Eq. 22)')
        ax.set_ylabel(label)
        ax.set_yscale('log')
        ax.grid(True, alpha=0.3)
        ax.legend()
    if budgets:
        plot_budgets(axes[2], budgets, paper_points)
    fig.tight_layout()
    # the budget legend sits right of its panel: keep it inside the image
    fig.savefig(path_or_file, dpi=110, format='png', bbox_inches='tight' if budgets else None)
    plt.close(fig)


def plot_budgets(ax, rows, paper_points=()):
    """Stacked energy budget per design, its lower bound and the paper's energy points."""
    x = np.arange(len(rows))
    cmap = pyplot().get_cmap('tab20')
    bottom = np.zeros(len(rows))
    for i, (key, label) in enumerate(BUDGET_ITEMS):
        vals = np.array([r['energy_budget'][key] for r in rows])
        if key == 'as_computed_slip_j':
            if np.any(vals < 0.0):
                ax.bar(x, vals, 0.7, color='none', edgecolor='k', hatch='//',
                       label='created by the as-computed slip')
            continue
        if np.all(np.abs(vals) < 1e-9):
            continue
        ax.bar(x, vals, 0.7, bottom=bottom, color=cmap(i), label=label.split(' (')[0])
        bottom += vals
    ax.plot(x, [r['energy_j'] for r in rows], 'k.', ms=8, label='electrical energy')
    ax.plot(x, [r['energy_budget']['lower_bound_j'] for r in rows], '_', color='k', ms=26,
            mew=3, label='lower bound (at the cylinder / eta)')
    for name, point in paper_points:
        at = [i for i, r in enumerate(rows)
              if abs(r['gear_ratio'] - point['gear_ratio']) < 1e-6]
        if at:
            ax.plot(at, [point['energy_j']] * len(at), '*', color='tab:red', ms=14, zorder=5,
                    label='paper: %s, %.0f J' % (name, point['energy_j']))
    ax.axhline(0.0, color='k', lw=0.5)
    ax.set_xticks(x)
    ax.set_xticklabels([r['name'].replace('simulation ', 'sim ') for r in rows],
                       rotation=60, ha='right', fontsize=8)
    ax.set_ylabel('energy per crimp [J]')
    ax.set_title('where the energy goes (%s reading)' % rows[0].get('reading', 'physical'),
                 fontsize=10)
    ax.grid(True, axis='y', alpha=0.3)
    ax.legend(fontsize=6, loc='upper left', bbox_to_anchor=(1.01, 1.0))


def _twin_axes(ax, x, left, right, llabel, rlabel, xlabel, styles=('-', '-'), rlegend=None):
    ax.plot(x, left, styles[0], color='tab:blue')
    ax.set_ylabel(llabel, color='tab:blue')
    ax.set_xlabel(xlabel)
    ax2 = ax.twinx()
    ax2.plot(x, right, styles[1], color='tab:red', label=rlegend)
    ax2.set_ylabel(rlabel, color='tab:red')
    ax.grid(True, alpha=0.3)
    return ax2


def plot_rig(result, path_or_file):
    """Write a rig's figure in the layout of the paper's Fig. 7, 8, 9, 10 or 11."""
    plt = pyplot()
    s, d = result.series, result.summary
    fig, ax = plt.subplots(1, 1, figsize=(8, 4.8))
    if result.rig == 'motor-dynamic':
        _twin_axes(ax, s['t_s'], s['speed_rad_s'], s['current_a'], 'motor speed [rad/s]',
                   'current, Eq. 5 [A]', 'time [s]')
        title = 'Fig. 7 rig: motor dynamic response, %s' % d['stop_mode']
    elif result.rig == 'motor-static':
        ax2 = _twin_axes(ax, s['torque_nm'], s['speed_rad_s'], s['current_linear_a'],
                         'motor speed [rad/s]', 'current [A]', 'brake torque [N m]',
                         styles=('o-', 's-'), rlegend='linear model (Eq. 5)')
        ax2.plot(s['torque_nm'], s['current_dynamic_a'], 'x--', color='tab:purple',
                 label='dynamic model (Eqs. 3-4)')
        ax2.legend(loc='lower right')
        title = 'Fig. 8 rig: motor static response'
    elif result.rig == 'pump-closed':
        _twin_axes(ax, np.degrees(s['cam_angle_rad']), s['pump_pressure_bar'],
                   s['cam_torque_nm'], 'pressure [bar]', 'cam torque [N m]',
                   'cam angle [deg]')
        title = ('Fig. 9 rig: closed volume at %.0f bar (%s)'
                 % (d['precharge_pressure_bar'], d['drive']))
    elif result.rig == 'pump-open':
        _twin_axes(ax, s['load_pressure_bar'], s['flow_l_min'], s['volumetric_efficiency'],
                   'delivered flow [L/min]', 'volumetric efficiency', 'load pressure [bar]',
                   styles=('o-', 's--'))
        title = 'Fig. 10 rig: pump open volume response (%s)' % d['drive']
    else:
        _twin_axes(ax, s['t_s'], s['ram_position_mm'], s['cylinder_pressure_bar'],
                   'ram position [mm]', 'cylinder pressure [bar]', 'time [s]')
        title = 'Fig. 11 rig: cylinder extension, no load'
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path_or_file, dpi=110, format='png')
    plt.close(fig)


def plot_front(res, path_or_file):
    """Energy against crimp time: screened designs, the confirmed front, as is, the paper's."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    scr = [r for r in res['screened'] if r.get('completed') and not r.get('error')]
    ok = [r for r in scr if not r.get('violates')]
    bad = [r for r in scr if r.get('violates')]
    ax.plot([r['crimp_time_s'] for r in bad], [r['energy_j'] for r in bad], '.',
            color='0.8', ms=4, label='screened (reduced model), infeasible')
    ax.plot([r['crimp_time_s'] for r in ok], [r['energy_j'] for r in ok], '.',
            color='tab:blue', ms=5, alpha=0.6, label='screened (reduced model), feasible')
    front = res['front']
    if front:
        ax.plot([r['crimp_time_s'] for r in front], [r['energy_j'] for r in front], 'o-',
                color='tab:red', label='Pareto front (full model)')
    best = res['best_energy']
    if best is not None:
        ax.plot(best['crimp_time_s'], best['energy_j'], 'D', ms=10, mfc='none', mew=2,
                color='tab:red', label='best energy (full model)')
    a = res['as_is']
    ax.plot(a['crimp_time_s'], a['energy_j'], 's', ms=9, color='k', label='tool as is')
    p = res['paper_design']
    ax.plot(p['crimp_time_s'], p['energy_j'], '*', ms=16, color='tab:orange',
            label="paper's recommended design (R_GT 25, d_pp 10.287 mm), full model")
    printed = {p.key: p.paper for p in PUBLISHED}
    t_pub, e_pub = printed['recommended_crimp_time_s'], printed['recommended_energy_j']
    ax.plot(t_pub, e_pub, '*', ms=14, mfc='none', mew=1.5, color='tab:orange',
            label="paper's printed figures for it (%g s, %g J)" % (t_pub, e_pub))
    limit = res['constraints']['crimp_time_s']
    ax.axvline(limit, color='k', ls=':', lw=1, label='crimp time limit (as is)')
    ax.set_xlim(0.8 * min(limit, t_pub), 1.6 * limit)
    ax.set_xlabel('crimp time [s]')
    ax.set_ylabel('energy per crimp [J]')
    ax.set_title('Design optimisation, %s: %s' % (
        res['connector'], ', '.join('%s %g-%g' % (v['key'], v['lo'], v['hi'])
                                    for v in res['vary'])), fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path_or_file, dpi=110, format='png')
    plt.close(fig)
