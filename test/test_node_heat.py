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

"""The node on a pack: its heat, BatteryState, ~/swap_battery and the pack's cutoff."""

from crimp_twin.charge import _heats, load_thermal
from crimp_twin.config import load_pack, load_tool
from crimp_twin.model import thermal as th
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.simulate import packed
from crimp_twin.model.states import P
from crimp_twin.model.stepper import Stepper
from crimp_twin.node import settings
from crimp_twin.node.convert import BatteryState
from crimp_twin.node.sim_node import SimNode
from crimp_twin.twin import realtime
from crimp_twin.twin.heat import PackHeat
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from std_srvs.srv import Trigger

CONNECTOR = settings.DEFAULT_CONNECTOR


def crimp_by_ticks(stepper, heat, tick_s=0.01, retract_s=3.0):
    """Press, step in ticks to the cutoff (heat at each), retract; return the cutoff's."""
    heat.press(stepper)
    stepper.set_input(trigger=True)
    t0 = stepper.t
    while True:
        stepper.step_until(stepper.t + tick_s)
        out = stepper.outputs()
        heat.advance(stepper, out)
        if out['latched'] or out['uv_latched']:
            break
        assert stepper.t - t0 < 60.0, 'no cutoff within 60 s'
    at_cutoff = heat.heat_j.copy()
    stepper.set_input(trigger=False, retract=True)
    end = stepper.t + retract_s
    while stepper.t < end:
        stepper.step_until(stepper.t + tick_s)
        heat.advance(stepper, stepper.outputs())
    stepper.set_input(retract=False)
    return out, at_cutoff


def test_the_heat_of_a_crimp_by_ticks_is_the_split_of_its_budget():
    # the independent path: the offline crimp at the same temperatures and pack state,
    # its energy budget split by charge._heats (the per-crimp split of the charge verb)
    tool, battery = load_tool(None), load_pack('cp2.0')
    thermal = load_thermal()
    stepper = Stepper(tool, CONNECTOR, battery=battery)
    heat = PackHeat(stepper, battery, 25.0, thermal)
    out, at_cutoff = crimp_by_ticks(stepper, heat)
    assert out['latched']
    share = battery.lumped_share_ohm()
    tool_k = th.adjusted(tool, thermal, 25.0, 25.0, share, tool.motor.resistance_ohm - share)
    summ, _ = run_crimp(tool_k, CONNECTOR, battery=battery.with_state(temperature_c=25.0))
    pb = summ.pack
    books = {'terminal_j': pb['terminal_j'], 'pack_heat_j': pb['pack_heat_j']}
    winding, housing, oil = _heats(summ, books)
    # the cells: the same heat books of the same pack model, by ticks or in one run
    assert at_cutoff[th.CELL0:].sum() == pytest.approx(pb['pack_heat_j'], rel=0.01)
    # the winding: i^2 R of the motor's own resistance and the drive's draw against what
    # the budget leaves of the energy at the tool once the shaft and the damping are paid
    # (that remainder also holds the winding's magnetic and the rotor's kinetic energy at
    # the cutoff and the sampling of the damping: 6 % of it, 11 J, measured)
    assert at_cutoff[th.W] == pytest.approx(winding, rel=0.08)
    # housing (the gear and the rotor's damping) and oil (what entered the pump less the
    # work on the connector, over the crimp and its retract): 2 % and 5 % off, measured
    assert at_cutoff[th.H] == pytest.approx(housing, rel=0.05)
    assert heat.heat_j[th.OIL] == pytest.approx(oil, rel=0.08)
    # and the temperatures moved by it: the winding warms most, every node above ambient
    f = heat.fields()
    assert f['winding_temperature_c'] > f['oil_temperature_c'] > 25.0
    assert min(f['cell_temperature_c']) > 25.0


def test_a_press_sets_the_tool_at_the_temperatures_then():
    tool, battery = load_tool(None), load_pack('cp2.0')
    thermal = load_thermal()
    stepper = Stepper(tool, CONNECTOR, battery=battery)
    heat = PackHeat(stepper, battery, 25.0, thermal)
    stepper.set_cutoff(5e7)
    heat.temps[th.W], heat.temps[th.OIL] = 55.0, 45.0
    heat.temps[th.CELL0:] = 35.0
    assert heat.press(stepper) is None
    share = battery.lumped_share_ohm()
    want, _ = packed(th.adjusted(tool, thermal, 55.0, 45.0, share,
                                 tool.motor.resistance_ohm - share),
                     CONNECTOR, battery=battery.with_state(temperature_c=35.0))
    keep = np.arange(want.size) != P.P_CUT
    np.testing.assert_array_equal(stepper.prm[keep], want[keep])
    assert stepper.prm[P.P_CUT] == 5e7  # the set point in force is kept
    # beyond the oil's data the previous parameters stay, with the reason
    heat.temps[th.OIL] = 500.0
    assert 'oil temperature' in heat.press(stepper)
    np.testing.assert_array_equal(stepper.prm[keep], want[keep])


def battery_message(node, out):
    raw = node.streams.serialized.fill(out, 0)[node.streams.serialized.topics.index('battery')]
    return deserialize_message(raw, BatteryState)


def step_to(node, t):
    """Step the node's twin to model time ``t`` [s] (under its lock); return the outputs."""
    twin = node.twin
    return twin.advance(twin.clock.clock_ns(t + twin.sample_period_s), 10.0).out


def test_swap_battery_and_the_published_temperatures(context):
    node = SimNode(node_name='crimp_twin_swap', context=context, parameter_overrides=[
        Parameter('battery_source', value='pack'), Parameter('battery_pack', value='cp2.0'),
        Parameter('ambient_temperature_c', value=20.0),
        # the node's own ticks move its model by a microsecond a second: this test steps it
        Parameter('real_time_factor', value=settings.RTF_MIN)])
    try:
        heat = node.heat
        assert node.describe_parameter('ambient_temperature_c').read_only
        assert heat.fields()['oil_temperature_c'] == 20.0
        with node.lock:
            node.twin.put(realtime.TRIGGER, True)
            out = step_to(node, 2.0)
            msg = battery_message(node, out)
            # the cells warmed under the crimp's current, each one reported
            assert len(msg.cell_temperature) == 5
            assert msg.temperature == pytest.approx(np.mean(msg.cell_temperature), abs=1e-4)
            assert min(msg.cell_temperature) > 20.0
            assert out['winding_temperature_c'] > 20.0
            values = node.diagnostic_values()
            assert values['battery_soc'] == pytest.approx(msg.percentage, rel=1e-6)
            assert values['winding_temperature_c'] == out['winding_temperature_c']
            low = msg.percentage
            refused = node.battery_swap.on_request(Trigger.Request(), Trigger.Response())
            assert not refused.success and 'trigger is held' in refused.message
            node.twin.put(realtime.TRIGGER, False)
            step_to(node, 2.1)
        node.set_parameters([Parameter('swap_battery_temperature_c', value=70.0)])
        with node.lock:
            refused = node.battery_swap.on_request(Trigger.Request(), Trigger.Response())
        assert not refused.success and 'outside the cell data' in refused.message
        node.set_parameters([Parameter('swap_battery_temperature_c', value=30.0)])
        with node.lock:
            done = node.battery_swap.on_request(Trigger.Request(), Trigger.Response())
            assert done.success, done.message
            out = step_to(node, 2.2)  # (the new pack counts the charge from the swap on)
            msg = battery_message(node, out)
        # a full pack (the default swap_battery_soc) at 30 degC; the tool keeps its heat
        assert low < 0.31 and msg.percentage == pytest.approx(1.0, abs=1e-6)
        assert msg.charge == pytest.approx(msg.capacity) and msg.capacity == pytest.approx(2.0)
        assert list(msg.cell_temperature) == pytest.approx([30.0] * 5, abs=0.01)  # (0.1 s on)
        assert out['winding_temperature_c'] > 20.0
    finally:
        node.destroy_node()


@pytest.mark.parametrize('source', ['topic', 'ideal'])   # (no pack stepped; pack the default)
def test_a_node_without_a_pack_has_no_heat_and_no_swap(context, source):
    node = SimNode(node_name='crimp_twin_no_pack', context=context, parameter_overrides=[
        Parameter('battery_source', value=source),
        Parameter('real_time_factor', value=settings.RTF_MIN)])
    try:
        assert node.heat is None
        names = [name for name, _ in node.get_service_names_and_types_by_node(
            'crimp_twin_no_pack', '/')]
        assert '/crimp_twin_no_pack/reset' in names
        assert '/crimp_twin_no_pack/swap_battery' not in names
        assert 'battery_soc' not in node.diagnostic_values()
    finally:
        node.destroy_node()


def test_a_bag_of_the_node_on_a_pack_holds_its_battery_and_temperatures(tmp_path):
    from crimp_twin.bag.reader import read_bag
    from crimp_twin.bag.topics import TEMPERATURE_KEYS, TOPICS
    from crimp_twin.bag.writer import BagRecorder
    tool, battery = load_tool(None), load_pack('cp2.0')
    stepper = Stepper(tool, CONNECTOR, battery=battery)
    heat = PackHeat(stepper, battery, 25.0, load_thermal())
    heat.press(stepper)
    stepper.set_input(trigger=True)
    path = str(tmp_path / 'pack')
    # the topics the node records on a pack (node/recording.py)
    keys = [t.key for t in TOPICS if t.role != 'optional'] + [k for k, _ in TEMPERATURE_KEYS]
    outs = []
    with BagRecorder(path, atmospheric_pa=tool.fluid.atmospheric_pressure_pa, topics=keys,
                     battery=tool.battery) as rec:
        for k in range(1, 31):
            stepper.step_until(0.1 * k)
            out = stepper.outputs()
            heat.advance(stepper, out)
            out.update(heat.fields())
            rec.write_outputs(out['t'], dict(out, tool_state='ADVANCING'))
            outs.append(out)
    got = read_bag(path, required=['battery', 'winding_temperature', 'oil_temperature'])
    b = got.series['battery'].columns
    assert np.allclose(b['temperature'], [o['battery_temperature_c'] for o in outs],
                       atol=1e-4)
    assert np.allclose(b['cell_temperature_max'],
                       [max(o['cell_temperature_c']) for o in outs], atol=1e-4)
    assert np.all(np.diff(b['percentage']) < 0)  # the pack drains under the press
    w = got.series['winding_temperature'].columns['value']
    assert np.allclose(w, [o['winding_temperature_c'] for o in outs])
    assert w[-1] > w[0]
    assert np.allclose(got.series['oil_temperature'].columns['value'],
                       [o['oil_temperature_c'] for o in outs])
