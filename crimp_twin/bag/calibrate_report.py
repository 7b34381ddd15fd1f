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

"""Outputs of ``calibrate``: the fitted parameter file, the Markdown report, the overlay."""

import copy
import math

import yaml

from .report import envelope, pct_text


def _entry(doc, key):
    node = doc
    for part in key.split('.'):
        node = node[part]
    return node


def params_yaml(doc, table, ties, bags, source):
    """Return the complete parameter file: fitted entries with provenance and interval."""
    doc = copy.deepcopy(doc)
    where = ', '.join(bags)
    for key, row in table.items():
        entry = _entry(doc, key)
        lo, hi = row['ci95']
        entry['value'] = float('%.6g' % row['value'])
        entry['provenance'] = ('fitted: calibrate to %s (95 %% interval %.4g to %.4g %s%s)'
                               % (where, lo, hi, entry.get('unit', ''),
                                  '; at its bound' if row['at_bound'] else ''))
    for dst, src in ties:
        entry = _entry(doc, dst)
        entry['value'] = _entry(doc, src)['value']
        entry['provenance'] = ('derived: equal to %s in SI (an ideal machine), which '
                               'calibrate fits' % src)
    head = ('# Tool parameters fitted by `calibrate` to %s, starting from %s.\n'
            "# Ready for crimp --params, validate --params and the node's params_file.\n"
            % (where, source))
    return head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=4096,
                                 allow_unicode=True)


def markdown(record):
    """Return the calibration report as Markdown text."""
    out = ['# Calibration of the twin to %s' % ', '.join('`%s`' % b for b in record['bags']),
           '']
    if any(c.get('synthetic') for c in record['after']):
        out += ['> **Synthetic recording** among the bags: generated from a model, not '
                'measured data.', '']
    out += [
        '- Starting parameters: `%s`%s' % (record['params_file'], ''.join(
            ', `--set %s`' % s for s in record['overrides'])),
        '- Connectors: %s' % ', '.join('`%s`' % c for c in record['connectors']),
        '- Fit: bounded least squares (crimp_twin.calibration) of the recorded signals, '
        'each replayed as `validate` does; both sides smoothed over %g s (the pump-stroke '
        'ripple is not fitted); signal weights: %s' % (
            record['smooth_s'], ', '.join('%s %g' % kv for kv in record['weights'].items())
            or 'all 1'),
        '- %d model evaluations on %d worker(s), fit %.1f s, whole command %.1f s; %s'
        % (record['evaluations'], record['jobs'], record['fit_wall_time_s'],
           record['wall_time_s'], record['status']),
        '',
        '| parameter | start | fitted | 95 % interval | bounds | at bound | pinned by the data |',
        '|---|---|---|---|---|---|---|']
    for key, p in record['parameters'].items():
        out.append('| `%s` | %.5g | %.5g | %.5g to %.5g | %.4g to %.4g | %s | %s |' % (
            key, p['initial'], p['value'], p['ci95'][0], p['ci95'][1], p['bounds'][0],
            p['bounds'][1], '**yes**' if p['at_bound'] else '', 'yes' if p['pinned_by_data']
            else 'no'))
    for dst, src in record['ties'].items():
        out.append('')
        out.append('Tied: `%s` = `%s`.' % (dst, src))
    if record['correlated_pairs']:
        out += ['', 'Posterior correlations above 0.8 (the data fix a combination): ' +
                '; '.join('`%s` / `%s` %+.2f' % t for t in record['correlated_pairs'])]
    out += ['', '## Validate metrics before and after', '',
            '| bag | signal | max % before | after | RMS % before | after | limits '
            '(max / RMS) | result |', '|---|---|---:|---:|---:|---:|---|---|']
    for b, a in zip(record['before'], record['after']):
        for sb, sa in zip(b['signals'], a['signals']):
            lim = '%s / %s' % tuple('-' if v is None else '%g%%' % v
                                    for v in (sa['limit_max_pct'], sa['limit_rms_pct']))
            out.append('| `%s` | %s | %s | %s | %s | %s | %s | %s |' % (
                a['bag'], sa['label'], pct_text(_f(sb['max_pct'])), pct_text(_f(sa['max_pct'])),
                pct_text(_f(sb['rms_pct'])), pct_text(_f(sa['rms_pct'])), lim,
                'within' if sa['passed'] else '**EXCEEDED**'))
    out += ['', 'Fit error (RMS of the smoothed error, %% of full scale, weighted): %s' % (
        '; '.join('`%s` %s' % (bag, ', '.join('%s %.3f -> %.3f' % (
            s, v, record['fit_error_after'][bag][s]) for s, v in sig.items()))
            for bag, sig in record['fit_error_before'].items())), '']
    verdict = []
    if not record['converged']:
        verdict.append('the fit stopped at the evaluation cap before converging (--max-evals)')
    if not record['improved']:
        verdict.append('the fit did not improve the error')
    if not record['passed']:
        verdict.append('a validate limit is still exceeded: ' + ', '.join(
            '%s (%s)' % (s['name'], a['bag']) for a in record['after'] for s in a['signals']
            if not s['passed']))
    stuck = [k for k, p in record['parameters'].items() if p['at_bound']]
    if stuck:
        verdict.append('at a bound (the data want it outside the declared range): ' +
                       ', '.join('`%s`' % k for k in stuck))
    out.append('Result: **%s**' % ('; '.join(verdict) if verdict else
                                   'converged, every signal within its limits'))
    out.append('')
    return '\n'.join(out)


def _f(v):
    return math.inf if v is None else v


def plot(before, after, fh):
    """Plot recorded, twin before and twin after the fit per bag and signal (Fig. 14)."""
    # matplotlib (slow to import) only when a figure is drawn
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.figure import Figure
    n = max(len(c.signals) for c in after)
    fig = Figure(figsize=(4.2 * n, 3.2 * len(after)), constrained_layout=True)
    axes = fig.subplots(len(after), n, squeeze=False)
    for i, (b, a) in enumerate(zip(before, after)):
        for j in range(n):
            ax = axes[i][j]
            if j >= len(a.signals):
                ax.set_visible(False)
                continue
            sb, sa = b.signals[j], a.signals[j]
            # each line as validate's plot draws it: its min/max envelope (a line of 10**6
            # points cost matplotlib hundreds of MB, issue 29)
            ax.plot(*envelope(sa.t_s, sa.recorded), lw=0.8, color='0.3', label='recorded')
            ax.plot(*envelope(sb.t_s, sb.twin), lw=1.0, color='tab:blue', ls='--',
                    label='twin before (max %.1f%%)' % sb.max_pct)
            ax.plot(*envelope(sa.t_s, sa.twin), lw=1.0, color='tab:red',
                    label='twin fitted (max %.1f%%)' % sa.max_pct)
            ax.set_title('%s: %s' % (a.bag.rstrip('/').split('/')[-1], sa.label),
                         fontsize='small')
            ax.set_ylabel('%s [%s]' % (sa.label, sa.unit))
            ax.set_xlabel('time since trigger press [s]')
            ax.grid(alpha=0.3)
            ax.legend(loc='best', fontsize='x-small')
    fig.savefig(fh, format='png', dpi=80)


__all__ = ['markdown', 'params_yaml', 'plot']
