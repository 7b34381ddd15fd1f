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

"""monitor.csv, monitor.json and trend.png: the monitor's record of a tool, written atomically."""

import csv
import datetime
import io
import json
import math
import os

from ..files import atomic_write
from ..plotting import pyplot

OUTPUTS = ('monitor.csv', 'monitor.json', 'trend.png')


def _num(v, fmt='%.6g'):
    return '' if v is None or (isinstance(v, float) and not math.isfinite(v)) else fmt % v


def _iso(ns):
    return datetime.datetime.fromtimestamp(ns * 1e-9, datetime.timezone.utc).isoformat(
        timespec='milliseconds').replace('+00:00', 'Z')


def csv_text(records):
    """One row per crimp: verdict, reason, features, each parameter with its interval, alarms."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator='\n')
    labels = [p.label for p in records[0].parameters] if records else []
    head = ['crimp', 'source', 'press_time', 'verdict', 'reason', 'cutoff_s', 'press_s',
            'stroke_hz', 'voltage_v', 'winding_c', 'oil_c', 'ram_at_cutoff_mm', 'used',
            'outlier']
    for lab in labels:
        head += ['%s_x' % lab, '%s_ci95_low' % lab, '%s_ci95_high' % lab, '%s_status' % lab,
                 '%s_crimps_left' % lab]
    head += ['state', 'alarms', 'diagnosis', 'wear_alarms']
    w.writerow(head)
    for r in records:
        row = [r.crimp, r.source, _iso(r.press_ns) if r.press_ns > 0 else '', r.verdict,
               r.reason, _num(r.cutoff_s), _num(r.features.get('press_s')),
               _num(r.features.get('stroke_hz')), _num(r.voltage_v, '%.3f'),
               _num(r.winding_c, '%.2f'), _num(r.oil_c, '%.2f'),
               _num(r.ram_at_cutoff_mm, '%.3f'), int(r.used), int(r.outlier)]
        for p in r.parameters:
            row += [_num(p.multiplier, '%.4f'), _num(p.ci95[0], '%.4f'),
                    _num(p.ci95[1], '%.4f'), p.status,
                    _num(p.crimps_left, '%.1f') if math.isfinite(p.crimps_left) else '']
        row += [r.state, ';'.join(r.alarms),
                '' if r.diagnosis is None else r.diagnosis.message, ';'.join(r.wear_alarms)]
        w.writerow(row)
    return buf.getvalue()


def json_text(monitor, records, extra=None):
    wear = {}
    for r in records:
        for p in r.parameters:
            if p.status == 'alarm' and p.label not in wear:
                wear[p.label] = {'first_credible_crimp': p.first_credible_crimp,
                                 'source': next(x.source for x in records
                                                if x.crimp == p.first_credible_crimp)}
    alarms = wear
    if getattr(monitor, 'diagnoser', None) is not None:
        # the parts the diagnosis named, each from the crimp it first did (core.Record)
        alarms = {}
        for r in records:
            for label in r.alarms:
                alarms.setdefault(label, {'first_credible_crimp': r.crimp, 'source': r.source})
    last = records[-1] if records else None
    doc = dict(monitor.summary(), crimps=len(records),
               passed=sum(r.verdict == 'pass' for r in records),
               failed={reason: sum(r.reason == reason for r in records)
                       for reason in sorted({r.reason for r in records if r.reason})},
               state=last.state if last else 'cleared', alarms=alarms, wear_alarms=wear,
               wear=[p.as_dict() for p in last.parameters] if last else [],
               records=[r.as_dict() for r in records])
    doc.update(extra or {})
    return json.dumps(doc, indent=1, default=float) + '\n'


def plot(records, fh, title=None, truth=None):
    """Each parameter against crimp number: estimate, 95 % interval, band, alarms, fails."""
    plt = pyplot()
    labels = [p.label for p in records[0].parameters] if records else []
    fig, axes = plt.subplots(len(labels) or 1, 1, figsize=(8, 2.6 * max(len(labels), 1) + 0.6),
                             sharex=True, squeeze=False)
    n = [r.crimp for r in records]
    for i, lab in enumerate(labels):
        ax = axes[i][0]
        m = [r.parameters[i].multiplier for r in records]
        lo = [r.parameters[i].ci95[0] for r in records]
        hi = [r.parameters[i].ci95[1] for r in records]
        ax.fill_between(n, lo, hi, color='C0', alpha=0.25, label='95 % interval')
        ax.plot(n, m, 'C0-', lw=1.5, label='estimate')
        if truth and lab in truth:
            ax.plot(n, truth[lab], 'k:', lw=1.2, label='true (synthetic fleet)')
        band = records[0].parameters[i].band
        for b in band:
            if b is not None:
                ax.axhline(b, color='C3', ls='--', lw=1.0, label='healthy band limit')
        first = records[-1].parameters[i].first_credible_crimp
        if first is not None:
            ax.axvline(first, color='C3', lw=1.5, label='alarm credible (crimp %d)' % first)
        fails = [r.crimp for r in records if r.verdict != 'pass']
        if fails:
            ax.plot(fails, [min(lo) for _ in fails], 'kx', ms=6, label='failed crimp')
        ax.set_ylabel('%s [x baseline]' % lab)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc='upper left')
    axes[-1][0].set_xlabel('crimp since the baseline')
    if title:
        axes[0][0].set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(fh, format='png', dpi=110)
    plt.close(fig)


def write_outputs(out, monitor, records, *, title=None, truth=None, extra=None):
    """Write OUTPUTS into the folder ``out``, each atomically; return their paths."""
    paths = [os.path.join(out, name) for name in OUTPUTS]
    with atomic_write(paths[0]) as fh:
        fh.write(csv_text(records))
    with atomic_write(paths[1]) as fh:
        fh.write(json_text(monitor, records, extra))
    with atomic_write(paths[2], 'wb') as fh:
        plot(records, fh, title=title, truth=truth)
    return paths
