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

"""docs/charge.md and scripts/charge_study.py: the doc renders its JSON, of today's model."""

import json

from crimp_twin.config import DEFAULT_CONNECTOR, load_pack, load_thermal, load_tool, read_yaml
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.thermal import adjusted
from helpers import script_module
import pytest


@pytest.fixture(scope='module')
def study():
    return script_module('charge_study')


def test_docs_charge_renders_docs_charge_json(study):
    with open(study.DOC_JSON, encoding='utf-8') as fh:
        figs = json.load(fh)
    block = script_module('docblock').read_block(study.DOC_MD, study.BEGIN, study.END)
    assert block == study.doc_lines(figs)
    # every design x pack x temperature x age of the study is in it
    st = figs['study']
    n_designs = len({r['design'] for r in st['rows']})
    assert st['charges'] == n_designs * 2 * 4 * 2 == len(st['rows'])
    # the headline's counts are whole crimps, never the incomplete last one
    for pack in study.PACKS:
        for model in ('full', 'reduced'):
            t = figs['headline'][pack][model]['totals']
            series = figs['headline'][pack][model]['series']
            assert t['crimps_per_charge'] == len(series) - 1
        full = figs['headline'][pack]['full']['totals']['crimps_per_charge']
        reduced = figs['headline'][pack]['reduced']['totals']['crimps_per_charge']
        assert abs(full - reduced) <= 1


def test_the_docs_hold_crimp_is_the_crimp_of_today(study):
    """The hold figure's start crimp (CP2.0 full, tool at 25 degC) against a fresh run."""
    with open(study.DOC_JSON, encoding='utf-8') as fh:
        hold = json.load(fh)['hold']
    tool, thermal, battery = load_tool(), load_thermal(), load_pack('cp2.0', soc=1.0)
    tk = adjusted(tool, thermal, 25.0, 25.0, battery.lumped_share_ohm())
    summ, _ = run_crimp(tk, DEFAULT_CONNECTOR, battery=battery)
    assert hold['start']['energy_tool_j'] == pytest.approx(summ.energy_j, rel=1e-9)
    assert hold['start']['crimp_time_s'] == pytest.approx(summ.crimp_time_s, abs=1e-9)


def test_tiny_study_runs_and_renders(study):
    doc = read_yaml(study.default_params_file())
    st = study.study(doc, names=('tool as is', 'simulation 9'), packs=('cp2.0',),
                     temperatures=(25.0,), ages=('new', 'aged'), soc=0.12)
    assert [(r['design'], r['age']) for r in st['rows']] == [
        ('tool as is', 'new'), ('tool as is', 'aged'), ('simulation 9', 'new'),
        ('simulation 9', 'aged')]
    new, old = st['rows'][0], st['rows'][1]
    # an aged pack (R x2, capacity x0.8) never gives more crimps from the same SoC
    assert old['crimps'] <= new['crimps']
    text = '\n'.join(study.study_lines(st))
    assert 'simulation 9 (recommended)' in text and '**cp2.0**' in text
