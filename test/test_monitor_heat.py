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
The monitor takes the recorded winding and oil temperatures as known (issue 31 item 5).

A healthy tool, warm: its true parameters are the packaged calibration moved by the
thermal laws (``model.thermal.adjusted``) to a winding 25.45 K above its calibration
temperature (copper: +10 % on the motor's own resistance, the lumped fit less the
pack's share) or to oil at 60 degC (Walther: the leakage about
twice, the damping about half).  Its crimps come from the full model through the emulated
instruments (scripts/make_reference_bag.py), with the temperatures recorded as a node on a
pack records them.  Read with the temperatures, the wear estimate is the calibration's
(1 x at the reference temperatures) and no alarm is raised; read without them, the same
crimps read as wear (the check that the test can fail).
"""

from crimp_twin.charge import load_thermal
from crimp_twin.config import load_pack, load_tool
from crimp_twin.model import thermal as th
from crimp_twin.monitor import crimps as cr
from crimp_twin.monitor.core import Monitor
from crimp_twin.monitor.estimator import Known, ReducedFeatures, WEAR
from helpers import script_module
import numpy as np
import pytest

CONNECTOR = '750mcm_cu_splice'
N = 6
RTOL = 3e-3
RES = 'motor.resistance_ohm'
LEAK = 'pump.leakage_conductance_per_circumference_m2_per_pa_s'
DAMP = 'pump.piston_damping_per_circumference_n_s_per_m2'


@pytest.fixture(scope='module')
def thermal():
    return load_thermal()


@pytest.fixture(scope='module')
def tool():
    return load_tool()


@pytest.fixture(scope='module')
def monitor(tool, thermal):
    return Monitor(tool, CONNECTOR, thermal=thermal)


def _warm(tool, thermal, winding_c, oil_c):
    """Return the drifts (constant multipliers) that make the packaged tool warm."""
    share = load_pack('cp2.0').lumped_share_ohm()   # the Monitor's default: not copper
    hot = th.adjusted(tool, thermal, winding_c, oil_c, share)
    out = []
    for key in (RES, LEAK, DAMP):
        section, field = key.split('.', 1)
        m = getattr(getattr(hot, section), field) / getattr(getattr(tool, section), field)
        if abs(m - 1.0) > 1e-12:
            out.append((key, ('linear', m, m)))
    return tuple(out)


def _crimps(tool, drifts, winding_c, oil_c):
    from crimp_twin.bag.reader import Series
    fleet = script_module('make_reference_bag')
    out = []
    for c in fleet.fleet_crimps(N, drifts, rtol=RTOL):
        rec = fleet.recording(c['res'], c['tool'], c['meas'],
                              epoch_s=fleet.EPOCH_S + 15.0 * c['index'])
        t = rec.series['battery_voltage'].t_ns[[0, -1]]
        for key, value in (('winding_temperature', winding_c), ('oil_temperature', oil_c)):
            rec.series[key] = Series('/' + key, 'sensor_msgs/msg/Temperature', t,
                                     {'value': np.full(2, value)})
        (crimp,) = cr.crimps_of(rec, tool.fluid.atmospheric_pressure_pa)
        out.append(crimp)
    return out


def _run(monitor, crimps):
    monitor.reset_baseline()
    return [monitor.process(c) for c in crimps]


def _blind(crimp):
    """Return the same crimp with no temperatures (a bag without the topics)."""
    import dataclasses
    return dataclasses.replace(crimp, winding_c=None, oil_c=None)


def _estimates(records):
    return {p.label: p for p in records[-1].parameters}


@pytest.mark.parametrize('label, winding_dk, oil_c', [
    ('resistance', 25.45, None),     # the motor's own part +10 % (copper's 0.393 %/K)
    ('leakage', 0.0, 60.0),          # 40 -> 60 degC: the leakage about twice
])
def test_a_warm_healthy_tool_reads_as_healthy(monitor, tool, thermal, label, winding_dk,
                                              oil_c):
    winding_c = thermal.motor.calibration_temperature_c + winding_dk
    oil_c = thermal.oil.calibration_temperature_c if oil_c is None else oil_c
    drifts = _warm(tool, thermal, winding_c, oil_c)
    truth = {k: s[1] for k, s in drifts}
    share = load_pack('cp2.0').lumped_share_ohm()
    own = 1.0 - share / tool.motor.resistance_ohm
    assert truth[RES if label == 'resistance' else LEAK] == pytest.approx(
        1.0 + 0.1 * own if label == 'resistance' else 2.1, rel=0.01)
    crimps = _crimps(tool, drifts, winding_c, oil_c)
    assert crimps[0].winding_c == pytest.approx(winding_c)
    assert crimps[0].oil_c == pytest.approx(oil_c)

    warm = _run(monitor, crimps)
    assert all(r.verdict == 'pass' and r.used for r in warm)
    assert not any(r.alarms for r in warm)
    for p in _estimates(warm).values():   # at the reference temperatures: 1 x, the truth
        assert p.ci95[0] < 1.0 < p.ci95[1], p

    blind = _run(monitor, [_blind(c) for c in crimps])
    p = _estimates(blind)[label]
    assert p.ci95[0] > 1.0, p          # without the temperatures: read as wear
    true = truth[RES if label == 'resistance' else LEAK]
    assert p.multiplier - 1.0 == pytest.approx(true - 1.0, rel=0.3)


def test_the_model_at_the_calibration_temperatures_is_the_model_without_them(
        tool, thermal):
    model = ReducedFeatures(tool, CONNECTOR, [p.key for p in WEAR], cr.PULSE_FROM_PA)
    theta = np.array([0.1, -0.05])
    cal = Known(18.0, thermal.motor.calibration_temperature_c,
                thermal.oil.calibration_temperature_c, thermal)
    np.testing.assert_array_equal(model(theta, cal), model(theta, 18.0))
    warm = Known(18.0, thermal.motor.calibration_temperature_c + 10.0, None, thermal)
    assert model(theta, warm)[0] > model(theta, 18.0)[0]   # a warmer winding: a slower press


def test_an_oil_temperature_outside_the_data_is_judged_but_not_used(monitor, tool, thermal):
    crimp = _crimps(tool, (), thermal.motor.calibration_temperature_c, 95.0)[0]
    monitor.reset_baseline()
    rec = monitor.process(crimp)
    assert rec.verdict == 'pass' and not rec.used
    assert 'oil temperature' in rec.detail and 'outside the oil data' in rec.detail


def _pack_bag(path, tool, n):
    """Write ``n`` crimps of the node's stepper on the CP2.0 with its heat, as it records."""
    from crimp_twin.bag.topics import TEMPERATURE_KEYS, TOPICS
    from crimp_twin.bag.writer import BagRecorder
    from crimp_twin.model.stepper import Stepper
    from crimp_twin.twin.heat import PackHeat
    battery = load_pack('cp2.0')
    stepper = Stepper(tool, CONNECTOR, battery=battery)
    heat = PackHeat(stepper, battery, 25.0, load_thermal())
    keys = [t.key for t in TOPICS if t.role != 'optional'] + [k for k, _ in TEMPERATURE_KEYS]
    with BagRecorder(path, atmospheric_pa=tool.fluid.atmospheric_pressure_pa, topics=keys,
                     battery=tool.battery) as rec:

        def run(seconds, state, stop=False):
            end = stepper.t + seconds
            while stepper.t < end - 1e-12:
                stepper.step_until(stepper.t + 1e-3)
                out = stepper.outputs()
                heat.advance(stepper, out)
                out.update(heat.fields())
                rec.write_outputs(out['t'], dict(out, tool_state=state))
                if stop and (out['latched'] or out['uv_latched']):
                    return

        rec.write_inputs(0.0, trigger=False, retract=False)
        for _ in range(n):
            run(0.5, 'IDLE')
            heat.press(stepper)
            stepper.set_input(trigger=True)
            rec.write_inputs(stepper.t, trigger=True)
            run(tool.solver.time_limit_s, 'ADVANCING', stop=True)
            run(0.3, 'HOLD')
            stepper.set_input(trigger=False, retract=True)
            rec.write_inputs(stepper.t, trigger=False, retract=True)
            run(3.0, 'RETRACT')
            stepper.set_input(retract=False)
            rec.write_inputs(stepper.t, retract=False)
    return heat.fields()


def test_a_bag_of_the_node_on_a_pack_reads_as_healthy_with_its_pack(tool, thermal, tmp_path):
    """
    The node on a pack records the terminal voltage (BatteryState) and its temperatures.

    Its tool is the packaged calibration, warming (the winding by several kelvin a crimp,
    the oil from 25 degC, 15 K below its calibration temperature).  Told the pack, the
    monitor reads the voltage as the source behind the lumped fit (V + share x I) and the
    temperatures as known: healthy.  Not told, the lumped fit's pack resistance acts on a
    voltage that has already sagged by it, and the tool reads as a low resistance.
    """
    from crimp_twin.bag.reader import read_bag
    path = str(tmp_path / 'pack')
    end = _pack_bag(path, tool, 3)
    assert end['winding_temperature_c'] > 30.0
    rec = read_bag(path, {'battery_voltage': '/battery'})
    crimps = cr.crimps_of(rec, tool.fluid.atmospheric_pressure_pa)
    assert len(crimps) == 3 and crimps[-1].winding_c > crimps[0].winding_c
    share = load_pack('cp2.0').lumped_share_ohm()
    on_pack = Monitor(tool, CONNECTOR, thermal=thermal, pack_share_ohm=share, terminal=True)
    told = _run(on_pack, crimps)
    assert not any(r.alarms for r in told) and all(r.verdict == 'pass' for r in told)
    for p in _estimates(told).values():
        assert p.ci95[0] < 1.0 < p.ci95[1], p
    p = _estimates(_run(Monitor(tool, CONNECTOR, thermal=thermal), crimps))['resistance']
    assert p.ci95[1] < 1.0, p
    with pytest.raises(ValueError, match='the pack takes all'):
        Monitor(tool, CONNECTOR, pack_share_ohm=tool.motor.resistance_ohm, terminal=True)
