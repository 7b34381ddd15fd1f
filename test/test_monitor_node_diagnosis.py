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
The live monitor names the failed part (issue 32): its diagnosis over DDS.

Two crimps of the fleet writer (scripts/make_reference_bag.py), the second with the tool's
pressure sensor stuck at 0 bar (model/faults.py, injected at 14 s on the fleet's clock),
its trigger let go at 4 s, replayed with a stepped ``/clock`` into a MonitorNode built as
``ros2 run crimp_twin monitor`` builds it (the live verb's default: with a diagnoser).
The first crimp is healthy (diagnosis OK), the second names the sensor: WARN on
/diagnostics, ``alarms`` in the record on ``~/record`` and in ``--out``'s monitor.json and
monitor.csv, the wear filter's own alarms apart; ``~/reset_baseline`` clears the diagnosis.
"""

import argparse
import csv
import json
import os
import threading

from crimp_twin.bag.reader import read_bag
from crimp_twin.cli import monitor as cli
from crimp_twin.monitor.service import build_monitor
from crimp_twin.node.monitor_node import MonitorNode
from crimp_twin.node.monitor_replay import replay_stepped
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from helpers import script_module, wait_for
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String
from std_srvs.srv import Trigger

STUCK_AT_S = 14.0    # after crimp 0 (its cutoff near 11.4 s), before crimp 1 (at 15 s)


def live_args(argv=()):
    parser = argparse.ArgumentParser()
    cli.add_live_arguments(parser)
    return parser.parse_args(list(argv))


def test_the_live_verb_diagnoses_by_default():
    assert live_args().diagnose is True
    assert live_args(['--no-diagnose']).diagnose is False


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    from crimp_twin.model.faults import parse
    fleet = script_module('make_reference_bag')
    out = str(tmp_path_factory.mktemp('stuck_fleet'))
    fleet.write_fleet(out, 2, rtol=3e-3, released={1: 4.0},
                      faults=(parse('sensor:stuck:0:%g:0' % STUCK_AT_S),))
    return out


def _diagnosis_statuses(arrays):
    return [s for m in arrays for s in m.status if s.name.endswith(': diagnosis')]


def test_the_live_monitor_names_a_stuck_sensor_on_diagnostics_and_in_its_record(
        bags, context, tmp_path):
    recordings = [read_bag(os.path.join(bags, 'crimp_%03d' % k), required=['trigger'])
                  for k in (0, 1)]
    monitor = build_monitor(live_args())
    assert monitor.diagnoser is not None
    out = tmp_path / 'live'
    out.mkdir()
    node = MonitorNode(monitor, namespace='mon_diag', context=context, out_dir=str(out),
                       parameter_overrides=[Parameter('use_sim_time', value=True)])
    driver = Node('mon_diag_driver', namespace='mon_diag', context=context)
    got = {'record': [], 'diagnostics': []}
    driver.create_subscription(String, 'crimp_twin_monitor/record',
                               lambda m: got['record'].append(json.loads(m.data)),
                               node.pub_record.qos_profile)
    driver.create_subscription(DiagnosticArray, '/diagnostics', got['diagnostics'].append, 10)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(driver)
    thread = threading.Thread(target=ex.spin, daemon=True)
    thread.start()
    try:
        wait_for(lambda: _diagnosis_statuses(got['diagnostics']),
                 'the diagnosis on /diagnostics before any crimp', 30.0)
        before = _diagnosis_statuses(got['diagnostics'])[0]
        records = replay_stepped(recordings, node, driver, timeout_s=30.0)
        wait_for(lambda: len(got['record']) >= 2, 'a record per crimp', 30.0)
        wait_for(lambda: any(s.level == DiagnosticStatus.WARN
                             for s in _diagnosis_statuses(got['diagnostics'])),
                 'the diagnosis WARN on /diagnostics', 30.0)
        # the service reset clears the diagnosis's window with the wear state
        reset = driver.create_client(Trigger, 'crimp_twin_monitor/reset_baseline')
        assert reset.wait_for_service(timeout_sec=30.0)
        seen = len(got['diagnostics'])
        answer = reset.call_async(Trigger.Request())
        wait_for(answer.done, "the reset's answer", 30.0)
        assert answer.result().success
        wait_for(lambda: any(s.message == 'no crimp yet' for s in
                             _diagnosis_statuses(got['diagnostics'][seen:])),
                 'the diagnosis cleared on /diagnostics', 30.0)
        assert node.monitor.diagnoser.residuals == [] and node.monitor.records == []
    finally:
        ex.shutdown(timeout_sec=5.0)
        thread.join(timeout=5.0)
        driver.destroy_node()
        node.destroy_node()
    assert before.level == DiagnosticStatus.OK and before.message == 'no crimp yet'
    healthy, stuck = records
    assert healthy.diagnosis.status == 'ok' and healthy.alarms == []
    assert stuck.diagnosis.causes == ['pressure sensor']
    assert stuck.alarms == ['pressure sensor'] and stuck.new_alarms == ['pressure sensor']
    assert 'stuck at 0.0 bar' in stuck.diagnosis.message
    assert stuck.verdict == 'fail' and stuck.state == 'alarm'
    # /diagnostics: OK after the healthy crimp, WARN naming the sensor after the stuck one
    by_crimp = {}
    for s in _diagnosis_statuses(got['diagnostics']):
        values = {kv.key: kv.value for kv in s.values}
        by_crimp.setdefault(values['crimp'], []).append((s.level, values, s.message))
    assert {level for level, _, _ in by_crimp['1']} == {DiagnosticStatus.OK}
    level, values, message = by_crimp['2'][0]
    assert level == DiagnosticStatus.WARN and values['causes'] == 'pressure sensor'
    assert values['alarms'] == 'pressure sensor' and 'stuck at 0.0 bar' in message
    assert values['diagnosis'] == message
    # ~/record and --out carry the same
    assert [r['alarms'] for r in got['record']] == [[], ['pressure sensor']]
    assert got['record'][1]['diagnosis']['causes'] == ['pressure sensor']
    assert 'wear_alarms' in got['record'][1]
    doc = json.loads((out / 'monitor.json').read_text())
    assert [r['alarms'] for r in doc['records']] == [[], ['pressure sensor']]
    assert doc['state'] == 'alarm' and list(doc['alarms']) == ['pressure sensor']
    assert doc['alarms']['pressure sensor']['first_credible_crimp'] == 2
    with open(out / 'monitor.csv') as fh:
        rows = list(csv.DictReader(fh))
    assert [r['alarms'] for r in rows] == ['', 'pressure sensor']
    assert rows[1]['diagnosis'].startswith('pressure sensor stuck at 0.0 bar')
    assert rows[1]['wear_alarms'] == ''
