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

"""Validation reports: Markdown and JSON tables (the paper's Table 1) and a Figs. 14-15 plot."""

import json
import math

import numpy as np

from .compare import TWIN_GAP_FACTOR

PAPER_TABLE_1 = (
    ('Position', '1.717 mm', '4.77%', '1.194 mm'),
    ('Energy', '199 J', '7.59%', '58.5 J'),
)


def num_text(v, unit=''):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return '-'
    mag = abs(v)
    digits = 4 if mag < 1 else 3 if mag < 10 else 2 if mag < 100 else 1
    return ('%.*f %s' % (digits, v, unit)).strip()


def pct_text(v):
    return '-' if v is None or not math.isfinite(v) else '%.2f%%' % v


def _limit(v):
    return '-' if v is None else '%g%%' % v


def table(cmp):
    """Return the Table 1 columns as Markdown lines."""
    lines = ['| Signal | Topic | Samples | NaN excluded | Twin gaps | Max error | Max % error '
             '| RMS(error) | RMS % | Full scale | Limit max % | Limit RMS % | Result |',
             '|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|']
    for s in cmp.signals:
        lines.append('| %s%s | `%s` | %d | %d | %d | %s | %s | %s | %s | %s | %s | %s | %s |' % (
            s.label, ' (derived)' if s.derived else '', s.topic, s.samples, s.nan_excluded,
            s.twin_gaps,
            num_text(s.max_error, s.unit), pct_text(s.max_pct), num_text(s.rms_error, s.unit),
            pct_text(s.rms_pct), num_text(s.full_scale, s.unit), _limit(s.limit_max_pct),
            _limit(s.limit_rms_pct), 'within' if s.passed else '**EXCEEDED**'))
    return lines


def markdown(cmp, title=None):
    """Return the whole report as Markdown text."""
    out = ['# %s' % (title or 'Validation of the twin against `%s`' % cmp.bag), '']
    if cmp.synthetic:
        out += ['> **Synthetic recording**: this bag was generated from the model through '
                'emulated instruments, it is not measured data.', '']
    out += [
        '- Bag: `%s` (%s)%s' % (cmp.bag, cmp.storage,
                                '; ' + cmp.bag_note if cmp.bag_note else ''),
        '- Twin: %s, connector `%s`, overrides: %s' % (
            cmp.twin_source, cmp.connector,
            ', '.join('`%s`' % o for o in cmp.overrides) or 'none'),
        '- Inputs: trigger from `%s` (press at %.3f s after the first sample), voltage %s'
        % (cmp.trigger_topic, cmp.trigger_edge_s, cmp.voltage_source),
        '- Alignment: both time axes start at their own trigger rising edge; the model ran '
        'from rest %.3f s before the press, %.3f s of model time in %.2f s wall time'
        % (cmp.lead_s, cmp.model_time_s, cmp.wall_time_s),
        '- Twin cutoff: %s after the press' % (
            '%.3f s' % cmp.cutoff_time_s if math.isfinite(cmp.cutoff_time_s) else 'none'),
        "- Error = twin - recorded (as the paper's Fig. 15); max % error and RMS % are "
        "relative to the recorded signal's peak |value| over the compared window (full "
        'scale column); the twin is interpolated onto the recorded sample times.',
    ]
    if cmp.conditions:
        out.append('- Conditions: %s' % cmp.conditions)
    if any(cmp.input_nan.values()):
        out.append('- NaN input samples excluded: %s' % ', '.join(
            '`%s` %d' % kv for kv in sorted(cmp.input_nan.items()) if kv[1]))
    if cmp.missing:
        out.append('- Not recorded (not compared): %s' % ', '.join(cmp.missing))
    for s in cmp.signals:
        if s.derived:
            out.append('- %s: %s' % (s.label, s.derived))
    gaps = ['%s %d' % (s.name, s.twin_gaps) for s in cmp.signals if s.twin_gaps]
    if gaps:
        out.append("- Recorded samples not compared because the twin's stream had a gap there "
                   '(neighbouring twin samples over %g typical spacings apart, not '
                   'interpolated across): %s' % (TWIN_GAP_FACTOR, ', '.join(gaps)))
    out += ['', *table(cmp), '',
            'Result: **%s**' % ('all signals within their limits' if cmp.passed
                                else 'limits exceeded: ' + ', '.join(
                                    s.name for s in cmp.signals if not s.passed)),
            '', "For reference, the paper's Table 1 (model vs. the real tool):", '',
            '| Model Output | Max error | Max% error | RMS(error) |', '|---|---:|---:|---:|']
    out += ['| %s | %s | %s | %s |' % row for row in PAPER_TABLE_1]
    return '\n'.join(out) + '\n'


def to_json(cmp):
    return json.dumps(cmp.as_dict(), indent=2, sort_keys=True) + '\n'


# samples per line drawn: far more than a panel's pixels (4.2 in at 90 dpi, 378 px wide)
PLOT_BUCKETS = 2000


def envelope(t, y, buckets=PLOT_BUCKETS):
    """
    Thin a line to what a plot of it shows.

    Per one of ``buckets`` runs of samples: its first sample, its lowest and highest and
    its first NaN (a gap stays a gap), in order.

    A line of a million samples (a flooding publisher) drew through matplotlib in 98 s and
    375 MB; its envelope looks the same at the figure's resolution.
    """
    t, y = np.asarray(t), np.asarray(y, dtype=float)
    n = t.size
    if n <= 4 * buckets:
        return t, y
    edges = np.linspace(0, n, buckets + 1).astype(int)
    keep = [edges[:-1], [n - 1]]
    finite = np.isfinite(y)
    for lo, hi in zip(edges[:-1], edges[1:]):
        ok = np.flatnonzero(finite[lo:hi])
        if ok.size:
            seg = y[lo:hi][ok]
            keep.append([lo + ok[np.argmin(seg)], lo + ok[np.argmax(seg)]])
        if ok.size < hi - lo:
            keep.append([lo + int(np.flatnonzero(~finite[lo:hi])[0])])
    idx = np.unique(np.concatenate([np.asarray(k, dtype=int) for k in keep]))
    return t[idx], y[idx]


def plot(cmp, fh):
    """Overlay (top) and difference (bottom) per signal, like the paper's Figs. 14-15."""
    # matplotlib (slow to import) only when a figure is drawn
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.figure import Figure
    n = len(cmp.signals)
    fig = Figure(figsize=(4.2 * n, 6.0), constrained_layout=True)
    axes = fig.subplots(2, n, squeeze=False, sharex='col')
    for j, s in enumerate(cmp.signals):
        top, bot = axes[0][j], axes[1][j]
        top.plot(*envelope(s.t_s, s.recorded), lw=0.8, color='0.3', label='recorded')
        top.plot(*envelope(s.t_s, s.twin), lw=1.2, color='tab:red', label='twin')
        top.set_title(s.label + (' (derived)' if s.derived else ''))
        top.set_ylabel('%s [%s]' % (s.label, s.unit))
        top.grid(alpha=0.3)
        top.legend(loc='best', fontsize='small')
        bot.plot(*envelope(s.t_s, s.twin - s.recorded), lw=0.8, color='tab:blue')
        bot.axhline(0.0, color='0.5', lw=0.5)
        bot.set_ylabel('twin - recorded [%s]' % s.unit)
        bot.set_xlabel('time since trigger press [s]')
        bot.set_title('max %.2f%%, RMS %s' % (s.max_pct, num_text(s.rms_error, s.unit)),
                      fontsize='small', color='black' if s.passed else 'tab:red')
        bot.grid(alpha=0.3)
    fig.suptitle('%s%s' % (cmp.bag, ' (synthetic recording)' if cmp.synthetic else ''),
                 fontsize='small')
    fig.savefig(fh, format='png', dpi=90)
