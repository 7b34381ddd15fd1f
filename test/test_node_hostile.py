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
The node against a hostile peer or a careless user: every value it accepts, it runs with.

Each test spins the node in its own thread with ``spin_once``, so an exception from a
callback (a tick that cannot stamp its messages, a service that raises) fails the test
where it happens instead of silently ending a background executor.
"""

import math
import time

from crimp_twin.config import DEFAULT_CONNECTOR
from crimp_twin.model.params import ParamError
from crimp_twin.node import settings
from crimp_twin.node.sim_node import SimNode
from crimp_twin.twin import realtime
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

TINY = 5e-324  # the smallest positive double
WAIT_S = 60.0


def spin_ticks(node, executor, n=3, timeout=WAIT_S):
    """Spin until the node has ticked ``n`` more times; its callbacks raise into the test."""
    start, deadline = node.stats.total.ticks, time.monotonic() + timeout
    while node.stats.total.ticks < start + n:
        assert time.monotonic() < deadline, 'the node stopped ticking'
        executor.spin_once(timeout_sec=0.05)


def numeric_extremes(node):
    """Return {name: [declared low, declared high, TINY, ...]} of the node's number ranges."""
    out = {}
    for name in sorted(node.list_parameters([], 0).names):
        described = node.describe_parameter(name)
        if described.floating_point_range:
            (span,) = described.floating_point_range
            low, high = span.from_value, span.to_value
            out[name] = [low, high, TINY, math.nextafter(low, math.inf), -TINY]
    return out


def test_every_runtime_value_the_node_accepts_it_runs_with(context):
    node = SimNode(node_name='hostile_params', namespace='hostile', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        spin_ticks(node, executor)
        extremes = numeric_extremes(node)
        assert set(extremes) == {'cutoff_pressure_bar', 'initial_voltage_v', 'max_lag_s',
                                 'publish_rate_hz', 'real_time_factor',
                                 # the pack's (issue 31): read-only, and ~/swap_battery's
                                 'ambient_temperature_c', 'swap_battery_soc',
                                 'swap_battery_temperature_c'}
        tried = accepted = 0
        # alone, and beside the other pacing settings at their ends (max_lag_s at its top
        # lets the real-time factor reach its own)
        backdrops = [{}, {'max_lag_s': settings.MAX_LAG_MAX_S, 'publish_rate_hz': 1000.0}]
        for backdrop in backdrops:
            for name, values in extremes.items():
                if node.describe_parameter(name).read_only:
                    continue
                for value in values:
                    changes = dict(backdrop, **{name: value})
                    results = node.set_parameters_atomically(
                        [Parameter(k, value=float(v)) for k, v in changes.items()])
                    tried += 1
                    if results.successful:
                        accepted += 1
                        spin_ticks(node, executor, 2)  # alive, ticking at these values
                    else:
                        assert results.reason
                    # back to the defaults (always accepted together)
                    assert node.set_parameters_atomically([
                        Parameter('max_lag_s', value=settings.DEFAULT_MAX_LAG_S),
                        Parameter('publish_rate_hz', value=settings.DEFAULT_PUBLISH_RATE_HZ),
                        Parameter('real_time_factor', value=settings.DEFAULT_REAL_TIME_FACTOR),
                        Parameter('cutoff_pressure_bar', value=690.0)]).successful
        assert accepted > 10 and tried > accepted  # both kinds happened
        assert node.fault is None
        spin_ticks(node, executor)
    finally:
        executor.shutdown(timeout_sec=5.0)
        node.destroy_node()


@pytest.mark.parametrize('name', ['initial_voltage_v', 'cutoff_pressure_bar',
                                  'publish_rate_hz', 'real_time_factor', 'max_lag_s'])
def test_every_start_value_the_node_accepts_it_runs_with(context, name):
    probe = SimNode(node_name='hostile_probe_%s' % name, namespace='hostile', context=context)
    values = numeric_extremes(probe)[name]
    probe.destroy_node()
    for value in values:
        try:
            node = SimNode(node_name='hostile_start', namespace='hostile', context=context,
                           parameter_overrides=[
                               Parameter('max_lag_s', value=settings.MAX_LAG_MAX_S),
                               Parameter(name, value=float(value))])
        except ParamError as exc:
            assert name in str(exc)
            continue
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        try:
            spin_ticks(node, executor)
            assert node.fault is None
        finally:
            executor.shutdown(timeout_sec=5.0)
            node.destroy_node()


def test_model_clock_stamps_stay_within_what_a_ros_stamp_carries():
    rtf = settings.RTF_MIN
    clock = realtime.ModelClock(1_700_000_000 * 10**9, 0.0, rtf)
    # a model time max_lag_s plus a sample ahead of the anchor, the farthest a stamp is
    far = clock.clock_ns(settings.MAX_LAG_MAX_S + 1e-3)
    assert 0 < far < 2**63
    # and the arithmetic itself saturates rather than overflow, whatever it is given
    assert realtime.ModelClock(0, 0.0, TINY).clock_ns(1.0) == 2**63 - 1
    assert realtime.ModelClock(10**18, 0.0, TINY).clock_ns(-1.0) == 0


def test_a_forward_clock_jump_is_a_jump_not_missed_periods(context):
    from builtin_interfaces.msg import Time as TimeMsg
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    node = SimNode(node_name='hostile_jump', namespace='jump', context=context,
                   parameter_overrides=[Parameter('use_sim_time', value=True)])
    driver = Node('jump_clock', namespace='jump', context=context)
    clock_pub = driver.create_publisher(Clock, '/clock', 10)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(driver)
    now = [500 * 10**9]

    def step(by_ns):
        now[0] += by_ns
        ticks = node.stats.total.ticks
        clock_pub.publish(Clock(clock=TimeMsg(sec=now[0] // 10**9, nanosec=now[0] % 10**9)))
        deadline = time.monotonic() + WAIT_S
        while node.stats.total.ticks <= ticks:
            assert time.monotonic() < deadline, 'no tick at %d ns' % now[0]
            executor.spin_once(timeout_sec=0.05)

    try:
        deadline = time.monotonic() + WAIT_S
        while clock_pub.get_subscription_count() == 0:
            assert time.monotonic() < deadline
            executor.spin_once(timeout_sec=0.05)
        for _ in range(5):
            step(10**7)
        t_before = node.stepper.t
        step(10**9 * 10**9)  # the attack: /clock 1e9 s ahead
        for _ in range(5):
            step(10**7)
        values = node.diagnostic_values()
    finally:
        executor.shutdown(timeout_sec=5.0)
        driver.destroy_node()
        node.destroy_node()
    assert values['clock_jumps'] == 1
    assert values['last_clock_jump_s'] == pytest.approx(1e9, rel=1e-6)
    assert values['missed_periods'] == 0 and values['jump_aheads'] == 0
    # the model carried on from its state: five more ticks of model time, not 1e9 s
    assert node.stepper.t == pytest.approx(t_before + 0.05, abs=0.011)
    assert node.fault is None


def test_clock_jump_rule():
    assert realtime.clock_jump_s(10**7, 10**7) == 0.0
    assert realtime.clock_jump_s(5 * 10**9, 10**7) == 0.0  # a late tick, not a jump
    assert realtime.clock_jump_s(-1, 10**7) == pytest.approx(-1e-9)
    assert realtime.clock_jump_s(10**18, 10**7) == pytest.approx(1e9)
    # a starved process: clock and steady clock advanced alike, however long
    assert realtime.clock_jump_s(100 * 10**9, 99 * 10**9) == 0.0


def _spin_until(executor, predicate, what, timeout=WAIT_S):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, 'timed out waiting for %s' % what
        executor.spin_once(timeout_sec=0.05)


def test_200_concurrent_resets_are_all_answered(context):
    from rclpy.node import Node
    from std_srvs.srv import Trigger

    node = SimNode(node_name='hostile_reset', namespace='burst', context=context)
    caller = Node('burst_caller', namespace='burst', context=context)
    client = caller.create_client(Trigger, 'hostile_reset/reset')  # rmw's default QoS
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(caller)
    try:
        _spin_until(executor, client.service_is_ready, 'the reset service')
        futures = [client.call_async(Trigger.Request()) for _ in range(200)]
        deadline = time.monotonic() + WAIT_S
        while not all(f.done() for f in futures) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        answered = sum(f.done() for f in futures)
        assert answered == 200, 'only %d of 200 concurrent resets answered' % answered
        assert all(f.result().success for f in futures)
        spin_ticks(node, executor)
    finally:
        executor.shutdown(timeout_sec=5.0)
        caller.destroy_node()
        node.destroy_node()


def test_two_sims_of_one_name_in_one_namespace_are_warned_about(context):
    first = SimNode(namespace='twins', context=context)
    second = SimNode(namespace='twins', context=context)
    other = SimNode(namespace='twins_other', context=context)
    executor = SingleThreadedExecutor(context=context)
    for node in (first, second, other):
        executor.add_node(node)
    try:
        _spin_until(executor, lambda: first.duplicate_name and second.duplicate_name,
                    'both twins to see each other in the graph')
        assert not other.duplicate_name
        assert first.diagnostic_values()['duplicate_node_name'] is True
    finally:
        executor.shutdown(timeout_sec=5.0)
        for node in (first, second, other):
            node.destroy_node()


def test_a_burst_of_lifecycle_requests_is_answered_in_full(context):
    from crimp_twin.node.managed import ManagedSimNode
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    from rclpy.node import Node

    node = ManagedSimNode(node_name='hostile_managed', namespace='burst', context=context)
    caller = Node('lifecycle_caller', namespace='burst', context=context)
    change = caller.create_client(ChangeState, 'hostile_managed/change_state')
    get = caller.create_client(GetState, 'hostile_managed/get_state')
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(caller)
    try:
        _spin_until(executor, lambda: change.service_is_ready() and get.service_is_ready(),
                    'the lifecycle services')
        # 40 activations of an unconfigured node: each one refused, none left unanswered
        futures = [change.call_async(ChangeState.Request(
            transition=Transition(id=Transition.TRANSITION_ACTIVATE))) for _ in range(40)]
        futures += [get.call_async(GetState.Request()) for _ in range(40)]
        deadline = time.monotonic() + WAIT_S
        while not all(f.done() for f in futures) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        answered = sum(f.done() for f in futures)
        assert answered == 80, 'only %d of 80 lifecycle requests answered' % answered
        assert not any(f.result().success for f in futures[:40])
        assert {f.result().current_state.label for f in futures[40:]} == {'unconfigured'}
        # and the lifecycle still works through the same services
        done = change.call_async(ChangeState.Request(transition=Transition(
            id=Transition.TRANSITION_CONFIGURE)))
        _spin_until(executor, done.done, 'configure')
        assert done.result().success
    finally:
        executor.shutdown(timeout_sec=5.0)
        caller.destroy_node()
        node.destroy_node()


class Peer:
    """A second DDS participant (a context of its own): what a hostile peer can send."""

    def __init__(self, namespace):
        import rclpy
        from rclpy.node import Node
        from rosgraph_msgs.msg import Clock
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = Node('peer', namespace=namespace, context=self.context)
        self.clock = self.node.create_publisher(Clock, '/clock', 10)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def close(self):
        import rclpy
        self.executor.shutdown(timeout_sec=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def publish_clock(self, sec, nanosec=0):
        from builtin_interfaces.msg import Time as TimeMsg
        from rosgraph_msgs.msg import Clock
        self.clock.publish(Clock(clock=TimeMsg(sec=sec, nanosec=nanosec)))


def refused_by(node):
    """Return the /clock messages ``node`` refused (None: it has no guard)."""
    guard = getattr(node, 'clock_guard', None)
    return None if guard is None else guard.refused


def _spin_both(executor, peer, predicate, what, timeout=WAIT_S):
    """Spin the node under test (its callbacks raise into the test) and the peer."""
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, 'timed out waiting for %s' % what
        executor.spin_once(timeout_sec=0.02)
        peer.executor.spin_once(timeout_sec=0.0)


def _send_until(executor, peer, send, predicate, what, timeout=WAIT_S, every_s=0.5):
    """
    Send (``send()``) until ``predicate`` holds, again every ``every_s`` while it does not.

    rclpy's /clock subscription is best effort, depth 1: a message sent as the peer first
    sees the subscription may be lost before the subscriber has matched the publisher.
    """
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, 'timed out waiting for %s' % what
        send()
        until = time.monotonic() + every_s
        while not predicate() and time.monotonic() < until:
            executor.spin_once(timeout_sec=0.02)
            peer.executor.spin_once(timeout_sec=0.0)


@pytest.mark.parametrize('sim_time_first', [False, True])
def test_a_clock_message_of_negative_seconds_does_not_end_the_sim(context, sim_time_first):
    """Issue 29.1: /clock sec=-1 raised in rclpy's time source and ended spin()."""
    ns = 'clock_attack_%d' % sim_time_first
    overrides = [] if sim_time_first else [Parameter('use_sim_time', value=True)]
    node = SimNode(namespace=ns, context=context, parameter_overrides=overrides)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    peer = Peer(ns)
    try:
        if sim_time_first:  # the peer turns use_sim_time on, through the parameter service
            from rclpy.parameter_client import AsyncParameterClient
            client = AsyncParameterClient(peer.node, '/%s/crimp_twin' % ns)
            _spin_both(executor, peer, lambda: client.services_are_ready(),
                       'the parameter services')
            future = client.set_parameters([Parameter('use_sim_time', value=True)])
            _spin_both(executor, peer, future.done, 'the parameter set')
            assert future.result().results[0].successful
        _spin_both(executor, peer, lambda: peer.clock.get_subscription_count() > 0,
                   'the /clock subscription')
        peer.publish_clock(100)
        _spin_both(executor, peer, lambda: node.get_clock().now().nanoseconds == 100 * 10**9,
                   'the clock at 100 s')
        ticks = node.stats.total.ticks
        peer.publish_clock(-1)  # the attack (before: ValueError out of spin_once)
        _spin_both(executor, peer, lambda: refused_by(node) == 1, 'the refused /clock message')
        assert node.get_clock().now().nanoseconds == 100 * 10**9  # the clock held its time
        peer.publish_clock(101)  # (/clock is depth 1: after the attack was taken)
        _spin_both(executor, peer, lambda: node.get_clock().now().nanoseconds == 101 * 10**9
                   and node.stats.total.ticks > ticks, 'a tick on the next valid /clock')
        values = node.diagnostic_values()
        assert values['clock_refused'] == 1 and node.fault is None
        assert node.clock_guard.last.startswith('/clock -1 s 0 ns refused')
    finally:
        peer.close()
        executor.shutdown(timeout_sec=5.0)
        node.destroy_node()


def test_a_clock_message_of_negative_seconds_does_not_end_the_live_monitor(context):
    from crimp_twin.config import load_tool
    from crimp_twin.monitor.core import Monitor
    from crimp_twin.node.monitor_node import MonitorNode
    node = MonitorNode(Monitor(load_tool(), DEFAULT_CONNECTOR), namespace='clock_mon',
                       context=context,
                       parameter_overrides=[Parameter('use_sim_time', value=True)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    peer = Peer('clock_mon')
    try:
        _spin_both(executor, peer, lambda: peer.clock.get_subscription_count() > 0,
                   'the /clock subscription')
        # a valid /clock taken first: the subscriber has matched the peer's publisher
        _send_until(executor, peer, lambda: peer.publish_clock(3),
                    lambda: node.get_clock().now().nanoseconds == 3 * 10**9, 'the /clock at 3 s')
        _send_until(executor, peer, lambda: peer.publish_clock(-1, 5),  # before: ValueError
                    lambda: (refused_by(node) or 0) >= 1, 'the refused /clock message')
        refused = refused_by(node)
        assert node.get_clock().now().nanoseconds == 3 * 10**9  # the clock held its time
        _send_until(executor, peer, lambda: peer.publish_clock(7),
                    lambda: node.get_clock().now().nanoseconds == 7 * 10**9,
                    'the next valid /clock')
        assert node.clock_guard.refused == refused  # the valid ones are taken
    finally:
        peer.close()
        executor.shutdown(timeout_sec=5.0)
        node.destroy_node()
