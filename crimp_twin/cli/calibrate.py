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

"""``calibrate BAG [BAG ...]``: fit the twin to a tool from its recorded crimps."""

import argparse
import json
import math
import os
import sys
import time

from .common import EXIT_FAIL, EXIT_OK, positive_float, positive_int, run_main, UsageError
from .validate import (add_mapping_arguments, add_replay_arguments, conditions_of, key_value,
                       limits_and_lead, open_recording)
from ..bag import BagError, calibrate_report as rep, compare as cmp_mod, fit as bag_fit
from ..bag.mapping import mappings
from ..calibration import fit, free_parameters, Problem
from ..config import (apply_overrides, check_connector, DEFAULT_CONNECTOR, default_params_file,
                      parse_override, read_yaml)
from ..files import atomic_write
from ..model.params import ParamError, ToolParams

DESCRIPTION = ("Fit the twin to recorded crimps: drive it with each bag's recorded inputs "
               'exactly as `validate` does and minimise the error of the recorded outputs '
               'over the chosen parameters, within their declared bounds. Writes '
               'DIR/params.yaml (a complete parameter file), calibration.json, .md and .png. '
               'Exit 0: converged and every signal within the validate limits, 1: a limit '
               'still exceeded or no improvement, 2: unusable input.')
PRIOR_WEIGHT = 0.1   # one residual unit (1 % RMS) per ten bound ranges: a weak pull
# Termination: the cost changes by under 0.1 % in a step, or the parameters by 1e-4 of
# their scale: the twin's residuals are noisy at about that level (adaptive steps).
FTOL, XTOL = 1e-3, 1e-4
PINNED_FRACTION = 0.25  # pinned by the data: 95 % interval under this fraction of the bounds


def weight_value(text):
    """``type=`` validator: SIGNAL=W with W a finite number >= 0."""
    name, value = key_value(text)
    try:
        w = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError('--weights %s: expected a number' % text) from None
    if not math.isfinite(w) or w < 0.0:
        raise argparse.ArgumentTypeError('--weights %s: expected a weight >= 0' % text)
    return name, w


def add_arguments(parser):
    parser.add_argument('bags', nargs='+', metavar='BAG',
                        help='rosbag2 bag folders (or .mcap / .db3 files) of one tool')
    parser.add_argument('--out', required=True, metavar='DIR',
                        help='write DIR/params.yaml, calibration.json, .md and .png')
    parser.add_argument('--fit', action='append', default=[], metavar='KEY',
                        help='parameter to fit by its dotted YAML path, repeatable; '
                             "'connectors.{connector}.X' names each bag's connector, "
                             "'connector' its force law (contact, travel, exponent) "
                             '(default: what a crimp recording pins, docs/calibrate_bag.md)')
    parser.add_argument('--params', metavar='FILE',
                        help='starting parameter file (default: the packaged M18 file)')
    parser.add_argument('--connector', action='append', default=[], metavar='NAME',
                        help='application load: one for every bag, or one per bag in order '
                             '(default: %s)' % DEFAULT_CONNECTOR)
    parser.add_argument('--set', action='append', metavar='KEY=VALUE', default=[],
                        help='override a starting parameter by its dotted YAML path')
    add_mapping_arguments(parser)
    parser.add_argument('--weights', action='append', type=weight_value, default=[],
                        metavar='SIGNAL=W',
                        help='weight of a signal in the fit, repeatable (default: 1, and 0 for '
                             'motor_current and pump_pressure: their stroke pulses are not '
                             'fitted)')
    parser.add_argument('--jobs', type=positive_int, default=2,
                        help='model evaluations in parallel (default: %(default)s)')
    parser.add_argument('--max-evals', type=positive_int, default=15, metavar='N',
                        help='least-squares iterations (default: %(default)s)')
    parser.add_argument('--smooth', type=positive_float, default=None, metavar='S',
                        help='Gaussian smoothing of both sides in the fit [s] '
                             '(default: 0.05, below the pump-stroke period)')
    add_replay_arguments(parser)
    parser.add_argument('--quiet', action='store_true', help='no report on stdout')


def _start_document(args):
    path = args.params or default_params_file()
    doc = read_yaml(path)
    if args.set:
        doc = apply_overrides(doc, [parse_override(s) for s in args.set])
    try:
        tool = ToolParams.from_mapping(doc)
    except ParamError as exc:
        raise ParamError('%s: %s' % (path, exc)) from None
    return path, doc, tool


def _connectors(args, n_bags, tool):
    names = args.connector or [DEFAULT_CONNECTOR]
    if len(names) == 1:
        names = names * n_bags
    elif len(names) != n_bags:
        raise UsageError('--connector: give one for all bags or one per bag (%d bags, %d '
                         'connectors)' % (n_bags, len(names)))
    for name in names:
        check_connector(tool, name)
    return names


def prepare(args):
    """Read and check everything (exit 2 on any problem): start doc, objective, keys."""
    lead, limits = limits_and_lead(args)
    for name, _ in args.weights:
        if name not in cmp_mod.SIGNAL_NAMES:
            raise UsageError('--weights %s: unknown signal (signals: %s)'
                             % (name, ', '.join(cmp_mod.SIGNAL_NAMES)))
    path, doc, tool = _start_document(args)
    connectors = _connectors(args, len(args.bags), tool)
    maps = mappings(args)
    weights = bag_fit.DEFAULT_WEIGHTS + tuple(args.weights)
    cases = []
    try:
        for bag, connector in zip(args.bags, connectors):
            rec = open_recording(bag, args, maps, tool.fluid.atmospheric_pressure_pa)
            bag_fit.check_rate(rec, weights, tool.solver.output_period_s)
            cases.append(bag_fit.Case(rec=rec, connector=connector, voltage_v=args.voltage,
                                      lead_s=lead, thresholds=limits,
                                      conditions=conditions_of(rec, args)))
        objective = bag_fit.BagObjective(
            cases=tuple(cases), weights=weights,
            smooth_s=bag_fit.SMOOTH_S if args.smooth is None else args.smooth,
            row_period_s=tool.solver.output_period_s)
        before = bag_fit.check_usable(objective, doc)
    except BagError as exc:
        raise UsageError(str(exc)) from None
    if not objective.rows(before)[1]:
        raise UsageError('--weights: every compared signal has weight 0: nothing to fit')
    keys = bag_fit.expand_keys(args.fit or bag_fit.DEFAULT_FIT, sorted(set(connectors)))
    free = free_parameters(doc, keys)
    return path, doc, objective, free, before


def parameter_rows(result, pinned_fraction=PINNED_FRACTION):
    """Return the fit's parameter table with the pinned verdict of a bag fit."""
    table = result.parameter_table()
    for row in table.values():
        lo, hi = row['bounds']
        row['pinned_by_data'] = bool(row['ci95'][1] - row['ci95'][0]
                                     < pinned_fraction * (hi - lo))
    return table


def metrics(cmp):
    return {s.name: {'max_pct': s.max_pct, 'rms_pct': s.rms_pct, 'passed': s.passed,
                     'limit_max_pct': s.limit_max_pct, 'limit_rms_pct': s.limit_rms_pct}
            for s in cmp.signals}


def body(args):
    started = time.perf_counter()
    params_path, doc, objective, free, before = prepare(args)
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as exc:
        raise UsageError('--out %s: %s' % (args.out, exc.strerror)) from None
    r0, layout, _ = objective.rows(before)
    keys = [p.key for p in free]
    problem = Problem(doc=doc, free=tuple(free), residual_fn=objective,
                      residual_names=tuple('%s:%s:%d' % (b, s, i) for b, s, n in layout
                                           for i in range(n)),
                      ties=bag_fit.ties_for(keys), prior_weight=PRIOR_WEIGHT)
    if not args.quiet:
        print('calibrate: fitting %s to %s on %d worker(s)'
              % (', '.join(keys), ', '.join(args.bags), args.jobs), file=sys.stderr)
    res = fit(problem, jobs=args.jobs, max_nfev=args.max_evals, loss='linear',
              x_scale='jac', ftol=FTOL, xtol=XTOL, step=bag_fit.JACOBIAN_STEP,
              progress=None if args.quiet else sys.stderr)
    res = res.with_noise(bag_fit.groups(layout), systematic=res.info.get('systematic'))
    table = parameter_rows(res)
    fitted_doc = problem.document(res.values)
    after = objective.comparisons(fitted_doc)
    r1 = objective.rows(after)[0]
    cost0, cost1 = 0.5 * float(r0 @ r0), 0.5 * float(r1 @ r1)
    improved = cost1 < cost0 or cost0 == 0.0
    passed = all(c.passed for c in after)
    wall = time.perf_counter() - started
    record = {
        'bags': list(args.bags), 'connectors': [c.connector for c in objective.cases],
        'params_file': params_path, 'overrides': list(args.set),
        'parameters': {k: {f: table[k][f] for f in ('initial', 'value', 'ci95', 'at_bound',
                                                    'bounds', 'pinned_by_data')}
                       for k in keys},
        'ties': dict(problem.ties),
        'correlated_pairs': res.correlations(0.8),
        'before': [c.as_dict() for c in before], 'after': [c.as_dict() for c in after],
        'fit_error_before': bag_fit.signal_costs(r0, layout),
        'fit_error_after': bag_fit.signal_costs(r1, layout),
        'cost_before': cost0, 'cost_after': cost1, 'improved': improved,
        'converged': res.converged, 'status': res.status, 'passed': passed,
        'evaluations': res.evaluations, 'jobs': args.jobs,
        'fit_wall_time_s': res.wall_time_s, 'wall_time_s': wall,
        'smooth_s': objective.smooth_s, 'weights': dict(objective.weights),
    }
    for c in record['before'] + record['after']:
        c.pop('signals_series', None)
    out = args.out
    with atomic_write(os.path.join(out, 'params.yaml')) as fh:
        fh.write(rep.params_yaml(fitted_doc, table, problem.ties, args.bags, params_path))
    with atomic_write(os.path.join(out, 'calibration.json')) as fh:
        json.dump(_clean(record), fh, indent=1, default=float)
        fh.write('\n')
    text = rep.markdown(record)
    with atomic_write(os.path.join(out, 'calibration.md')) as fh:
        fh.write(text)
    with atomic_write(os.path.join(out, 'calibration.png'), 'wb') as fh:
        rep.plot(before, after, fh)
    if not args.quiet:
        sys.stdout.write(text)
        for name in ('params.yaml', 'calibration.json', 'calibration.md', 'calibration.png'):
            print('wrote %s' % os.path.join(out, name))
    return EXIT_OK if res.converged and passed and improved else EXIT_FAIL


def _clean(value):
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, 'item'):
        return _clean(value.item())
    return value


def main(argv=None):
    return run_main('calibrate', add_arguments, body, argv, DESCRIPTION)


if __name__ == '__main__':
    sys.exit(main())
