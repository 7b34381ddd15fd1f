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
Fit the free parameters of the M18 file to the paper's crimp figures (scipy.optimize).

Targets (paper, Conclusion and Table 2): the as-is tool on the 750 MCM copper splice uses
2625 J in 11.4 s; the recommended design (gear ratio 25, efficiency 0.90, piston
10.287 mm) uses 1850 J in 10.4 s; the low-to-high pressure transition of the crimp is
near 4 s.  Free parameters, each within physically plausible bounds (docs/calibration.md):
motor winding resistance, piston damping per unit circumference, current offset i_o,
cam eccentric and the die-contact position of the splice.  Run:

    python scripts/calibrate.py [--write]

``--write`` stores the fitted values in config/m18_force_logic_12t.yaml with provenance
"fitted: ..." and writes docs/calibration.json.
"""

import argparse
import json
import os
import re
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from crimp_twin.config import apply_overrides, read_yaml  # noqa: E402, I100
from crimp_twin.model.crimp import run_crimp  # noqa: E402
from crimp_twin.model.params import ToolParams  # noqa: E402
import numpy as np  # noqa: E402, I100
from scipy.optimize import least_squares  # noqa: E402

PARAMS_FILE = os.path.join(ROOT, 'config', 'm18_force_logic_12t.yaml')
CONNECTOR = '750mcm_cu_splice'
RECOMMENDED = [('gear.ratio', 25.0), ('gear.efficiency', 0.90),
               ('pump.piston_diameter_m', 10.287e-3)]

TARGETS = {
    'as_is_energy_j': 2625.0,
    'as_is_crimp_time_s': 11.4,
    'recommended_energy_j': 1850.0,
    'recommended_crimp_time_s': 10.4,
    'as_is_transition_time_s': 4.0,
}
WEIGHTS = {'as_is_transition_time_s': 0.5}

# (dotted path, lower bound, upper bound): bounds are the plausible physical range
FREE = [
    ('motor.resistance_ohm', 0.05, 0.6),
    ('pump.piston_damping_per_circumference_n_s_per_m2', 1000.0, 60000.0),
    ('motor.current_offset_a', 0.3, 6.0),
    ('pump.eccentric_m', 2.0e-3, 5.0e-3),
    ('connectors.750mcm_cu_splice.contact_position_m', 0.004, 0.024),
]


def evaluate(doc, values):
    """Run both designs with ``values`` for the free parameters; return the figures."""
    base = apply_overrides(doc, list(zip([f[0] for f in FREE], values)))
    tool = ToolParams.from_mapping(base)
    rec = ToolParams.from_mapping(apply_overrides(base, RECOMMENDED))
    a, _ = run_crimp(tool, CONNECTOR)
    b, _ = run_crimp(rec, CONNECTOR)
    return {
        'as_is_energy_j': a.energy_j, 'as_is_crimp_time_s': a.crimp_time_s,
        'recommended_energy_j': b.energy_j, 'recommended_crimp_time_s': b.crimp_time_s,
        'as_is_transition_time_s': a.transition_time_s,
        'as_is_completed': a.completed, 'recommended_completed': b.completed,
        'as_is_losses_j': a.losses_j, 'recommended_losses_j': b.losses_j,
        'as_is_mean_torque_nm': a.mean_motor_torque_nm,
        'recommended_mean_torque_nm': b.mean_motor_torque_nm,
    }


def residuals(values, doc):
    fig = evaluate(doc, values)
    return np.array([WEIGHTS.get(k, 1.0) * (fig[k] - v) / v for k, v in TARGETS.items()])


def _write_yaml(path, fitted, note):
    """Replace value and provenance of each fitted entry in place, keeping the layout."""
    with open(path, 'r', encoding='utf-8') as fh:
        text = fh.read()
    for key, value in fitted.items():
        parts = key.split('.')
        leaf = parts[-1]
        # locate the section (and sub-section) in order, then the leaf line after it
        pos = 0
        for part in parts[:-1]:
            m = re.compile(r'^\s*%s:\s*$' % re.escape(part), re.M).search(text, pos)
            if not m:
                raise SystemExit('cannot find %s in %s' % (part, path))
            pos = m.end()
        pat = re.compile(r'^(\s*%s: \{value: )([^,]+)(, unit: [^,]+, provenance: )"[^"]*"\}'
                         % re.escape(leaf), re.M)
        m = pat.search(text, pos)
        if not m:
            raise SystemExit('cannot find %s in %s' % (key, path))
        new = '%s%.6g%s"fitted: %s"}' % (m.group(1), value, m.group(3), note)
        text = text[:m.start()] + new + text[m.end():]
    tmp = path + '.tmp'
    with open(tmp, 'w', encoding='utf-8') as fh:
        fh.write(text)
    os.replace(tmp, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--write', action='store_true', help='store the fit in the YAML')
    ap.add_argument('--max-evals', type=int, default=60)
    args = ap.parse_args(argv)
    doc = read_yaml(PARAMS_FILE)
    x0 = []
    for key, lo, hi in FREE:
        node = doc
        for part in key.split('.'):
            node = node[part]
        x0.append(min(max(float(node['value']), lo), hi))
    lo = np.array([f[1] for f in FREE])
    hi = np.array([f[2] for f in FREE])
    start = time.perf_counter()
    fit = least_squares(residuals, np.array(x0), args=(doc,), bounds=(lo, hi),
                        x_scale=np.array(x0), diff_step=0.02, max_nfev=args.max_evals,
                        method='trf')
    fig = evaluate(doc, fit.x)
    record = {
        'targets': TARGETS, 'weights': WEIGHTS,
        'free_parameters': {k: {'start': s, 'fitted': float(v), 'bounds': [lo_, hi_]}
                            for (k, lo_, hi_), s, v in zip(FREE, x0, fit.x)},
        'result': fig, 'cost': float(fit.cost), 'evaluations': int(fit.nfev),
        'status': fit.message, 'wall_time_s': time.perf_counter() - start,
    }
    print(json.dumps(record, indent=2, default=float))
    if args.write:
        note = ('scripts/calibrate.py, to the paper 2625 J / 11.4 s (as is), '
                '1850 J / 10.4 s (recommended) and 4 s transition')
        _write_yaml(PARAMS_FILE, {k: float(v) for (k, _, _), v in zip(FREE, fit.x)}, note)
        out = os.path.join(ROOT, 'docs', 'calibration.json')
        with open(out + '.tmp', 'w', encoding='utf-8') as fh:
            json.dump(record, fh, indent=2, default=float)
            fh.write('\n')
        os.replace(out + '.tmp', out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
