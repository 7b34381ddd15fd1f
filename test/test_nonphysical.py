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

"""Design-study rows that draw less energy than their connector work are flagged."""

import csv
import json
import os

from crimp_twin.cli import sweep as sweep_cli
from crimp_twin.paper import nonphysical_line
from crimp_twin.sweep import nonphysical
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Table 2 simulations 6 and 7: the as-computed reading's energy falls below the connector
# work between them (docs/validation.md)
TABLE = """connector: 750mcm_cu_splice
paper_points:
  as_is: {gear_ratio: 10.587, energy_j: 2625.0, crimp_time_s: 11.4}
  recommended: {gear_ratio: 25.0, energy_j: 1850.0, crimp_time_s: 10.4}
designs:
  - {name: simulation 6, gear_ratio: 15.0, efficiency: 0.94, piston_diameter_mm: 7.976}
  - {name: simulation 7, gear_ratio: 17.5, efficiency: 0.94, piston_diameter_mm: 8.611}
"""


@pytest.mark.parametrize('energy,work,flag', [(1000.0, 1500.0, True), (1600.0, 1500.0, False),
                                              (1500.0, 1500.0, False)])
def test_the_flag_is_the_energy_below_the_connector_work(energy, work, flag):
    assert nonphysical(energy, work) is flag


@pytest.fixture(scope='module')
def as_computed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('nonphysical')
    table = tmp / 'table.yaml'
    table.write_text(TABLE)
    out = {'json': str(tmp / 'rows.json'), 'csv': str(tmp / 'rows.csv')}
    assert sweep_cli.main(['--table', str(table), '--reading', 'as-computed', '--jobs', '1',
                           '--json', out['json'], '--csv', out['csv']]) == 0
    return out


def test_every_sweep_output_flags_the_rows_from_their_two_energies(as_computed, capsys):
    with open(as_computed['json'], encoding='utf-8') as fh:
        data = json.load(fh)
    rows = {r['name']: r for r in data['designs']}
    for r in rows.values():
        assert r['nonphysical'] == (r['energy_j'] < r['application_work_j'])
    # both sides: simulation 6 draws more than its connector work, simulation 7 less
    assert not rows['simulation 6']['nonphysical'] and rows['simulation 7']['nonphysical']
    assert data['nonphysical'] == ['simulation 7']
    with open(as_computed['csv'], encoding='utf-8') as fh:
        by_name = {r['name']: r for r in csv.DictReader(fh)}
    assert by_name['simulation 7']['nonphysical'] == 'True'
    assert by_name['simulation 6']['nonphysical'] == 'False'
    table = sweep_cli.format_table(data['designs']).splitlines()
    assert [sweep_cli.NONPHYSICAL_NOTE in line for line in table[1:]] == [False, True]


def test_the_paper_verb_names_the_flagged_rows_by_reading():
    readings = {'physical': {'nonphysical_rows': [], 'recommended_nonphysical': False},
                'as-computed': {'nonphysical_rows': ['simulation 7'],
                                'recommended_nonphysical': True}}
    line = nonphysical_line(readings)
    assert 'as-computed: simulation 7, the recommended design' in line
    assert 'physical' not in line.replace('non-physical', '')
    readings['as-computed'] = readings['physical']
    assert nonphysical_line(readings) is None


def test_docs_validation_marks_the_same_rows_as_the_paper_line():
    with open(os.path.join(ROOT, 'docs', 'validation.md'), encoding='utf-8') as fh:
        text = fh.read()
    marked = [line.split('|')[1].strip() for line in text.splitlines()
              if line.startswith('| simulation') and '(non-physical)' in line]
    line = [x for x in text.splitlines() if x.startswith('Non-physical (electrical')]
    assert marked and len(line) == 1
    for name in marked:
        assert name + ',' in line[0] or name + ';' in line[0] or name + '.' in line[0]
