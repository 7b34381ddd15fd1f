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

"""scripts/make_docs.py: the optimize table's renderer, on a small synthetic result (no run)."""

import dataclasses
import os

from crimp_twin.config import DEFAULT_CONNECTOR
from crimp_twin.paper import PUBLISHED
from helpers import script_module
import pytest

DOC = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'docs',
                   'optimize.md')


@pytest.fixture(scope='module')
def make_docs():
    return script_module('make_docs')


def _row(energy, time, ratio, diameter_mm, violates=(), torque=0.5):
    return {'energy_j': energy, 'crimp_time_s': time, 'motor_torque_nm': torque,
            'parameters': {'gear.ratio': ratio, 'gear.efficiency': 0.95,
                           'pump.piston_diameter_m': diameter_mm * 1e-3},
            'violates': list(violates)}


def _result(reading, paper_violates, front):
    return {
        'connector': DEFAULT_CONNECTOR, 'reading': reading,
        'vary': [{'key': 'gear.ratio', 'lo': 7.5, 'hi': 30.0},
                 {'key': 'pump.piston_diameter_m', 'lo': 5.6e-3, 'hi': 11.3e-3}],
        'constraints': {'motor_torque_nm': 0.5025},
        'as_is': _row(2000.0, 10.0, 10.5, 6.5),
        'paper_design': _row(2200.0, 10.5, 25.0, 10.287, paper_violates),
        'front': front, 'best_energy': front[0] if front else None,
        'n_screened': 9, 'n_feasible': 4, 'n_confirmed': 3, 'n_confirmed_feasible': len(front),
    }


def test_the_rows_come_from_the_results_and_the_papers_published_figures(make_docs):
    results = {
        'physical': _result('physical', ['time', 'torque'], [_row(1990.0, 9.9, 12.0, 7.0)]),
        'paper': _result('paper', [], [_row(1980.0, 9.95, 12.0, 7.0),
                                       _row(1985.0, 9.9, 19.9, 8.5)]),
    }
    published = [dataclasses.replace(p, paper=2000.0) if p.key == 'as_is_energy_j' else p
                 for p in PUBLISHED]
    printed = {p.key: p.paper for p in PUBLISHED}
    text = '\n'.join(make_docs.optimize_lines(results, published, rtol=2e-4))
    assert '| tool as is | 2000.0 | 10.000 | 10.5 | 6.500 | |' in text
    assert ("| paper's recommended design, physical reading | 2200.0 (+10.0 %) | 10.500 | 25 "
            '| 10.287 | the time limit, the Eq. 22 torque cap |') in text
    assert "| paper's recommended design, paper reading | 2200.0 (+10.0 %)" in text
    assert '| best energy, physical reading (front: this one design) | 1990.0 (-0.5 %)' in text
    assert ('| best energy, paper reading (front: 2 designs, gear ratio 12 to 19.9) '
            '| 1980.0 (-1.0 %)') in text
    # the printed figures, against the paper's own as-is energy (here replaced)
    saving = 100.0 * (printed['recommended_energy_j'] / 2000.0 - 1.0)
    assert "| paper's printed figures for its design | %.0f (%+.1f %%) | %.1f | 25 | 10.287 |" % (
        printed['recommended_energy_j'], saving, printed['recommended_crimp_time_s']) in text
    prose = ' '.join(text.split())
    assert 'solver rtol 0.0002' in prose
    assert '9 designs screened with the reduced model, 4 feasible; 3 confirmed' in prose
    assert all(len(line) <= 90 for line in text.splitlines() if not line.startswith('|'))


def test_no_feasible_design_is_a_row_that_says_so(make_docs):
    results = {k: _result(k, [], []) for k in make_docs.OPTIMIZE_READINGS}
    text = '\n'.join(make_docs.optimize_lines(results, PUBLISHED, rtol=2e-4))
    assert '| best energy, physical reading | none meets the constraints |' in text


def test_docs_optimize_holds_one_generated_block_with_the_table(make_docs):
    with open(DOC, encoding='utf-8') as fh:
        text = fh.read()
    assert text.count(make_docs.BEGIN) == 1 and text.count(make_docs.END) == 1
    block = text[text.index(make_docs.BEGIN):text.index(make_docs.END)]
    assert '| | energy J | crimp time s | gear ratio | piston mm | constraints broken |' in block
    assert "| paper's printed figures for its design |" in block


def _block(path, make_docs):
    with open(path, encoding='utf-8') as fh:
        text = fh.read()
    assert text.count(make_docs.BEGIN) == 1 and text.count(make_docs.END) == 1
    return text[text.index(make_docs.BEGIN) + len(make_docs.BEGIN):text.index(make_docs.END)]


def test_the_readme_says_what_the_twin_found_of_the_papers_saving(make_docs):
    """Issue 29 item 11: the README promised the paper's 30 %; the twin finds 11 % more."""
    import json
    root = os.path.dirname(DOC)
    with open(make_docs.README_FIGURES, encoding='utf-8') as fh:
        fig = json.load(fh)
    block = _block(os.path.join(os.path.dirname(root), 'README.md'), make_docs)
    # the README's paragraph is the script's rendering of its results file ...
    assert block.strip() == '\n'.join(make_docs.readme_lines(fig)).strip()
    assert "the paper's saving is not reproduced" in block
    assert '%.1f J per crimp, 11 %% more than the tool as is' % fig['recommended_energy_j'] \
        in ' '.join(block.split())
    # ... and those figures are the other generated pages' (optimize, validation)
    with open(DOC, encoding='utf-8') as fh:
        optimize = fh.read()
    assert '| tool as is | %.1f |' % fig['as_is_energy_j'] in optimize
    assert "| paper's recommended design, physical reading | %.1f (" % (
        fig['recommended_energy_j']) in optimize
    with open(os.path.join(root, 'validation.md'), encoding='utf-8') as fh:
        validation = fh.read()
    assert 'physical %.1f' % fig['recommended_crimps_per_charge'] in validation
    crimps = fig['pack_energy_j'] / fig['as_is_energy_j']
    assert abs(crimps - fig['as_is_crimps_per_charge']) < 0.05


def test_docs_node_gives_the_first_compile_that_the_bench_measured(make_docs):
    """Issue 29 item 20: it said 6 to 10 s; the bench has it, and make_docs writes it."""
    import json
    root = os.path.dirname(os.path.dirname(DOC))
    with open(make_docs.BENCH_RESULTS, encoding='utf-8') as fh:
        results = json.load(fh)
    with open(os.path.join(root, 'docs', 'node.md'), encoding='utf-8') as fh:
        text = ' '.join(fh.read().split())
    assert make_docs.compile_text(results) in text
    assert '(6 to 10 s' not in text


def test_docs_node_gives_the_node_bench_crimps_that_results_json_holds(make_docs):
    """Issue 29 item 20: node.md said 11.294 s and 2630.33 J; the twin gives 11.378 s."""
    import json
    root = os.path.dirname(os.path.dirname(DOC))
    with open(make_docs.BENCH_RESULTS, encoding='utf-8') as fh:
        results = json.load(fh)
    with open(os.path.join(root, 'docs', 'node.md'), encoding='utf-8') as fh:
        text = fh.read()
    # the blocks and the recorder's streams are the script's rendering of its sources ...
    for name, render in (('node_bench', make_docs.node_bench_lines),
                         ('node_operator', make_docs.node_operator_lines)):
        assert make_docs.replace_named(text, name, render(results)) == text, name
    assert make_docs.streams_text() in text
    flat = ' '.join(text.split())
    for stale in ('11.294', '2630.33', '11.302', '2632 J', 'seven stream'):
        assert stale not in flat, stale
    # ... and the bench's offline crimp is the as-is crimp the other pages give (README,
    # paper.measure_as_is): its energy and the node's latch agree with it
    with open(make_docs.README_FIGURES, encoding='utf-8') as fh:
        as_is = json.load(fh)['as_is_energy_j']
    for key, _ in make_docs.NODE_BENCH_RUNS:
        run = results['node_bench'][key]
        assert round(run['offline']['energy_j'], 1) == as_is, key
        first = run['crimps'][0]
        assert abs(first['energy_j'] - run['offline']['energy_j']) < 0.01, key
        assert abs(first['crimp_time_s'] - run['offline']['crimp_time_s']) < 1.5e-3, key
    from crimp_twin.bag.topics import STREAM_QOS, TOPICS
    streams = sum(t.qos is STREAM_QOS for t in TOPICS)
    assert 'the %d stream topics of `bag/topics.py`' % streams in flat
