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
How much the design-study verdict depends on the connector force law's exponent.

The packaged calibration (scripts/calibrate.py) puts the exponent n of the 750 MCM
splice's power law F = F_rated ((x - x_c) / travel)^n at 1.04, against a lower bound of
1: a nearly linear force rise, which maximises the work on the connector for the rated
force.  Crimp loads are generally progressive (n = 2-3).  This script refits the tool as
it is with n held at each of EXPONENTS, every other free parameter, tie, prior, bound
and target as in scripts/calibrate.py, and then reruns the design study (the recommended
design and Table 2, under each reading of crimp_twin.sweep.READINGS) for each fit, with
the energy budget of the as-is and the recommended crimp.  The fits take long (about
three minutes each on an idle machine, two processes): they are kept in the output and
reused while what they depend on is unchanged: every value of the parameter file, the
solver's tolerances as the fit replays them (at most crimp_twin.bag.fit.FIT_TOLERANCE, as
a bag fit does: a finite-difference Jacobian needs the integration error well below a
1 % step).  The design studies run at the file's own solver tolerances and are redone
when any value of the file changes.  Run:

    python scripts/exponent_study.py [--stage fit|study|all|check] [--jobs 2] [--refit]

``--stage check`` only says whether each output is current (exit 1 if one is stale).

Writes docs/exponent_study.json (the fits, atomically after each) and
docs/exponent_study_designs.json (their design studies); scripts/make_docs.py turns them
into the exponent section of docs/validation.md.  Not part of ``make test``.
"""

import argparse
import hashlib
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from crimp_twin.bag.fit import at_fit_tolerance  # noqa: E402, I100
from crimp_twin.calibration import cost, fit  # noqa: E402
from crimp_twin.config import apply_overrides, DEFAULT_CONNECTOR, read_yaml  # noqa: E402

sys.path.insert(0, os.path.join(ROOT, 'scripts'))
import calibrate  # noqa: E402, I100

EXPONENT_KEY = 'connectors.%s.exponent' % DEFAULT_CONNECTOR
EXPONENTS = (1.0, 2.0, 3.0)
OUT = os.path.join(ROOT, 'docs', 'exponent_study.json')            # the fits
STUDY_OUT = os.path.join(ROOT, 'docs', 'exponent_study_designs.json')  # their design studies


def params_digest(doc):
    """SHA-256 of every parameter value of ``doc`` (the design studies depend on them all)."""
    values = []

    def walk(node, where):
        if isinstance(node, dict) and 'value' in node and 'unit' in node:
            values.append((where, node['value']))
        elif isinstance(node, dict):
            for key in sorted(node):
                walk(node[key], '%s.%s' % (where, key))

    walk(doc, '')
    return hashlib.sha256(json.dumps(values).encode('utf-8')).hexdigest()


def fit_digest(doc):
    """SHA-256 of the values a fit runs with: ``doc`` at the fit's solver tolerance."""
    return params_digest(at_fit_tolerance(doc))


def _load(path=OUT):
    if not os.path.exists(path):
        return {}
    with open(path, encoding='utf-8') as fh:
        return json.load(fh)


def _save(record, path=OUT):
    tmp = path + '.part'
    with open(tmp, 'w', encoding='utf-8') as fh:
        json.dump(record, fh, indent=1, default=float)
        fh.write('\n')
    os.replace(tmp, path)


def fit_exponent(doc, exponent, *, jobs, max_evals):
    """Refit ``doc`` as scripts/calibrate.py does, with the exponent held at ``exponent``."""
    held = at_fit_tolerance(apply_overrides(doc, [(EXPONENT_KEY, float(exponent))]))
    keys = tuple(k for k in calibrate.FIT if k != EXPONENT_KEY)
    prob = calibrate.problem(held, keys)
    res = fit(prob, jobs=jobs, max_nfev=max_evals, progress=sys.stderr)
    table = res.parameter_table()
    overrides = {k: v['value'] for k, v in table.items()}
    overrides.update({dst: overrides[src] for dst, src in calibrate.TIES})
    overrides[EXPONENT_KEY] = float(exponent)
    return {
        'exponent': float(exponent),
        'overrides': overrides,
        'parameters': table,
        'residuals': dict(zip(prob.residual_names, map(float, res.residuals))),
        'figures': {k: v for k, v in res.info.items() if isinstance(v, float)},
        'cost': cost(res.residuals), 'evaluations': res.evaluations, 'status': res.status,
        'converged': res.converged, 'wall_time_s': res.wall_time_s,
    }


def run_fits(record, doc, *, jobs, max_evals, refit, exponents=EXPONENTS):
    """Fit each exponent not yet fitted; after each, merge it into OUT (atomically)."""
    digest = fit_digest(doc)
    for n in exponents:
        key = '%g' % n
        done = _load()
        if done.get('params_sha256') == digest and key in done.get('fits', {}) and not refit:
            continue
        sys.stderr.write('exponent %g: fitting\n' % n)
        entry = fit_exponent(doc, n, jobs=jobs, max_evals=max_evals)
        out = _load()  # another run may have fitted other exponents meanwhile
        if out.get('params_sha256') != digest:
            out = {'params_sha256': digest}
        out['max_evals'] = max_evals
        out.setdefault('fits', {})[key] = entry
        _save(out)
    record.clear()
    record.update(_load())
    return record


def design_study(doc, *, jobs):
    """Return the as-is figures and the design study of every reading for a fitted ``doc``."""
    from crimp_twin.paper import measure, rows
    measured = measure(doc, reading='physical', jobs=jobs)
    keep = ('recommended_energy_j', 'recommended_crimp_time_s', 'recommended_energy_saving_pct',
            'sim8_mean_motor_torque_nm', 'table2_energy_falls', 'table2_time_falls',
            'recommended_energy_budget')
    return {
        'as_is': {k: v for k, v in measured.items() if isinstance(v, float)},
        'as_is_energy_budget': measured['context']['as_is_energy_budget'],
        'readings': {r: dict({k: m[k] for k in keep}, table2={
            row['name']: {'energy_j': row.get('energy_j'), 'crimp_time_s': row.get('crimp_time_s'),
                          'completed': row.get('completed'), 'error': row.get('error')}
            for row in m['table2_rows']}) for r, m in measured['readings'].items()},
        'rows': [{k: r[k] for k in ('key', 'twin', 'within', 'verdict')} for r in rows(measured)],
    }


def run_study(record, doc, *, jobs, redo=False):
    """Run the design study of every fit not yet studied; write STUDY_OUT after each."""
    if record.get('params_sha256') != fit_digest(doc):
        raise SystemExit('docs/exponent_study.json: the fits are of another parameter file; '
                         'run --stage fit (or all) first')
    digest = params_digest(doc)
    for key, entry in sorted(record.get('fits', {}).items(), key=lambda kv: float(kv[0])):
        done = _load(STUDY_OUT)
        done = done.get('study', {}) if done.get('params_sha256') == digest else {}
        if key in done and done[key].get('overrides') == entry['overrides'] and not redo:
            continue
        sys.stderr.write('exponent %s: design study\n' % key)
        fitted = apply_overrides(doc, sorted(entry['overrides'].items()))
        result = dict(design_study(fitted, jobs=jobs), overrides=entry['overrides'])
        out = _load(STUDY_OUT)  # another run may have added exponents meanwhile
        if out.get('params_sha256') != digest:
            out = {'params_sha256': digest}
        out['fits_sha256'] = record['params_sha256']
        out.setdefault('study', {})[key] = result
        _save(out, STUDY_OUT)
    return record


def stale(record, doc):
    """Return what is out of date: [(output, reason)], empty when both are current."""
    fits, study = record, _load(STUDY_OUT)
    out = []
    if fits.get('params_sha256') != fit_digest(doc):
        out.append((OUT, 'the fits are of another parameter file (--stage fit)'))
    missing = [k for k in fits.get('fits', {}) if k not in study.get('study', {})
               or study['study'][k].get('overrides') != fits['fits'][k]['overrides']]
    if study.get('params_sha256') != params_digest(doc):
        out.append((STUDY_OUT, 'the design studies are of another parameter file '
                    '(--stage study)'))
    elif missing:
        out.append((STUDY_OUT, 'exponents %s not studied with their fits (--stage study)'
                    % ', '.join(sorted(missing, key=float))))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--stage', choices=('fit', 'study', 'all', 'check'), default='all')
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--max-evals', type=int, default=25,
                    help='least-squares iterations per fit (as scripts/calibrate.py)')
    ap.add_argument('--refit', action='store_true', help='fit again even where a fit exists')
    ap.add_argument('--exponents', type=float, nargs='+', default=list(EXPONENTS),
                    help='exponents to hold (default: %(default)s)')
    args = ap.parse_args(argv)
    doc = read_yaml(calibrate.PARAMS_FILE)
    record = _load()
    if args.stage == 'check':
        problems = stale(record, doc)
        for path, why in problems:
            print('%s: %s' % (os.path.relpath(path, ROOT), why))
        if not problems:
            print('docs/exponent_study*.json are current')
        return 1 if problems else 0
    if args.stage in ('fit', 'all'):
        run_fits(record, doc, jobs=args.jobs, max_evals=args.max_evals, refit=args.refit,
                 exponents=args.exponents)
    if args.stage in ('study', 'all'):
        run_study(record, doc, jobs=args.jobs, redo=args.refit)
    return 0


if __name__ == '__main__':
    sys.exit(main())
