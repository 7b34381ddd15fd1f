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

"""Parameter files: every kind of bad input is rejected with the key and value named."""

import copy
import os

from crimp_twin.config import apply_overrides, default_params_file, load_tool, read_yaml
from crimp_twin.model.params import ParamError, ToolParams
import pytest
import yaml

DOC = read_yaml(default_params_file())


def _with(path, value):
    doc = copy.deepcopy(DOC)
    node = doc
    parts = path.split('.')
    for part in parts[:-1]:
        node = node[part]
    if value is _DELETE:
        del node[parts[-1]]
    else:
        node[parts[-1]] = value
    return doc


_DELETE = object()


def test_packaged_file_loads_and_every_entry_has_provenance():
    tool = load_tool()
    # the paper's Table 2, row "Tool As Is": gear ratio, gear-train efficiency, piston mm
    assert (tool.gear.ratio, tool.gear.efficiency, tool.pump.piston_diameter_m * 1e3) == (
        10.587, 0.96, pytest.approx(6.693, abs=5e-4))
    for sec, body in DOC.items():
        if sec in ('tool', 'connectors'):
            continue
        for key, entry in body.items():
            assert entry['provenance'].split(':')[0] in ('paper', 'derived', 'fitted',
                                                         'assumed'), (sec, key)


@pytest.mark.parametrize('path,value,match', [
    ('motor.inertia_kg_m2', _DELETE, r'motor\.inertia_kg_m2: missing key'),
    ('motor.colour', {'value': 1, 'unit': '1', 'provenance': 'assumed: x'},
     r'motor\.colour: unknown key'),
    ('motor.inertia_kg_m2.value', 'heavy',
     r"motor\.inertia_kg_m2: expected a number, got 'heavy'"),
    ('motor.inertia_kg_m2.value', True, r'motor\.inertia_kg_m2: expected a number'),
    ('motor.inertia_kg_m2.value', -1.0, r'motor\.inertia_kg_m2: must be > 0, got -1\.0'),
    ('cylinder.ram_mass_kg.value', -0.8, r'cylinder\.ram_mass_kg: must be > 0'),
    ('pump.piston_diameter_m.value', 0.0, r'pump\.piston_diameter_m: must be > 0, got 0\.0'),
    ('cylinder.ram_diameter_m.value', 0, r'cylinder\.ram_diameter_m: must be > 0'),
    ('gear.efficiency.value', 1.5, r'gear\.efficiency: must be in \(0, 1\], got 1\.5'),
    ('gear.efficiency.value', 0.0, r'gear\.efficiency: must be in \(0, 1\]'),
    ('fluid.air_fraction.value', float('nan'), r'fluid\.air_fraction: must be finite'),
    ('gear.ratio.unit', 'rad', r"gear\.ratio: unit must be '1', got 'rad'"),
    ('gear.ratio.provenance', 'guess', r'gear\.ratio: provenance must start with'),
    ('gear.ratio', 10.0, r'gear\.ratio: expected \{value, unit, provenance\}'),
    ('gear.ratio.source', 'x', r"gear\.ratio: unknown field 'source'"),
    ('inlet_valve.seat_diameter_m.value', 4e-3,
     r'inlet_valve\.seat_diameter_m: must be smaller than ball_diameter_m'),
    ('electronics.cutoff_pressure_pa.value', 8e7,
     r'electronics\.cutoff_pressure_pa: must be within the sensor range'),
    ('motor.current_slope_a_per_n_m.value', 10.0,
     r'motor\.current_slope_a_per_n_m: must be >= 1/back_emf'),
    ('battery.max_voltage_v.value', 1e4,
     r'battery\.max_voltage_v: the no-load motor speed .* at most 785\.4 V'),
    ('battery.nominal_voltage_v.value', 1e3, r'battery\.nominal_voltage_v: the no-load motor'),
    ('pump.piston_diameter_m.value', 1e308, r'pump\.piston_diameter_m: must be 0 or of '
     r'magnitude 1e-30 to 1e\+30 \(what the arithmetic of the model carries\), got 1e\+308'),
    ('pump.dead_volume_m3.value', 5e-324, r'pump\.dead_volume_m3: must be 0 or of magnitude'),
    ('solver', _DELETE, r'solver: missing section'),
    ('extras', {}, r'extras: unknown section'),
    ('connectors.750mcm_cu_splice.model', 'spring', r"unknown load model 'spring'"),
    ('connectors.750mcm_cu_splice.exponent.value', 0.5,
     r'connectors\.750mcm_cu_splice\.exponent: must be >= 1'),
    ('connectors.750mcm_cu_splice.stiffness',
     {'value': 1.0, 'unit': 'N/m', 'provenance': 'assumed: x'},
     r"connectors\.750mcm_cu_splice\.stiffness: unknown key for model 'power_law'"),
])
def test_bad_values_are_rejected_naming_key_and_value(path, value, match):
    with pytest.raises(ParamError, match=match):
        ToolParams.from_mapping(_with(path, value))


@pytest.mark.parametrize('xs,fs,match', [
    ([0.0, 0.01], [0.0], r'same length'),
    ([0.0, 0.01, 0.005], [0.0, 1.0, 2.0], r'position_m: must increase strictly'),
    ([0.0, 0.01], [0.0, -5.0], r'force_n: must be >= 0'),
])
def test_table_connector_validation(xs, fs, match):
    doc = _with('connectors.bad', {
        'model': 'table',
        'position_m': {'value': xs, 'unit': 'list m', 'provenance': 'assumed: test'},
        'force_n': {'value': fs, 'unit': 'list N', 'provenance': 'assumed: test'}})
    with pytest.raises(ParamError, match=match):
        ToolParams.from_mapping(doc)


def test_table_connector_is_usable():
    from crimp_twin.model import load
    from crimp_twin.model.params import pack
    doc = _with('connectors.tab', {
        'model': 'table',
        'position_m': {'value': [0.005, 0.01, 0.02], 'unit': 'list m',
                       'provenance': 'assumed: t'},
        'force_n': {'value': [0.0, 1000.0, 5000.0], 'unit': 'list N',
                    'provenance': 'assumed: t'}})
    prm = pack(ToolParams.from_mapping(doc), 'tab')
    assert load.application_force(0.0, prm) == (0.0, 0.0)
    f, df = load.application_force(0.015, prm)
    # linear between the points: 1000 N + (5000 - 1000) N / 0.01 m x 0.005 m, slope 4e5 N/m
    assert f == pytest.approx(1000.0 + 4e5 * 0.005) and df == pytest.approx(4e5)
    # and on along the last segment's slope beyond the table
    assert load.application_force(0.03, prm)[0] == pytest.approx(5000.0 + 4e5 * 0.01)


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(ParamError, match=r'nope\.yaml: cannot read'):
        load_tool(str(tmp_path / 'nope.yaml'))
    bad = tmp_path / 'bad.yaml'
    bad.write_text('motor: {inductance_h: [1, 2\n')
    with pytest.raises(ParamError, match=r'bad\.yaml:.*not valid YAML'):
        load_tool(str(bad))
    top = tmp_path / 'list.yaml'
    top.write_text(yaml.safe_dump([1, 2]))
    with pytest.raises(ParamError, match='expected a mapping at the top level'):
        load_tool(str(top))


def test_overrides_by_dotted_path():
    assert load_tool(overrides=['gear.ratio=25']).gear.ratio == 25.0
    assert load_tool(overrides=['motor.inertia_kg_m2=2e-5']).motor.inertia_kg_m2 == 2e-5
    with pytest.raises(ParamError, match=r"unknown parameter path 'gear\.foo'"):
        load_tool(overrides=['gear.foo=1'])
    with pytest.raises(ParamError, match='expected KEY=VALUE'):
        load_tool(overrides=['gear.ratio'])
    with pytest.raises(ParamError, match='names a section'):
        apply_overrides(DOC, [('gear', 1.0)])
    assert os.path.isfile(default_params_file())


@pytest.mark.parametrize('key', ['contact_stiffness_n_per_m', 'contact_damping_n_s_per_m',
                                 'contact_smoothing_m'])
def test_a_retired_valve_contact_key_is_refused_saying_why(key):
    """A parameter file from before the valve events (issue 22) names the key and why."""
    doc = read_yaml(default_params_file())
    doc['outlet_valve'][key] = {'value': 1.0, 'unit': 'x', 'provenance': 'old file'}
    with pytest.raises(ParamError, match=r'outlet_valve\.%s: no longer a parameter: the '
                       r'ball seat and lift stop are rigid' % key):
        ToolParams.from_mapping(doc)
