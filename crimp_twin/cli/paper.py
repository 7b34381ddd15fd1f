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


"""``paper``: every number the paper publishes beside the twin's, in one command."""

import json
import math
import sys

from .common import add_reading_argument, EXIT_OK, load_tool_args, positive_int, READINGS, run_main
from ..config import apply_overrides, default_params_file, parse_override, read_yaml
from ..files import atomic_write
from ..paper import measure, nonphysical_line, rows

DESCRIPTION = ('Reproduce every published number of the paper (as-is crimp, rigs, '
               'recommended design, Table 2 trend): paper, twin under each reading of the '
               'design study (physical, paper, as-computed), role (fitted or predicted), '
               'whether it is within tolerance and, for each miss, the verdict.')


def add_arguments(parser):
    parser.add_argument('--params', metavar='FILE',
                        help='tool parameter file (default: the packaged M18 file)')
    parser.add_argument('--set', action='append', metavar='KEY=VALUE', default=[],
                        help='override a parameter by its dotted YAML path, repeatable')
    add_reading_argument(parser, 'paper')
    parser.add_argument('--jobs', type=positive_int, default=None,
                        help='worker processes for the Table 2 sweep (default: all cores)')
    parser.add_argument('--json', metavar='PATH', help="write the rows as JSON ('-': stdout)")
    parser.add_argument('--quiet', action='store_true', help='no table on stdout')


def _num(value):
    if isinstance(value, float) and not math.isfinite(value):
        return 'n/a'
    return '%.4g' % value


def _cells(r, readings):
    """Twin values of one row under each reading (a fitted row: the same, as is)."""
    got = r.get('readings') or {}
    return [got[k] if k in got else r for k in readings]


def format_rows(rows, readings=READINGS):
    head = ('quantity', 'paper') + tuple(readings) + ('role', 'within')
    fmt = '%-56s %9s' + ' %11s' * len(readings) + ' %-9s %s'
    out = [fmt % head]
    for r in rows:
        tol = ('<= paper' if r['kind'] == 'max' else '+-%g %%' % r['tolerance_pct'])
        cells = _cells(r, readings)
        out.append(fmt % ((('%s [%s]' % (r['quantity'], r['unit']))[:56], _num(r['paper']))
                          + tuple(_num(c['twin']) for c in cells)
                          + (r['role'], '%s (%s)' % ('/'.join(
                              'yes' if c['within'] else 'NO' for c in cells), tol))))
        if r.get('verdict'):
            out.append('    verdict: %s' % r['verdict'])
    return '\n'.join(out)


def _body(args):
    load_tool_args(args)  # validates the file and the overrides: one-line errors
    doc = read_yaml(args.params or default_params_file())
    if args.set:
        doc = apply_overrides(doc, [parse_override(s) for s in args.set])
    measured = measure(doc, reading=args.reading, jobs=args.jobs or 0)
    table = rows(measured)
    if args.json:
        with atomic_write(args.json) as fh:
            json.dump({'reading': args.reading, 'readings': list(READINGS),
                       'params_file': args.params or 'packaged',
                       'overrides': list(args.set), 'rows': table,
                       'design_study': measured['readings'],
                       'as_is_energy_budget': measured['context']['as_is_energy_budget']},
                      fh, indent=2, allow_nan=True)
            fh.write('\n')
    if not args.quiet and args.json != '-':
        print(format_rows(table))
        fitted = [r for r in table if r['role'] == 'fitted']
        predicted = [r for r in table if r['role'] == 'predicted']
        print('within tolerance: %d of %d fitted; predicted: %s' % (
            sum(1 for r in fitted if r['within']), len(fitted), ', '.join(
                '%s %d of %d' % (k, sum(1 for r in predicted if r['readings'][k]['within']),
                                 len(predicted)) for k in READINGS)))
        line = nonphysical_line(measured['readings'])
        if line:
            print(line)
    return EXIT_OK


def main(argv=None):
    return run_main('paper', add_arguments, _body, sys.argv[1:] if argv is None else argv,
                    DESCRIPTION)
