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

"""validate's conditions of a recording: a file that fails to load is named for what it is."""

import types

from crimp_twin import config
from crimp_twin.bag.reader import Recording
from crimp_twin.cli import validate
from crimp_twin.cli.common import UsageError
import pytest


def _args(**kw):
    return types.SimpleNamespace(**dict({'voltage': None, 'pack': None,
                                         'temperatures': 'recorded'}, **kw))


def _recording(custom=None, substituted=None):
    return Recording(path='bag', storage='mcap', topics={}, series={},
                     custom_data=dict(custom or {}), start_ns=0,
                     substituted=dict(substituted or {}))


REC = _recording()     # a bag with its own voltage topic, of no node


def test_a_thermal_file_that_fails_to_load_is_not_called_a_bad_pack(tmp_path, monkeypatch):
    broken = tmp_path / 'thermal_m18.yaml'
    broken.write_text('winding: [unclosed\n', encoding='utf-8')
    monkeypatch.setattr(validate, 'load_thermal', lambda: config.load_thermal(str(broken)))
    with pytest.raises(UsageError) as err:
        validate.conditions_of(REC, _args(pack='cp2.0'))
    text = str(err.value)
    assert text.startswith('--temperatures recorded: the packaged thermal file did not load')
    assert '--pack' not in text and len(text.splitlines()) == 1
    # at the calibration's temperatures the thermal file is not needed
    cond = validate.conditions_of(REC, _args(pack='cp2.0', temperatures='calibration'))
    assert cond.thermal is None and cond.pack_label == 'cp2.0'


def test_a_pack_that_fails_to_load_is_named_with_its_option(tmp_path):
    bad = tmp_path / 'pack.yaml'
    bad.write_text('cell: 3\n', encoding='utf-8')
    with pytest.raises(UsageError) as err:
        validate.conditions_of(REC, _args(pack=str(bad)))
    assert str(err.value).startswith('--pack %s: ' % bad)


@pytest.mark.parametrize('custom, substituted, pack', [
    ({}, {}, None),                                          # a tool's voltage topic
    ({'battery_source': 'ideal'}, {}, None),                 # the paper's reading
    ({'battery_source': 'topic', 'battery_pack': 'xc5.0'}, {}, 'xc5.0'),
    ({'battery_source': 'pack', 'battery_pack': 'xc5.0'},
     {'battery_voltage': ('/battery_voltage', '/battery')}, 'xc5.0'),
    ({}, {'battery_voltage': ('/battery_voltage', '/battery')}, config.DEFAULT_PACK),
])
def test_the_voltage_is_a_terminal_voltage_where_the_node_recorded_one(
        custom, substituted, pack):
    """
    A node on a pack, or with battery_source topic, recorded a terminal voltage (issue 30).

    Validate then takes the pack the bag names (an older bag: the default pack) and does
    not apply its resistance again; an ideal source's or a tool's topic stays the source
    voltage behind the lumped fit; ``--pack`` or ``--voltage`` given say otherwise.
    """
    rec = _recording(custom, substituted)
    assert rec.terminal_pack(config.DEFAULT_PACK) == pack
    cond = validate.conditions_of(rec, _args(temperatures='calibration'))
    if pack is None:
        assert cond.terminal_of is None
    else:
        assert cond.terminal_of is not None and cond.pack_label == pack
        assert cond.terminal_of.lumped_share_ohm() == pytest.approx(
            config.load_pack(pack).lumped_share_ohm())
    assert validate.conditions_of(rec, _args(voltage=18.0)).terminal_of is None
    named = validate.conditions_of(rec, _args(pack='cp2.0', temperatures='calibration'))
    assert named.terminal_of is not None and named.pack_label == 'cp2.0'
