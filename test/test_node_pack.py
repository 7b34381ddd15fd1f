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

"""The node's battery: battery_source pack (the default), topic or ideal (docs/node.md)."""

from crimp_twin.model.params import ParamError
from crimp_twin.node import settings
from crimp_twin.node.convert import BatteryState
from crimp_twin.node.sim_node import SimNode
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message


@pytest.mark.parametrize('overrides, words', [
    ({'battery_source': 'mains'}, "'battery_source': expected one of pack, topic, ideal, "
                                  "got 'mains'"),
    ({'battery_source': 'topic', 'battery_pack': 'cp9.0'}, "'battery_pack': .*cannot read"),
    ({'battery_source': 'pack', 'battery_pack': 'cp9.0'},
     "'battery_pack': .*cannot read"),
    ({'battery_source': 'pack', 'battery_pack': 7}, "'battery_pack': expected a string"),
])
def test_bad_battery_parameters_are_refused_at_start(context, overrides, words):
    with pytest.raises(ParamError, match=words):
        SimNode(node_name='crimp_twin_battery_refused', context=context,
                parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])


def test_the_default_is_the_pack_and_each_source_loads_what_it_uses():
    assert settings.DEFAULT_BATTERY_SOURCE == 'pack'
    assert settings.check_battery('ideal', 'cp9.0') == ('ideal', None)  # not read
    source, pack = settings.check_battery('topic', 'cp2.0')
    assert source == 'topic' and pack.pack.n_cells == 5
    source, pack = settings.check_battery('pack', 'xc5.0')
    assert source == 'pack' and pack.pack.parallel == 2


def test_a_node_with_the_pack_in_the_loop_by_default(context):
    node = SimNode(node_name='crimp_twin_pack', context=context, parameter_overrides=[
        # the node's own ticks move its model by a microsecond a second: this test steps it
        Parameter('real_time_factor', value=settings.RTF_MIN)])
    try:
        assert node.get_parameter('battery_source').value == 'pack'
        assert node.twin.battery_source == 'pack' and node.heat is not None
        stepper = node.stepper
        assert stepper.battery is not None and stepper.battery.pack.n_cells == 5
        assert node.describe_parameter('battery_source').read_only
        with node.lock:
            stepper.set_input(trigger=True)
            stepper.step_until(0.5)
            out = stepper.outputs()
            # the pack drives the motor: a battery_voltage reading is not applied
            stepper.set_input(voltage_v=3.0)
            stepper.step_until(0.6)
            later = stepper.outputs()
        assert later['terminal_voltage_v'] > 10.0
        assert out['terminal_voltage_v'] < stepper.battery.open_circuit_v()
        # the published BatteryState: five cells, the charge by coulomb counting
        raw = node.streams.serialized.fill(later, 0)[7]
        msg = deserialize_message(raw, BatteryState)
        assert len(msg.cell_voltage) == 5
        assert msg.voltage == pytest.approx(later['terminal_voltage_v'], rel=1e-6)
        assert msg.percentage < stepper.battery.state.soc[0]
    finally:
        node.destroy_node()


@pytest.mark.parametrize('source', ['topic', 'ideal'])
def test_the_node_passes_the_voltage_sources_to_its_twin(context, source):
    """The physics of each source is the twin's (test_twin); the node hands it over."""
    from crimp_twin.config import load_pack
    from crimp_twin.model.simulate import packed
    node = SimNode(node_name='crimp_twin_%s' % source, context=context, parameter_overrides=[
        Parameter('battery_source', value=source), Parameter('battery_pack', value='xc5.0'),
        Parameter('real_time_factor', value=settings.RTF_MIN)])
    try:
        assert node.twin.battery_source == source
        assert node.twin.battery is None and node.heat is None   # no pack stepped
        want, _ = packed(node.tool, node.connector, node.cutoff_pressure_pa,
                         terminal_of=load_pack('xc5.0') if source == 'topic' else None)
        assert (node.stepper.prm == want).all()
    finally:
        node.destroy_node()


def test_tool_state_says_undervoltage_when_the_pack_cut_the_drive():
    from crimp_twin.twin import realtime
    out = {'retract': False, 'trigger': True, 'latched': False, 'uv_latched': True}
    assert realtime.tool_state(out) == realtime.UNDERVOLTAGE
    assert realtime.tool_state(dict(out, latched=True)) == realtime.CUTOFF
    assert realtime.tool_state(dict(out, uv_latched=False)) == realtime.ADVANCING
    # the ideal source's outputs have no under-voltage latch
    assert realtime.tool_state({'retract': False, 'trigger': True,
                                'latched': False}) == realtime.ADVANCING
    assert realtime.UNDERVOLTAGE in realtime.STATES


def test_destroying_an_active_node_thaws_the_heap_it_froze(context):
    """The process-wide gc.freeze of an active node ends with the node (issue 28 item 3)."""
    import gc
    gc.unfreeze()
    node = SimNode(node_name='crimp_twin_thaw', context=context)
    assert gc.get_freeze_count() > 0  # active from the start: frozen while it ticks
    node.destroy_node()
    assert gc.get_freeze_count() == 0


def test_config_sim_yaml_holds_the_node_defaults(context):
    """config/sim.yaml says it holds the defaults: a node given nothing has its values."""
    import os
    import yaml
    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        'config', 'sim.yaml')
    with open(path, encoding='utf-8') as fh:
        given = yaml.safe_load(fh)['/**']['ros__parameters']
    assert given['battery_source'] == 'pack'
    node = SimNode(node_name='crimp_twin_defaults', context=context)
    try:
        assert {k: node.get_parameter(k).value for k in given} == given
    finally:
        node.destroy_node()


def test_the_demo_compares_each_run_with_the_reference_of_its_source():
    """scripts/demo_node.py (make demo): the -p settings its offline reference follows."""
    from helpers import as_is_crimp, script_module
    demo = script_module('demo_node')
    given = demo.node_settings(['--ros-args', '-p', 'battery_source:=ideal', '-r', '__ns:=/a',
                                '-p', 'cutoff_pressure_bar:=690', '-p', 'frame_id:=x'])
    assert given == {'battery_source': 'ideal', 'cutoff_pressure_bar': 690.0}
    words, ref = demo.reference(given)
    assert words.startswith('battery_source ideal: the ideal source at 18 V')
    as_is = as_is_crimp()[0]
    assert (ref.energy_j, ref.crimp_time_s) == (as_is.energy_j, as_is.crimp_time_s)
    assert demo.first_crimp('crimp 1: 11.378 s, 2623.1 J\nmean: ...') == (11.378, 2623.1)
    line = demo.compared((11.378, 2623.1), ref)
    assert line.endswith('node - offline: +0.000 s, -0.00 % energy')
    # the default: the pack in the loop
    words, _ = demo.reference(demo.node_settings([]))
    assert words.startswith('battery_source pack: the cp2.0 pack in the loop')
