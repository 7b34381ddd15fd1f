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
The live monitor node (node/monitor_node.py) against the offline monitor, over DDS.

The same three bags of a synthetic fleet (two crimps of a tool whose leakage drifts, one
with its trigger released early) go through ``monitor BAGS`` and, replayed with a stepped
``/clock`` (node/monitor_replay.py), through the node: the same verdicts and the same wear
estimates.
"""

import json
import os
import signal
import subprocess
import sys
import threading

from crimp_twin.bag.reader import read_bag
from crimp_twin.cli import monitor as cli
from crimp_twin.config import DEFAULT_CONNECTOR, load_tool
from crimp_twin.monitor.core import Monitor
from crimp_twin.node.monitor_node import MonitorNode
from crimp_twin.node.monitor_replay import replay_realtime, replay_stepped
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from helpers import script_module, wait_for
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String
from std_srvs.srv import Trigger

LEAK = 'pump.leakage_conductance_per_circumference_m2_per_pa_s'
INDICES = (3, 6, 7)


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    fleet = script_module('make_reference_bag')
    out = str(tmp_path_factory.mktemp('fleet'))
    fleet.write_fleet(out, 60, ((LEAK, ('linear', 1.0, 3.0)),), rtol=3e-3, indices=INDICES,
                      released={7: 4.0})
    return out


@pytest.fixture(scope='module')
def offline(bags, tmp_path_factory):
    out = tmp_path_factory.mktemp('offline')
    assert cli.main([bags, '--out', str(out), '--quiet']) == 0
    with open(out / 'monitor.json') as fh:
        return json.load(fh)['records']


def test_offline_and_live_monitors_agree_on_the_same_bags(bags, offline, context, tmp_path):
    import yaml
    from crimp_twin.config import default_params_file, read_yaml
    recordings = [read_bag(os.path.join(bags, 'crimp_%03d' % k), required=['trigger'])
                  for k in INDICES]
    doc = read_yaml(default_params_file())   # the serviced tool the reset reads
    doc['pump'][LEAK.split('.')[1]]['value'] *= 1.6
    serviced = str(tmp_path / 'serviced.yaml')
    with open(serviced, 'w') as fh:
        yaml.safe_dump(doc, fh)
    node = MonitorNode(Monitor(load_tool(), DEFAULT_CONNECTOR), namespace='mon_test',
                       context=context,
                       parameter_overrides=[Parameter('use_sim_time', value=True)],
                       reload=lambda path: Monitor(load_tool(path or None), DEFAULT_CONNECTOR,
                                                   baseline_label=path))
    driver = Node('mon_driver', namespace='mon_test', context=context)
    got = {'verdict': [], 'wear': [], 'record': [], 'diagnostics': []}
    qos = node.pub_record.qos_profile
    driver.create_subscription(DiagnosticArray, 'crimp_twin_monitor/verdict',
                               got['verdict'].append, qos)
    driver.create_subscription(DiagnosticArray, 'crimp_twin_monitor/wear',
                               got['wear'].append, qos)
    driver.create_subscription(String, 'crimp_twin_monitor/record',
                               lambda m: got['record'].append(json.loads(m.data)), qos)
    driver.create_subscription(DiagnosticArray, '/diagnostics', got['diagnostics'].append, 10)
    reset = driver.create_client(Trigger, 'crimp_twin_monitor/reset_baseline')
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(driver)
    thread = threading.Thread(target=ex.spin, daemon=True)
    thread.start()
    try:
        records = replay_stepped(recordings, node, driver, timeout_s=20.0)
        wait_for(lambda: len(got['record']) >= len(INDICES), 'a record per crimp', 10.0)
        assert reset.wait_for_service(timeout_sec=10.0)
        first = node.monitor
        node.set_parameters([Parameter('baseline', value=serviced)])
        answer = reset.call_async(Trigger.Request())
        # the reset runs the serviced baseline's reference crimp before it answers
        wait_for(answer.done, "the reset's answer", 60.0)
        assert answer.result().success and 'cleared' in answer.result().message
        assert serviced in answer.result().message and node.monitor is not first
        assert node.monitor.baselines[0] == pytest.approx(1.6 * first.baselines[0])
        cleared = node.monitor.parameter_states()
    finally:
        ex.shutdown(timeout_sec=5.0)
        thread.join(timeout=5.0)
        driver.destroy_node()
        node.destroy_node()
    assert [r.verdict for r in records] == [r['verdict'] for r in offline]
    assert [r.reason for r in records] == [r['reason'] for r in offline]
    assert [r['reason'] for r in offline] == ['', '', 'trigger released early']
    for live, off in zip(records, offline):
        assert live.used == off['used']
        assert live.features.get('strokes') == off['features'].get('strokes')
        for p, q in zip(live.parameters, off['parameters']):
            assert p.multiplier == pytest.approx(q['multiplier'], rel=1e-9)
            assert list(p.ci95) == pytest.approx(q['ci95'], rel=1e-9)
    assert offline[1]['parameters'][0]['multiplier'] > 1.05   # the leakage did move
    # what the node published: stamped, ERROR for the failed crimp, per parameter wear
    assert len(got['verdict']) == len(INDICES)
    levels = [m.status[0].level for m in got['verdict']]
    assert levels == [DiagnosticStatus.OK, DiagnosticStatus.OK, DiagnosticStatus.ERROR]
    assert 'trigger released early' in got['verdict'][2].status[0].message
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in got['verdict']]
    assert stamps == sorted(stamps) and stamps[0] > 1.7e9   # the recording's clock
    assert [s.name.split(': ')[-1] for s in got['wear'][0].status] == \
        ['wear leakage', 'wear resistance']
    assert [r['crimp'] for r in got['record']] == [1, 2, 3]
    assert any(m.status and 'wear leakage' in m.status[0].name for m in got['diagnostics'])
    assert [p.status for p in cleared] == ['cleared', 'cleared']


def test_a_clock_that_steps_back_starts_a_new_crimp_and_says_so(bags, context):
    """Issue 29.7: the same bag played twice (a loop) gave no verdict the second time."""
    rec = read_bag(os.path.join(bags, 'crimp_%03d' % INDICES[0]), required=['trigger'])
    node = MonitorNode(Monitor(load_tool(), DEFAULT_CONNECTOR), namespace='mon_loop',
                       context=context,
                       parameter_overrides=[Parameter('use_sim_time', value=True)])
    driver = Node('mon_loop_driver', namespace='mon_loop', context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(driver)
    thread = threading.Thread(target=ex.spin, daemon=True)
    thread.start()
    try:
        first = replay_stepped([rec], node, driver, timeout_s=20.0)
        # before: every input of the second pass lay below the buffered stamps, dropped
        # unsaid, and replay_stepped timed out waiting for them
        second = replay_stepped([rec], node, driver, timeout_s=20.0)
    finally:
        ex.shutdown(timeout_sec=5.0)
        thread.join(timeout=5.0)
        driver.destroy_node()
        node.destroy_node()
    assert node.clock_steps_back == 1
    assert len(first) == len(second) == 1
    assert second[0].verdict == first[0].verdict == 'pass'
    assert second[0].features.get('strokes') == first[0].features.get('strokes')


def test_the_buffers_stay_bounded_while_the_tool_idles(context):
    """Issue 29.7: the buffers were trimmed only after a judged crimp."""
    from crimp_twin.node import monitor_node
    from sensor_msgs.msg import FluidPressure
    from std_msgs.msg import Float64
    node = MonitorNode(Monitor(load_tool(), DEFAULT_CONNECTOR), namespace='mon_idle',
                       context=context)
    try:
        rate_hz, span_s = 100, 30.0
        node._on_input('battery_voltage', Float64(data=18.0), {'source_timestamp': 10**9})
        for k in range(int(rate_hz * span_s)):
            msg = FluidPressure(fluid_pressure=101325.0)
            t_ns = 10**9 + k * 10**9 // rate_hz
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 10**9)
            node._on_input('cylinder_pressure', msg)
            if k % rate_hz == 0:
                node._check_due()  # (the node's 20 Hz timer, here once a second)
        node._check_due()
        ts = node.buffers['cylinder_pressure'][0]
        # what KEEP_S holds at 100 Hz, not the 3000 samples of 30 s
        assert len(ts) <= rate_hz * monitor_node.KEEP_S + 1
        assert (ts[-1] - ts[0]) * 1e-9 == pytest.approx(monitor_node.KEEP_S, abs=0.011)
        assert node.buffers['battery_voltage'][1] == [18.0]  # the value in force is kept
    finally:
        node.destroy_node()


def test_the_live_monitor_takes_the_recorded_temperatures(context):
    """Issue 31 item 5: winding and oil temperatures, where the tool publishes them."""
    from crimp_twin.monitor import crimps as cr
    from sensor_msgs.msg import Temperature
    node = MonitorNode(Monitor(load_tool(), DEFAULT_CONNECTOR), namespace='mon_heat',
                       context=context)
    try:
        for key, value in (('winding_temperature', 50.5), ('oil_temperature', 33.0)):
            for k, t_c in enumerate((value - 1.0, value)):
                msg = Temperature(temperature=t_c)
                msg.header.stamp.sec = 1 + k
                node._on_input(key, msg)
        rec = node.recording()
        assert cr.at_press(rec, 'winding_temperature', 2 * 10**9 + 1) == 50.5
        assert cr.at_press(rec, 'oil_temperature', 10**9 + 1) == 32.0
        assert rec.series['oil_temperature'].msgtype == 'sensor_msgs/msg/Temperature'
    finally:
        node.destroy_node()


def test_ros2_run_monitor_out_dir_writes_the_outputs_into_dir(bags, context, tmp_path):
    """The live monitor's ``--out DIR`` (no bags): DIR was taken for a bag (issue 28)."""
    rec = read_bag(os.path.join(bags, 'crimp_%03d' % INDICES[0]), required=['trigger'])
    out = tmp_path / 'live'   # created by the monitor
    topics = ['--map=%s=/mon_out/%s' % (k, k) for k in
              ('trigger', 'battery_voltage', 'cylinder_pressure', 'ram', 'motor_current')]
    # the option values (DIR, KEY=TOPIC) are no bags: the live node, not the offline verb
    # (--no-diagnose: the wear filter alone starts sooner; test_ros2_faults runs the default)
    proc = subprocess.Popen([sys.executable, '-m', 'crimp_twin', 'monitor', '--no-diagnose',
                             '--out', str(out)]
                            + [a for t in topics for a in t.split('=', 1)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    driver = Node('mon_out_driver', namespace='mon_out', context=context)

    def alive_and(condition):
        def check():
            assert proc.poll() is None, proc.communicate()  # the monitor died: say why
            return condition()
        return check
    try:
        # (the monitor's reference crimp runs first)
        wait_for(alive_and(lambda: driver.count_subscribers('/mon_out/trigger') > 0),
                 'the live monitor to subscribe', 120.0)
        replay_realtime([rec], driver)
        wait_for(alive_and((out / 'monitor.json').exists),
                 'the outputs written into %s' % out, 60.0)
    finally:
        driver.destroy_node()
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert sorted(os.listdir(out)) == ['monitor.csv', 'monitor.json', 'trend.png']
    with open(out / 'monitor.json') as fh:
        records = json.load(fh)['records']
    assert [r['crimp'] for r in records] == [1]
