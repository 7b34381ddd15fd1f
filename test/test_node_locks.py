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
The node's lock holes, closed: each test fails if its path touches the twin unlocked.

The twin refuses a caller that does not hold the node's model lock (``OwnedLock``), so a
teardown, a bag-thread callback or a result path that skips the lock raises here instead
of racing the tick.  And what the node sets for its whole process is given back by the
last node of the process.
"""

import gc
import os
import sys
import threading

from crimp_twin.node import action, ticker
from crimp_twin.node.sim_node import SimNode
import helpers
import rclpy
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.parameter import Parameter
from test_node_faults import wait_for, WAIT_S


def test_destroy_ends_a_running_goal_under_the_model_lock(context):
    node = SimNode(node_name='crimp_twin_locks_destroy', context=context)
    destroyed = False
    try:
        with node.lock:
            node.twin.start_goal().claimed = True  # a goal the tick drives
        assert node.goal_running()
        node.destroy_node()  # (ended it without the lock before: the twin refused it)
        destroyed = True
        assert node.twin.goal is None and not node.lock.held()
    finally:
        if not destroyed:
            node.destroy_node()


def test_a_failed_write_stops_the_recording_under_the_model_lock(context, tmp_path):
    node = SimNode(node_name='crimp_twin_locks_bag', context=context, parameter_overrides=[
        Parameter('record_bag', value=str(tmp_path / 'run'))])
    seen = []
    detach = node.recording._detach

    def watched():
        seen.append((threading.current_thread().name, node.lock.held()))
        return detach()

    try:
        with node.lock:
            recorder = node.recording.recorder
            node.recording._detach = watched

            def broken(*args, **kwargs):
                raise OSError('disk full')
            recorder.write_outputs = broken  # the next tick's write fails in the bag thread
        wait_for(lambda: node.recording.recorder is None, 'the recording to stop')
        name, held = seen[0]
        assert name.startswith('crimp_twin-bag') and held
        assert node.stats.total.ticks > 0 and node.fault is None  # the node ticks on
    finally:
        node.destroy_node()


def test_an_action_result_is_delivered_on_the_executor(interfaces, monkeypatch):
    crimp_type, _ = interfaces
    resolved = []

    class Watched(action.Future):

        def set_result(self, result):
            resolved.append(threading.current_thread().name)
            super().set_result(result)

    monkeypatch.setattr(action, 'Future', Watched)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = SimNode(node_name='crimp_twin', namespace='/locks_act', context=context,
                   parameter_overrides=[Parameter('cutoff_pressure_bar', value=30.0),
                                        Parameter('real_time_factor', value=4.0),
                                        Parameter('max_lag_s', value=5.0)])
    client_node = Node('locks_cell', namespace='/locks_act', context=context)
    client = ActionClient(client_node, crimp_type, 'crimp_twin/crimp')
    spinning = helpers.Spinning(context, (node, client_node),
                                names=('sim-executor', 'cell-executor'))
    try:
        assert node.ticking.thread is not None  # the tick runs in a thread of its own
        assert client.wait_for_server(timeout_sec=WAIT_S)
        goal = client.send_goal_async(crimp_type.Goal(cutoff_pressure_pa=40e5))
        wait_for(goal.done, 'the goal response')
        handle = goal.result()
        assert handle.accepted
        result = handle.get_result_async()
        wait_for(result.done, 'the result')
        assert result.result().result.outcome == 'cutoff'
        # ended by the tick thread, resolved by the node's executor
        assert resolved == ['sim-executor']
    finally:
        spinning.stop()
        client.destroy()
        client_node.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_the_last_node_gives_the_process_settings_back(context):
    held, switch_s = ticker.PROCESS.count, sys.getswitchinterval()
    policy = os.sched_getscheduler(0) if hasattr(os, 'sched_getscheduler') else None
    first = SimNode(node_name='crimp_twin_locks_p1', context=context, parameter_overrides=[
        Parameter('publish_rate_hz', value=1000.0)])
    try:
        second = SimNode(node_name='crimp_twin_locks_p2', context=context)
        try:
            assert ticker.PROCESS.count == held + 2
            assert sys.getswitchinterval() <= ticker.SWITCH_SHARE * 1e-3 + 1e-12
            assert gc.get_freeze_count() > 0
        finally:
            second.destroy_node()
        assert ticker.PROCESS.count == held + 1  # the first still ticks: still held
        assert sys.getswitchinterval() <= ticker.SWITCH_SHARE * 1e-3 + 1e-12
    finally:
        first.destroy_node()
    assert ticker.PROCESS.count == held
    if held == 0:  # (no other node of this process ticks: all given back)
        assert sys.getswitchinterval() == switch_s and gc.get_freeze_count() == 0
    if policy is not None:  # the tick thread's SCHED_FIFO was its own
        assert os.sched_getscheduler(0) == policy
