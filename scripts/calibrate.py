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
Calibrate the M18 file against every number the paper publishes for the tool as it is.

Targets: crimp_twin.paper, role 'fitted' (the as-is crimp: 2625 J, 11.4 s, 110 kN,
~36 mm, 0.09 N m; the rigs: closed-volume cam torque at 140 and 420 bar and its ripple
ratio, the cylinder test's 4 s transition and its no-load pressure), each residual in
units of its tolerance.  The other Table 2 designs are predictions, never inputs.
Free parameters: FIT below, each within the ``bounds`` its YAML entry declares (with the
``basis`` for them); the torque constant is tied to the back-EMF constant (an ideal
machine in SI).  A weak prior pulls each parameter to its assumed value.  Run:

    python scripts/calibrate.py [--write] [--jobs 2] [--max-evals N]

``--write`` stores the fitted values in config/m18_force_logic_12t.yaml (provenance
"fitted: ...") and writes docs/calibration.json (the fit, the sensitivities and the
posterior correlations; docs/calibration.md is generated from it by make_docs).
"""

import argparse
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from crimp_twin.calibration import cost, fit, free_parameters, Problem  # noqa: E402, I100
from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR, DEFAULT_TOOL_FILE  # noqa: E402
from crimp_twin.config import read_yaml  # noqa: E402
from crimp_twin.paper import CALIBRATION_KEYS, calibration_residuals  # noqa: E402

PARAMS_FILE = os.path.join(ROOT, 'config', DEFAULT_TOOL_FILE)
FIT = (
    'motor.resistance_ohm',
    'motor.back_emf_v_s_per_rad',
    'motor.current_slope_a_per_n_m',
    'motor.current_offset_a',
    'pump.eccentric_m',
    'pump.piston_damping_per_circumference_n_s_per_m2',
    'pump.seal_coulomb_friction_per_circumference_n_per_m',
    'pump.seal_pressure_friction_per_circumference_m',
    'pump.leakage_conductance_per_circumference_m2_per_pa_s',
    'fluid.air_fraction',
    'cylinder.stroke_m',
    'connectors.%s.contact_position_m' % CONNECTOR,
    'connectors.%s.travel_to_rated_m' % CONNECTOR,
    'connectors.%s.exponent' % CONNECTOR,
)
TIES = (('motor.torque_constant_n_m_per_a', 'motor.back_emf_v_s_per_rad'),)
NOTE = 'scripts/calibrate.py, to the paper as-is crimp, closed-volume and cylinder tests'


def _write_yaml(path, fitted, note, kind='fitted'):
    """Replace value and provenance of each fitted entry in place, keeping the layout."""
    with open(path, 'r', encoding='utf-8') as fh:
        text = fh.read()
    for key, value in fitted.items():
        parts = key.split('.')
        leaf = parts[-1]
        pos = 0
        for part in parts[:-1]:
            m = re.compile(r'^\s*%s:\s*$' % re.escape(part), re.M).search(text, pos)
            if not m:
                raise SystemExit('cannot find %s in %s' % (part, path))
            pos = m.end()
        pat = re.compile(r'^(\s*%s: \{value: )([^,]+)(, unit: [^,]+, provenance: )"[^"]*"'
                         % re.escape(leaf), re.M)
        m = pat.search(text, pos)
        if not m:
            raise SystemExit('cannot find %s in %s' % (key, path))
        new = '%s%.6g%s"%s: %s"' % (m.group(1), value, m.group(3), kind, note)
        text = text[:m.start()] + new + text[m.end():]
    tmp = path + '.tmp'
    with open(tmp, 'w', encoding='utf-8') as fh:
        fh.write(text)
    os.replace(tmp, path)


def problem(doc, keys=FIT):
    return Problem(doc=doc, free=tuple(free_parameters(doc, keys)),
                   residual_fn=calibration_residuals, residual_names=CALIBRATION_KEYS,
                   ties=TIES)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--write', action='store_true', help='store the fit in the YAML')
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--max-evals', type=int, default=25, help='least-squares iterations')
    args = ap.parse_args(argv)
    doc = read_yaml(PARAMS_FILE)
    prob = problem(doc)
    res = fit(prob, jobs=args.jobs, max_nfev=args.max_evals, progress=sys.stderr)
    table = res.parameter_table()
    record = {
        'residual_unit': 'tolerances of the published value (crimp_twin.paper)',
        'prior_weight': prob.prior_weight,
        'parameters': table,
        'ties': dict(TIES),
        'residuals_start': dict(zip(CALIBRATION_KEYS, map(float, res.start_residuals))),
        'residuals': dict(zip(CALIBRATION_KEYS, map(float, res.residuals))),
        'figures_start': {k: v for k, v in res.start_info.items() if isinstance(v, float)},
        'figures': {k: v for k, v in res.info.items() if isinstance(v, float)},
        'cost_start': cost(res.start_residuals), 'cost': cost(res.residuals),
        'sensitivities': res.sensitivities(),
        'correlated_pairs': res.correlations(0.7),
        'evaluations': res.evaluations, 'status': res.status,
        'wall_time_s': res.wall_time_s,
    }
    print(json.dumps(record, indent=1, default=float))
    if args.write:
        _write_yaml(PARAMS_FILE, {k: v['value'] for k, v in table.items()}, NOTE)
        tied = {dst: table[src]['value'] for dst, src in TIES}
        _write_yaml(PARAMS_FILE, tied, 'equal to %s in SI (an ideal machine), which '
                    'scripts/calibrate.py fits' % TIES[0][1], kind='derived')
        out = os.path.join(ROOT, 'docs', 'calibration.json')
        with open(out + '.tmp', 'w', encoding='utf-8') as fh:
            json.dump(record, fh, indent=1, default=float)
            fh.write('\n')
        os.replace(out + '.tmp', out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
