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
The crimp_twin node in-process, over DDS on loopback (test/conftest.py sets the domain).

One rclpy context and one node for the module, spun in a background thread; a probe
node in a second thread plays the other ROS tools (its own publishers, subscriptions,
service and parameter clients).  The node runs with a 30 bar cutoff and a real-time
factor of 4 so a crimp takes about a second of wall time.  Nothing here asserts a
timing figure: bench/node_bench.py measures those.
"""

import collections
import json
import math
import os
import threading
import time
import types

from crimp_twin.bag import reader
from crimp_twin.bag.topics import BY_KEY
from crimp_twin.cli import validate
from crimp_twin.config import load_tool
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.params import ParamError
from crimp_twin.model.simulate import IntegrationError
from crimp_twin.node import settings
from crimp_twin.node.sim_node import COMMAND_QOS, SimNode, STATE_QOS, WITH_MESSAGE_INFO
from crimp_twin.twin import realtime
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import helpers
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Bool, Float64, String
from std_srvs.srv import Trigger

CUTOFF_BAR = 30.0
RTF = 4.0
# the paper's reading (battery_voltage an ideal source, Eq. 5's current): the nodes that
# are compared with the offline crimp, or driven by the voltage topic (the default: pack)
IDEAL = Parameter('battery_source', value='ideal')
ATM = 101325.0
WAIT_S = 30.0
QUIET_S = 0.5  # [s] of no input arriving: the probe's messages have all landed


def wait_for(predicate, what, timeout=WAIT_S):
    helpers.wait_for(predicate, what, timeout)


class Probe(Node):
    """The rest of the ROS graph: inputs to the twin, and everything it publishes."""

    def __init__(self, context, namespace=None):
        super().__init__('crimp_probe', context=context, namespace=namespace)
        self.pub_trigger = self.create_publisher(Bool, 'trigger', COMMAND_QOS)
        self.pub_retract = self.create_publisher(Bool, 'retract', COMMAND_QOS)
        self.pub_voltage = self.create_publisher(Float64, 'battery_voltage', COMMAND_QOS)
        self.states = []
        self.diagnostics = []
        self.latest = {}
        self.counts = collections.Counter()
        self.cylinder = collections.deque(maxlen=2000)
        sensor = 10  # a default subscriber (reliable): REP 2003, the node's default streams
        for topic, kind in (('pump_pressure', FluidPressure), ('cylinder_pressure', FluidPressure),
                            ('pressure_sensor', FluidPressure), ('ram', JointState),
                            ('motor', JointState), ('motor_current', Float64),
                            ('energy', Float64)):
            self.create_subscription(kind, topic, self._keeper(topic), sensor)
        self.create_subscription(String, 'tool_state', lambda m: self.states.append(m.data),
                                 STATE_QOS)
        self.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append, 10)
        self.reset_client = self.create_client(Trigger, '/crimp_twin/reset')
        self.params = AsyncParameterClient(self, 'crimp_twin')

    def _keeper(self, topic):
        def keep(msg):
            self.latest[topic] = msg
            self.counts[topic] += 1
            if topic == 'cylinder_pressure':
                self.cylinder.append(msg.fluid_pressure)
        return keep

    @property
    def state(self):
        return self.states[-1] if self.states else None

    def value(self, topic):
        msg = self.latest[topic]
        if isinstance(msg, FluidPressure):
            return msg.fluid_pressure
        if isinstance(msg, JointState):
            return msg.position[0]
        return msg.data

    def fresh(self, topic):
        """Return the value of the next message on ``topic``."""
        n = self.counts[topic]
        wait_for(lambda: self.counts[topic] > n, 'a message on %s' % topic)
        return self.value(topic)


class Rig:
    """The twin under test and the probe, with the moves of an operator."""

    def __init__(self, node, probe):
        self.node = node
        self.probe = probe

    def press(self, trigger=None, retract=None):
        if trigger is not None:
            self.probe.pub_trigger.publish(Bool(data=trigger))
        if retract is not None:
            self.probe.pub_retract.publish(Bool(data=retract))

    def reset(self):
        future = self.probe.reset_client.call_async(Trigger.Request())
        wait_for(future.done, 'the ~/reset response')
        return future.result()

    def wait_state(self, state, timeout=WAIT_S):
        wait_for(lambda: self.probe.state == state, 'tool_state %s (now %s)'
                 % (state, self.probe.state), timeout)

    def settle(self, quiet_s=QUIET_S):
        """
        Wait until the twin has taken in every input the probe sent.

        Reliable delivery keeps order but not pace: after a burst, the tail can arrive a
        while later on a loaded machine.  Settled means no input for ``quiet_s``, none
        queued for the next tick, and both triggers released in the model.
        """
        node = self.node
        seen = [node.inputs_received, time.monotonic()]

        def quiet():
            now = time.monotonic()
            if node.inputs_received != seen[0]:
                seen[:] = [node.inputs_received, now]
                return False
            return (now - seen[1] >= quiet_s and len(node.inputs) == 0
                    and not node.outputs['trigger'] and not node.outputs['retract'])
        wait_for(quiet, 'the inputs to settle with both triggers released')

    def rest(self):
        """Release both triggers, reset the model and wait for IDLE at zero energy."""
        self.press(trigger=False, retract=False)
        self.settle()
        assert self.reset().success
        self.wait_state('IDLE')
        received = self.node.inputs_received
        try:
            wait_for(lambda: self.probe.fresh('energy') == 0.0, 'energy back to zero')
        except AssertionError as exc:
            raise AssertionError('%s: energy %r, outputs trigger %r retract %r, inputs %d -> %d, '
                                 'states %r' % (exc, self.probe.value('energy'),
                                                self.node.outputs['trigger'],
                                                self.node.outputs['retract'], received,
                                                self.node.inputs_received,
                                                self.probe.states[-6:])) from None


@pytest.fixture(scope='module')
def rig(context):
    node = SimNode(context=context, parameter_overrides=[
        IDEAL, Parameter('cutoff_pressure_bar', value=CUTOFF_BAR),
        Parameter('real_time_factor', value=RTF),
        # generous: a loaded CI machine must not make the model jump ahead mid-crimp
        Parameter('max_lag_s', value=2.0)])
    probe = Probe(context)
    spinning = helpers.Spinning(context, (node, probe))
    rig = Rig(node, probe)
    try:
        wait_for(lambda: probe.pub_trigger.get_subscription_count() > 0
                 and probe.pub_retract.get_subscription_count() > 0
                 and probe.pub_voltage.get_subscription_count() > 0
                 and probe.reset_client.service_is_ready()
                 and probe.counts['energy'] > 0, 'discovery of the twin and the probe')
        yield rig
    finally:
        spinning.stop()
        probe.destroy_node()
        node.destroy_node()


def offline(tool):
    summary, _ = run_crimp(tool, '750mcm_cu_splice', voltage_v=18.0,
                           cutoff_pressure_pa=CUTOFF_BAR * 1e5)
    return summary


# -- the node over DDS ------------------------------------------------------------------


def test_late_subscriber_gets_the_current_state(rig, context):
    rig.rest()
    late = Node('late_listener', context=context)
    got = []
    late.create_subscription(String, 'tool_state', lambda m: got.append(m.data), STATE_QOS)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(late)
    try:
        end = time.monotonic() + WAIT_S
        while not got and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    finally:
        ex.shutdown()
        late.destroy_node()
    assert got == ['IDLE']


def test_crimp_rises_cuts_off_and_matches_offline(rig):
    rig.rest()
    probe, node = rig.probe, rig.node
    assert abs(probe.fresh('cylinder_pressure') - ATM) < 0.1e5  # at rest: atmospheric
    probe.cylinder.clear()
    rig.press(trigger=True)
    rig.wait_state('ADVANCING')
    wait_for(lambda: probe.value('cylinder_pressure') > ATM + 5e5, 'the pressure to rise')
    rig.wait_state('CUTOFF')
    # the sensor read at least the set point when the motor cut off
    assert probe.fresh('pressure_sensor') >= ATM + CUTOFF_BAR * 1e5 - 0.2e5
    rising = list(probe.cylinder)
    assert rising[-1] > rising[0] + CUTOFF_BAR * 1e5 * 0.9
    # motor off after the cutoff: the winding current has decayed to zero
    wait_for(lambda: abs(probe.value('motor_current')) <= 1e-6,
             'the winding current to decay after the cutoff')
    assert probe.fresh('motor_current') == pytest.approx(0.0, abs=1e-6)
    energy_topic = probe.fresh('energy')
    rig.press(trigger=False)
    rig.wait_state('IDLE')

    ref = offline(node.tool)
    record = node.crimps[-1]
    assert record.crimp_time_s == pytest.approx(ref.crimp_time_s, rel=0.01)
    assert record.energy_j == pytest.approx(ref.energy_j, rel=0.01)
    assert energy_topic == pytest.approx(ref.energy_j, rel=0.01)  # pressed at zero energy
    assert node.diagnostic_values()['last_crimp_time_s'] == record.crimp_time_s


def test_retract_returns_the_ram(rig):
    rig.rest()
    probe = rig.probe
    rig.press(trigger=True)
    wait_for(lambda: probe.value('ram') > 5e-3, 'the ram to advance 5 mm')
    rig.press(trigger=False)
    rig.wait_state('IDLE')
    held = probe.fresh('ram')
    assert held > 5e-3  # the check valve holds the oil: the ram stays out
    rig.press(retract=True)
    rig.wait_state('RETRACTING')
    wait_for(lambda: probe.value('ram') < 0.5e-3, 'the ram to return')
    assert probe.fresh('cylinder_pressure') < ATM + 1e5
    assert probe.fresh('motor_current') == 0.0
    rig.press(retract=False)
    rig.wait_state('IDLE')


def test_retract_wins_over_a_held_trigger(rig):
    rig.rest()
    rig.press(trigger=True)
    rig.wait_state('ADVANCING')
    rig.press(retract=True)
    rig.wait_state('RETRACTING')
    assert rig.probe.fresh('motor_current') == 0.0
    rig.press(trigger=False, retract=False)
    rig.wait_state('IDLE')


def test_reset_service_returns_to_rest(rig):
    rig.rest()
    probe = rig.probe
    rig.press(trigger=True)
    wait_for(lambda: probe.value('energy') > 10.0, '10 J of work')
    rig.press(trigger=False)
    rig.wait_state('IDLE')
    assert probe.fresh('ram') > 1e-3
    response = rig.reset()
    assert response.success and 'reset' in response.message
    wait_for(lambda: probe.fresh('energy') == 0.0, 'energy back to zero')
    assert abs(probe.fresh('ram')) < 1e-5
    assert abs(probe.fresh('cylinder_pressure') - ATM) < 0.1e5
    assert probe.state == 'IDLE'


@pytest.mark.parametrize('bad', [float('nan'), float('inf'), -1.0, 1e6])
def test_bad_voltage_is_rejected_and_the_node_lives_on(rig, bad):
    rig.rest()
    node, probe = rig.node, rig.probe
    rejected = node.rejected_inputs
    n_diag = len(probe.diagnostics)
    probe.pub_voltage.publish(Float64(data=bad))
    wait_for(lambda: node.rejected_inputs == rejected + 1, 'the rejection')
    assert node.inputs.latest['voltage_v'] == 18.0
    # the report naming the rejection: one published just before it was handled may be a
    # WARN of late ticks on a busy machine (CI seed 2920342576)

    def naming():
        return [d.status[0] for d in probe.diagnostics[n_diag:]
                if d.status[0].level == DiagnosticStatus.WARN
                and 'battery_voltage' in d.status[0].message]
    wait_for(naming, 'a WARN diagnostics report naming battery_voltage', timeout=5.0)
    status = naming()[0]
    values = {kv.key: kv.value for kv in status.values}
    assert int(values['rejected_inputs']) >= rejected + 1
    assert float(values['voltage_v']) == 18.0
    # still stepping, still accepting good readings
    ticks = node.stats.total.ticks
    wait_for(lambda: node.stats.total.ticks > ticks + 5, 'more ticks')
    probe.pub_voltage.publish(Float64(data=16.0))
    wait_for(lambda: node.outputs['voltage_v'] == 16.0, 'a good voltage to apply')
    probe.pub_voltage.publish(Float64(data=18.0))
    wait_for(lambda: node.outputs['voltage_v'] == 18.0, 'the voltage to return')


def test_trigger_flood_does_not_stall_the_model_clock(rig):
    rig.rest()
    node = rig.node
    ticks, received, t_model = (node.stats.total.ticks, node.inputs_received,
                                node.stepper.t)
    lost = node.input_gaps[realtime.TRIGGER].lost
    msgs = [Bool(data=bool(i % 2)) for i in range(100)]
    start = time.monotonic()
    for burst in range(100):  # 10,000 messages in about a second
        for msg in msgs:
            rig.probe.pub_trigger.publish(msg)
        time.sleep(max(0.0, start + 0.01 * (burst + 1) - time.monotonic()))
    rig.press(trigger=False)
    # the timer kept ticking and the model clock kept up with the node clock (waited
    # for, not raced: on a loaded machine the node may still be working through the flood)
    wait_for(lambda: node.stats.total.ticks > ticks + 10, 'ticks through the flood')
    wait_for(lambda: node.stepper.t > t_model + 0.5, 'the model to advance')
    wait_for(lambda: node.model_clock.model_time(node.get_clock().now().nanoseconds)
             - node.stepper.t < node.pacing.max_lag_s, 'the model clock to be current')
    # how many of the 10,000 get through depends on the load (a slow reader's queue
    # overflows); that every one is taken or counted as lost is checked below
    wait_for(lambda: node.inputs_received > received, 'the flood to be taken')
    assert len(node.inputs) <= node.inputs.limit
    rig.settle()
    rig.wait_state('IDLE')
    if WITH_MESSAGE_INFO:  # every message sent was either taken or counted as lost
        gaps = node.input_gaps[realtime.TRIGGER]
        # (up to a few more: inputs of the previous moves still in flight at the snapshot)
        wait_for(lambda: 10001 <= (node.inputs_received - received) + (gaps.lost - lost)
                 <= 10001 + 10, 'received + lost = sent (%d + %d)'
                 % (node.inputs_received - received, gaps.lost - lost), timeout=5.0)
        assert node.diagnostic_values()['inputs_lost'] >= gaps.lost - lost


def test_integration_failure_is_a_fault_until_reset(rig):
    rig.rest()
    node, probe = rig.node, rig.probe
    stepper = node.stepper

    def broken(t, max_samples=None):
        raise IntegrationError('non-finite state at t = %.6f s' % t)

    real_outputs = stepper.outputs

    def failed_state():  # what a failed integration leaves: a latch and garbage energy
        return dict(real_outputs(), cutoff_time_s=stepper.t, energy_j=-9.99e19)

    n_diag = len(probe.diagnostics)
    n_crimps = len(node.crimps)
    stepper.step_until = broken
    stepper.outputs = failed_state
    try:
        rig.wait_state('FAULT')
        wait_for(lambda: len(probe.diagnostics) > n_diag
                 and probe.diagnostics[-1].status[0].level == DiagnosticStatus.ERROR,
                 'an ERROR diagnostics report', timeout=5.0)
    finally:
        del stepper.step_until
        del stepper.outputs
    assert len(node.crimps) == n_crimps  # a FAULT is not a crimp
    values = {kv.key: kv.value for kv in probe.diagnostics[-1].status[0].values}
    assert values['crimps'] == str(n_crimps)
    assert 'non-finite' in probe.diagnostics[-1].status[0].message
    assert rig.reset().success
    rig.wait_state('IDLE')
    ticks = probe.counts['energy']
    wait_for(lambda: probe.counts['energy'] > ticks + 3, 'streams to resume')


def test_parameters_are_checked_when_set(rig):
    node, params = rig.node, rig.probe.params
    assert params.wait_for_services(timeout_sec=WAIT_S)

    def set_one(name, value):
        future = params.set_parameters([Parameter(name, value=value)])
        wait_for(future.done, 'the parameter service')
        return future.result().results[0]

    for name, value, words in [('publish_rate_hz', -1.0, 'publish_rate_hz'),
                               ('publish_rate_hz', 'fast', 'Wrong parameter type'),
                               ('real_time_factor', float('nan'), 'real_time_factor'),
                               ('max_lag_s', 0.001, 'two ticks'),
                               ('connector', 'no_load', 'read-only'),
                               ('cutoff_pressure_bar', 800.0, 'cutoff_pressure_bar'),
                               ('cutoff_pressure_bar', 'high', 'Wrong parameter type')]:
        result = set_one(name, value)
        assert not result.successful, name
        assert words in result.reason, result.reason
    assert node.pacing.publish_rate_hz == 100.0
    result = set_one('publish_rate_hz', 50)  # an integer: set as the double it is typed
    assert result.successful, result.reason
    assert node.pacing.publish_rate_hz == 50.0
    assert node.get_parameter('publish_rate_hz').type_ == Parameter.Type.DOUBLE
    ticks = node.stats.total.ticks
    wait_for(lambda: node.stats.total.ticks > ticks + 5, 'ticks at the new rate')
    assert set_one('publish_rate_hz', 100.0).successful
    assert set_one('real_time_factor', 2.0).successful
    assert node.model_clock.rtf == 2.0
    assert set_one('real_time_factor', RTF).successful
    assert node.stepper.cutoff_pressure_pa == CUTOFF_BAR * 1e5  # the refusals changed nothing


def test_cutoff_set_point_changes_at_runtime(rig):
    rig.rest()
    node, probe, params = rig.node, rig.probe, rig.probe.params
    assert params.wait_for_services(timeout_sec=WAIT_S)

    def set_cutoff(bar):
        future = params.set_parameters([Parameter('cutoff_pressure_bar', value=bar)])
        wait_for(future.done, 'the parameter service')
        return future.result().results[0]

    low = CUTOFF_BAR - 10.0
    result = set_cutoff(low)
    try:
        assert result.successful, result.reason
        assert node.stepper.cutoff_pressure_pa == low * 1e5
        assert node.diagnostic_values()['cutoff_pressure_bar'] == low
        rig.press(trigger=True)
        rig.wait_state('CUTOFF')
        # cut off at the new set point, well before the old one
        held = probe.fresh('cylinder_pressure') - ATM
        assert low * 1e5 * 0.98 <= held < (low + CUTOFF_BAR) / 2 * 1e5, held
        assert probe.fresh('pressure_sensor') - ATM >= low * 1e5 - 0.2e5
        rig.press(trigger=False)
        rig.wait_state('IDLE')
    finally:
        assert set_cutoff(CUTOFF_BAR).successful
    assert node.stepper.cutoff_pressure_pa == CUTOFF_BAR * 1e5


@pytest.mark.parametrize('name, value, words', [
    ('publish_rate_hz', -5.0, r"'publish_rate_hz': must be a number in \[1, 1000\]"),
    ('publish_rate_hz', 5000, 'publish_rate_hz'),
    ('real_time_factor', 0.0, 'real_time_factor'),
    ('real_time_factor', 'x', "'real_time_factor': expected a number"),
    ('max_lag_s', 0.005, 'max_lag_s'),
    ('initial_voltage_v', 30.0, 'initial_voltage_v'),
    ('initial_voltage_v', float('nan'), 'initial_voltage_v'),
    ('cutoff_pressure_bar', 800.0, 'cutoff_pressure_bar'),
    ('cutoff_pressure_bar', 0.0, 'cutoff_pressure_bar'),
    ('connector', 'nope', "unknown connector 'nope'"),
    ('connector', 7, "'connector': expected a string"),
    ('params_file', '/nonexistent/tool.yaml', 'params_file.*cannot read'),
    ('record_storage', 'rosbag', "'record_storage': expected one of mcap, sqlite3"),
    ('record_bag', os.path.dirname(os.path.abspath(__file__)), "'record_bag': .* exists already"),
])
def test_bad_parameters_are_refused_at_start(context, name, value, words):
    with pytest.raises(ParamError, match=words):
        SimNode(node_name='crimp_twin_refused', context=context,
                parameter_overrides=[Parameter(name, value=value)])


def test_parameters_have_fixed_types_and_ranges(rig):
    node = rig.node
    for name, low, high in (('publish_rate_hz', 1.0, 1000.0),
                            ('real_time_factor', settings.RTF_MIN, 100.0),
                            # from the floor of the splice (test_action checks it by hand)
                            ('cutoff_pressure_bar', settings.cutoff_floor_pa(
                                node.tool, node.connector) / 1e5, 700.0)):
        described = node.describe_parameter(name)
        assert described.type == Parameter.Type.DOUBLE.value and not described.dynamic_typing
        (span,) = described.floating_point_range
        assert (span.from_value, span.to_value) == (low, high), name
    assert node.describe_parameter('connector').type == Parameter.Type.STRING.value
    assert node.describe_parameter('connector').read_only


def test_streams_are_reliable_by_default_and_best_effort_on_request(rig, context):
    from rclpy.qos import ReliabilityPolicy
    (info,) = rig.node.get_publishers_info_by_topic('/ram')
    assert info.qos_profile.reliability == ReliabilityPolicy.RELIABLE
    node = SimNode(node_name='crimp_twin_be', namespace='be', context=context,
                   parameter_overrides=[Parameter('qos_reliability', value='best_effort'),
                                        Parameter('real_time_factor', value=1)])
    try:
        (info,) = node.get_publishers_info_by_topic('/be/ram')
        assert info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
        # the integer override is the double it is typed as
        assert node.get_parameter('real_time_factor').type_ == Parameter.Type.DOUBLE
    finally:
        node.destroy_node()


@pytest.mark.parametrize('overrides, words', [
    ({'publish_rate': 50.0}, "unknown parameter 'publish_rate'"),
    ({'cutoff_bar': 30.0, 'rtf': 2.0}, "unknown parameters 'cutoff_bar', 'rtf'"),
    ({'qos_reliability': 'sometimes'}, "'qos_reliability': expected one of reliable"),
])
def test_undeclared_and_bad_names_are_refused_at_start(context, overrides, words):
    with pytest.raises(ParamError, match=words):
        SimNode(node_name='crimp_twin_typo', context=context,
                parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])


@pytest.mark.parametrize('managed', [False, True])
def test_a_shared_parameter_file_key_of_another_node_is_ignored_with_a_warning(
        context, tmp_path, managed):
    """Issue 29.14: a /** section's key for another node stopped the node (exit 2)."""
    from crimp_twin.node.managed import ManagedSimNode
    path = tmp_path / 'shared.yaml'
    path.write_text('/**:\n  ros__parameters:\n    cutoff_pressure_bar: 30.0\n'
                    '    robot_speed: 2.5\n    planner:\n      horizon_s: 4.0\n')
    node = (ManagedSimNode if managed else SimNode)(
        node_name='crimp_twin_shared', namespace='shared', context=context,
        cli_args=['--ros-args', '--params-file', str(path)])
    try:
        assert node.ignored_parameters == ['planner.horizon_s', 'robot_speed']
        assert node.cutoff_pressure_pa == pytest.approx(30e5)  # its own key applies
        assert not node.has_parameter('robot_speed')
    finally:
        node.destroy_node()
    # the node's own section: an unknown key there is a typo, refused as before
    own = tmp_path / 'own.yaml'
    own.write_text('crimp_twin_shared:\n  ros__parameters:\n    robot_speed: 2.5\n')
    with pytest.raises(ParamError, match="unknown parameter 'robot_speed'"):
        SimNode(node_name='crimp_twin_shared', context=context,
                cli_args=['--ros-args', '--params-file', str(own)])


@pytest.mark.parametrize('managed', [False, True])
def test_an_override_without_a_value_is_refused_in_one_line(context, managed):
    # -p frame_id:=[] (rcl: a parameter of no type), which rclpy cannot declare
    from crimp_twin.node.managed import ManagedSimNode
    with pytest.raises(ParamError, match='override has no value'):
        (ManagedSimNode if managed else SimNode)(
            node_name='crimp_twin_unset', context=context,
            parameter_overrides=[Parameter('frame_id')])


def test_rclpy_declares_on_a_node_the_parameters_and_descriptors_the_twin_knows(context):
    # the twin's RCLPY_PARAMETERS: neither misspelt nor its own; a new rclpy that declares
    # another one on every node needs it added there
    from crimp_twin.node.parameters import RCLPY_PARAMETERS
    plain = Node('crimp_plain', namespace='plain', context=context)
    try:
        assert sorted(plain.list_parameters([], 0).names) == sorted(RCLPY_PARAMETERS)
        for name, descriptor in RCLPY_PARAMETERS.items():
            assert plain.describe_parameter(name) == descriptor, name
    finally:
        plain.destroy_node()


def test_overridden_parameters_keep_their_descriptors_and_read_only(context):
    """Every parameter is described alike with and without an override (rclpy's own too)."""
    from crimp_twin.node.managed import ManagedSimNode
    from crimp_twin.node.parameters import RCLPY_PARAMETERS
    overrides = [Parameter('real_time_factor', value=2), Parameter('publish_rate_hz', value=50),
                 Parameter('connector', value=settings.DEFAULT_CONNECTOR),
                 Parameter('use_sim_time', value=True),
                 Parameter('start_type_description_service', value=True)]
    nodes = [ManagedSimNode(node_name='crimp_twin_described', namespace=ns, context=context,
                            parameter_overrides=given)
             for ns, given in (('plain', []), ('given', overrides))]
    try:
        plain, given = nodes
        names = sorted(plain.list_parameters([], 0).names)
        assert sorted(given.list_parameters([], 0).names) == names
        assert set(names) == {s.name for s in settings.SPECS} | set(RCLPY_PARAMETERS)
        for name in names:
            assert given.describe_parameter(name) == plain.describe_parameter(name), name
        assert given.get_parameter('real_time_factor').value == 2.0
        assert given.get_parameter('publish_rate_hz').type_ == Parameter.Type.DOUBLE
        assert given.get_parameter('use_sim_time').value is True
        for name in ('connector', 'start_type_description_service'):
            (result,) = given.set_parameters([Parameter(name, value=given.get_parameter(
                name).value)])
            assert not result.successful and 'read-only' in result.reason, name
    finally:
        for node in nodes:
            node.destroy_node()


@pytest.mark.parametrize('name, value, words', [
    ('use_sim_time', 1, "parameter 'use_sim_time': expected a boolean, got 1"),
    ('start_type_description_service', 'no',
     "parameter 'start_type_description_service': expected a boolean, got 'no'"),
])
def test_a_mistyped_rclpy_parameter_is_refused_at_start(context, name, value, words):
    with pytest.raises(ParamError, match=words):
        SimNode(node_name='crimp_twin_rclpy_typed', context=context,
                parameter_overrides=[Parameter(name, value=value)])


def test_a_params_file_whose_model_fails_at_warm_up_is_a_parameter_error(context, tmp_path):
    # valid, but a ram end stop of 1e30 N/m makes the step size underflow at 1 ms
    import re
    from crimp_twin.config import default_params_file
    text = open(default_params_file(), encoding='utf-8').read()
    text, n = re.subn(r'end_stop_stiffness_n_per_m: \{value: [^,]*,',
                      'end_stop_stiffness_n_per_m: {value: 1.0e+30,', text)
    assert n == 1
    path = tmp_path / 'stiff.yaml'
    path.write_text(text)
    with pytest.raises(ParamError, match="'params_file': .*stiff.yaml: the model fails in its "
                       'first 20 ms .IntegrationError: integrator step size underflow'):
        SimNode(node_name='crimp_twin_stiff', namespace='stiff', context=context,
                parameter_overrides=[Parameter('params_file', value=str(path))])


def _bag_messages(path):
    """Return {topic: [(log ns, message)]} of a bag, read by rosbags alone (another path)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    import pathlib
    out = {}
    with AnyReader([pathlib.Path(path)],
                   default_typestore=get_typestore(Stores.ROS2_KILTED)) as bag:
        for conn, log_ns, raw in bag.messages():
            out.setdefault(conn.topic, []).append((log_ns, bag.deserialize(raw, conn.msgtype)))
    return out


def test_the_layouts_topics_are_in_the_bags_of_crimp_and_of_the_node(context, tmp_path):
    """
    Issue 29.15: the Foxglove and PlotJuggler layouts plot the stamped current and energy.

    Neither ``crimp --bag`` nor the node recorded them (nor the node ``/diagnostics``), so
    the plots stayed empty on the project's own bags.
    """
    from crimp_twin import layouts
    from crimp_twin.cli import crimp as crimp_cli
    offline = str(tmp_path / 'offline')
    assert crimp_cli.main(['--bag', offline, '--time-limit', '0.5', '--quiet']) == 0
    live = str(tmp_path / 'live')
    node = SimNode(node_name='crimp_twin', namespace='lay', context=context,
                   parameter_overrides=[Parameter('record_bag', value=live),
                                        Parameter('max_lag_s', value=2.0)])
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.node import Node
    listener = Node('lay_listener', namespace='lay', context=context)
    statuses = []
    listener.create_subscription(DiagnosticArray, '/diagnostics', lambda m: statuses.extend(
        s for s in m.status if s.name.startswith('/lay/crimp_twin')), 10)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(listener)
    try:
        end = time.monotonic() + WAIT_S
        # a diagnostics status published (and so queued for the bag) and some ticks
        while node.stats.total.ticks < 20 or not statuses:
            assert time.monotonic() < end, 'the node did not tick and report'
            ex.spin_once(timeout_sec=0.05)
    finally:
        ex.shutdown(timeout_sec=5.0)
        listener.destroy_node()
        node.destroy_node()  # closes the bag (its queue first)
    for path, namespace, node_bag in ((offline, '/', False), (live, '/lay', True)):
        messages = _bag_messages(path)
        shown = layouts.topics(namespace)
        # the URDF comes from robot_state_publisher, /diagnostics from a node
        expected = {k: v for k, v in shown.items() if k != 'robot_description'
                    and (node_bag or k != 'diagnostics')}
        missing = sorted(name for name in expected.values() if name not in messages)
        assert missing == [], path
        for stamped in ('motor_current_stamped', 'energy_stamped'):
            values = [m.data for _, m in messages[shown[stamped]]]
            stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                      for _, m in messages[shown[stamped]]]
            same = [m.data for _, m in messages[shown[stamped].replace('_stamped', '')]]
            assert values == same and len(values) > 10  # the same reading, with a header
            assert stamps == [t for t, _ in messages[shown[stamped]]]  # log time = stamp
            assert messages[shown[stamped]][0][1].header.frame_id == layouts.frame_for(
                namespace)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_record_bag_holds_inputs_and_published_outputs(context, tmp_path, capsys, storage):
    # real time: the stamps are node clock, so only a factor-1 bag is on the model's time
    bag = str(tmp_path / 'run')
    node = SimNode(node_name='crimp_twin_rec', namespace='rec', context=context,
                   parameter_overrides=[
                       IDEAL, Parameter('cutoff_pressure_bar', value=CUTOFF_BAR),
                       Parameter('max_lag_s', value=2.0),
                       Parameter('record_bag', value=bag),
                       Parameter('record_storage', value=storage)])
    probe = Probe(context, namespace='rec')
    published = []
    # reliable (as the node offers its streams) and deep: a loaded machine's bursts between
    # two executor wake-ups lose nothing (best effort lost 17 % beside a busy suite)
    probe.create_subscription(JointState, 'ram', lambda m: published.append(
        m.header.stamp.sec * 10**9 + m.header.stamp.nanosec), 1000)
    ex = SingleThreadedExecutor(context=context)
    for n in (node, probe):
        ex.add_node(n)
    thread = threading.Thread(target=ex.spin, daemon=True)
    thread.start()
    try:
        wait_for(lambda: probe.pub_trigger.get_subscription_count() > 0
                 and probe.counts['energy'] > 0, 'discovery of the recording twin')
        assert os.path.isdir(bag + '.partial') and not os.path.exists(bag)
        refused = node.set_parameters([Parameter('cutoff_pressure_bar', value=20.0)])[0]
        assert not refused.successful and 'while recording' in refused.reason
        assert node.stepper.cutoff_pressure_pa == CUTOFF_BAR * 1e5
        probe.pub_trigger.publish(Bool(data=True))
        wait_for(lambda: probe.state == 'CUTOFF', 'CUTOFF')
        probe.pub_trigger.publish(Bool(data=False))
        wait_for(lambda: probe.state == 'IDLE' and node.outputs['trigger'] is False, 'IDLE')
        t_idle = node.stepper.t
        wait_for(lambda: node.stepper.t > t_idle + 0.1, '0.1 s of the model after IDLE')
    finally:
        ex.shutdown(timeout_sec=5.0)
        thread.join(timeout=5.0)
        probe.destroy_node()
        node.destroy_node()  # closes the bag: complete, under its name
    assert os.path.isdir(bag) and not os.path.exists(bag + '.partial')

    names = {key: '/rec/' + key for key, t in BY_KEY.items() if t.role != 'optional'}
    rec = reader.read_bag(bag, names, required=list(names))
    assert rec.storage == storage
    assert {name: rec.topics[name] for name in names.values()} == {
        name: BY_KEY[key].msgtype for key, name in names.items()}
    assert list(rec.series['trigger'].columns['value']) == [0.0, 1.0, 0.0]
    assert list(rec.series['battery_voltage'].columns['value']) == [18.0]
    assert rec.series['tool_state'].text == ['IDLE', 'ADVANCING', 'CUTOFF', 'IDLE']
    assert 'crimp_twin sim node /rec/crimp_twin_rec' in rec.metadata_text()
    # what its battery_voltage means: the ideal source's voltage
    assert (rec.custom_data['battery_source'], rec.custom_data['battery_pack']) == (
        'ideal', 'cp2.0')
    ram = rec.series['ram'].t_ns
    assert set(published) <= set(ram.tolist())  # the stamps the node published
    # the bag holds the samples from before the probe's subscription matched; from its
    # first one on the probe saw most of them, not all: the tick thread publishes while
    # this process's executor thread takes the probe's messages, and a keep-last history
    # drops what a subscriber that far behind has not taken (82-90 % seen in CI runs)
    seen_span = ram[ram >= min(published)]
    assert len(published) > 0.5 * seen_span.size
    by_log = reader.read_bag(bag, names, required=['ram'], stamps='log')
    assert (by_log.series['ram'].t_ns == ram).all()  # log time = header stamp
    press = rec.series['trigger'].t_ns[1]
    cut = rec.series['tool_state'].t_ns[2]
    record = node.crimps[-1]
    # the state is stamped at the end of the tick that latched the cutoff: at most the
    # model time that tick stepped (its backlog, one period when the machine keeps up)
    # after the latch, and a sample either way for the press
    span = (cut - press) * 1e-9
    ts = node.sample_period_s
    assert record.crimp_time_s - 2 * ts <= span, (span, record)
    assert span <= record.crimp_time_s + node.stats.total.backlog_max_s + 2 * ts, (
        span, record, node.stats.total.backlog_max_s)
    energy = rec.series['energy'].columns['value']
    assert energy[-1] == pytest.approx(record.energy_j, rel=1e-3)

    # and the offline twin, driven by the recorded inputs, agrees with the recorded outputs
    argv = [bag, '--set', 'electronics.cutoff_pressure_pa=%g' % (CUTOFF_BAR * 1e5), '--quiet',
            '--out', str(tmp_path / 'report')]
    for key, name in names.items():
        if BY_KEY[key].role != 'copy' and key != 'tool_state' and key != 'motor':
            argv += ['--map', '%s=%s' % (key, name)]
    assert validate.main(argv) == 0, capsys.readouterr()
    with open(str(tmp_path / 'report' / 'validate.json'), encoding='utf-8') as fh:
        signals = {sig['name']: sig for sig in json.load(fh)['signals']}
    # the node is the offline model, sample for sample: also the current on the samples
    # where the motor switches on at the press and off at the cutoff
    for name in ('ram_position', 'cylinder_pressure', 'motor_current', 'energy'):
        assert signals[name]['max_pct'] < 1e-3, (name, signals[name]['max_pct'])


# -- the plain-Python helpers -----------------------------------------------------------


@pytest.mark.parametrize('trigger, retract, latched, fault, state', [
    (False, False, False, False, 'IDLE'),
    (True, False, False, False, 'ADVANCING'),
    (True, False, True, False, 'CUTOFF'),
    (False, True, False, False, 'RETRACTING'),
    (True, True, True, False, 'RETRACTING'),
    (True, False, False, True, 'FAULT'),
])
def test_tool_state_table(trigger, retract, latched, fault, state):
    out = {'trigger': trigger, 'retract': retract, 'latched': latched}
    assert realtime.tool_state(out, fault) == state


def test_model_clock_maps_and_rebases_without_a_jump():
    clock = realtime.ModelClock(10**18, 0.0, rtf=4.0)
    assert clock.model_time(10**18 + 500_000_000) == pytest.approx(2.0)
    assert clock.clock_ns(2.0) == 10**18 + 500_000_000
    clock.rebase(10**18 + 10**9, 1.0)
    assert clock.model_time(10**18 + 10**9) == pytest.approx(4.0)
    assert clock.model_time(10**18 + 2 * 10**9) == pytest.approx(5.0)


def test_input_queue_coalesces_per_sample():
    queue = realtime.InputQueue(1e-3, voltage_v=18.0, limit=5)
    assert not queue.put('trigger', False, 0.0101)  # no change
    assert queue.put('trigger', True, 0.0101)
    assert queue.put('trigger', False, 0.0104)      # same sample: replaces
    assert queue.put('trigger', True, 0.0104)
    assert queue.put('voltage_v', 17.0, 0.0105)
    assert queue.put('trigger', False, 0.0121)
    assert [(kind, value) for _, kind, value in queue.pop_all()] == [
        ('trigger', True), ('voltage_v', 17.0), ('trigger', False)]
    for i in range(10):
        queue.put('trigger', bool(i % 2 == 0), 0.02 + i * 1e-3)
    assert len(queue) == 5 and queue.dropped == 5
    with pytest.raises(KeyError):
        queue.put('speed', 1.0, 0.0)


def test_tick_stats_late_definition():
    stats = realtime.TickStats()
    period = 0.01
    assert not stats.record(lateness_s=0.002, period_s=period, reached=True, lag_s=1e-3,
                            backlog_s=0.012)
    assert stats.record(lateness_s=0.015, period_s=period, reached=True, lag_s=1e-3,
                        backlog_s=0.025)
    assert stats.record(lateness_s=0.0, period_s=period, reached=False, lag_s=0.05,
                        backlog_s=0.05)
    assert stats.record(lateness_s=0.0, period_s=period, reached=True, lag_s=0.0,
                        backlog_s=0.5, skipped_s=0.5)
    assert stats.total.ticks == 4 and stats.total.late == 3 and stats.total.skips == 1
    assert stats.total.late_percent == 75.0
    assert stats.total.lag_max_s == 0.05
    window = stats.roll_window()
    assert window.late == 3 and stats.window.ticks == 0


def test_missed_periods_are_counted_not_ticks():
    stats = realtime.TickStats()
    # at 1 kHz a tick 3.5 ms late stands for three periods that never ran
    assert stats.record(lateness_s=0.0035, period_s=0.001, reached=True, lag_s=0.0,
                        backlog_s=0.0)
    stats.record(lateness_s=0.0002, period_s=0.001, reached=True, lag_s=0.0, backlog_s=0.0)
    assert (stats.total.ticks, stats.total.missed, stats.total.late) == (2, 3, 1)
    assert realtime.missed_periods(0.0, 0.01) == 0
    assert realtime.missed_periods(0.01, 0.01) == 1


def test_sequence_gaps_count_lost_messages_per_publisher():
    gaps = realtime.SequenceGaps(sources=2)
    assert [gaps.see('a', n) for n in (1, 2, 5, 6)] == [0, 0, 2, 0]
    assert gaps.see('b', 10) == 0 and gaps.see('b', 13) == 2
    assert gaps.see('a', 1) == 0  # a publisher restarted: counted afresh
    assert gaps.lost == 4
    gaps.see('c', 1)  # a third source: the oldest is forgotten
    assert len(gaps._last) == 2


def test_log_throttle_holds_a_flood_and_says_how_much():
    throttle = realtime.LogThrottle(period_s=5.0, burst=2)
    allowed = [throttle.allow(0.1 * i) for i in range(10)]  # 10 lines in one second
    assert allowed == [0, 0] + [None] * 8
    assert throttle.allow(5.5) == 8  # the next window's first line reports the held ones
    assert throttle.allow(5.6) == 0


@pytest.mark.parametrize('rate, rtf, lag, ok', [
    (100.0, 1.0, 0.1, True), (100.0, 4.0, 0.08, True), (100.0, 10.0, 0.1, False),
    (1000.0, 1.0, 0.002, True), (0.5, 1.0, 5.0, False), (100, 1, 1, True),
    (True, 1.0, 0.1, False), (100.0, math.inf, 0.1, False),
])
def test_check_pacing(rate, rtf, lag, ok):
    if ok:
        pacing = settings.check_pacing(rate, rtf, lag)
        assert isinstance(pacing.publish_rate_hz, float)
        assert pacing.period_s == pytest.approx(1.0 / rate)
    else:
        with pytest.raises(ParamError, match='parameter'):
            settings.check_pacing(rate, rtf, lag)


@pytest.mark.parametrize('value, ok', [
    (18.0, True), (0.0, True), (21.0, True), (21.5, False), (-1.0, False),
    (float('nan'), False), (float('-inf'), False),
])
def test_voltage_problem(value, ok):
    tool = load_tool()
    assert (settings.voltage_problem(tool, value) is None) == ok


def test_reset_applies_the_inputs_queued_before_it(context):
    # a press and release that arrived before the reset request, but after the last tick,
    # act before the reset: the next tick must not replay them on the reset model
    node = SimNode(node_name='crimp_twin_queued', namespace='queued', context=context)  # not spun
    try:
        node.ticking.stop()  # no tick thread either: this test calls the tick itself
        node.ticking.on_timer()
        t0 = node.stepper.t
        with node.lock:
            assert node.inputs.put(realtime.TRIGGER, True, t0 + 0.002)
            assert node.inputs.put(realtime.TRIGGER, False, t0 + 0.004)
            response = node._reset(Trigger.Request(), Trigger.Response())
        assert response.success
        assert len(node.inputs) == 0
        # the node's clock past the queued inputs by two samples: the tick steps beyond them
        wait_for(lambda: node.model_clock.model_time(node.get_clock().now().nanoseconds)
                 > t0 + 0.004 + 2 * node.sample_period_s, 'the clock past the inputs')
        node.ticking.on_timer()
        out = node.outputs
        assert out['t'] > t0 + 0.004
        assert not out['trigger']
        assert out['energy_j'] == 0.0
        assert out['motor_speed_rad_s'] == pytest.approx(0.0, abs=1e-6)
    finally:
        node.destroy_node()


def test_under_use_sim_time_the_model_follows_clock(context):
    from builtin_interfaces.msg import Time as TimeMsg
    from rosgraph_msgs.msg import Clock

    node = SimNode(node_name='crimp_twin_simtime', namespace='simtime', context=context,
                   parameter_overrides=[Parameter('use_sim_time', value=True),
                                        Parameter('real_time_factor', value=4.0)])
    feeder = Node('clock_feeder', context=context)
    clock_pub = feeder.create_publisher(Clock, '/clock', 10)
    reports = []
    feeder.create_subscription(DiagnosticArray, '/diagnostics', lambda m: reports.extend(
        s for s in m.status if 'crimp_twin_simtime' in s.name), 10)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(feeder)
    thread = threading.Thread(target=ex.spin, daemon=True)
    thread.start()
    try:
        wait_for(lambda: clock_pub.get_subscription_count() > 0, 'the /clock subscription')
        # while no /clock arrives the model waits, and says so
        wait_for(lambda: reports and reports[-1].level == DiagnosticStatus.WARN
                 and 'no /clock received' in reports[-1].message, 'a WARN without /clock')
        assert node.stats.total.ticks == 0  # no /clock yet: no ticks
        start_ns = 1000 * 10**9

        def taken(stamp):
            # each /clock taken before the next (rclpy's /clock is best effort, depth 1:
            # one not taken yet is sent again)
            if node.get_clock().now().nanoseconds == stamp:
                return True
            clock_pub.publish(Clock(clock=TimeMsg(sec=stamp // 10**9, nanosec=stamp % 10**9)))
            return False

        for i in range(151):  # 1.5 s of simulated time in 10 ms steps
            stamp = start_ns + i * 10**7
            wait_for(lambda: taken(stamp), 'the /clock of %d ns' % stamp)
        wait_for(lambda: node.get_clock().now().nanoseconds == start_ns + 150 * 10**7,
                 'the last /clock')
        assert node.model_clock.rtf == 1.0  # real_time_factor ignored under use_sim_time
        expected = (start_ns + 150 * 10**7 - node.model_clock.anchor_ns) * 1e-9
        assert expected > 1.0
        wait_for(lambda: abs(node.stepper.t - expected) <= 2 * node.sample_period_s,
                 'the model at the last /clock (%.3f s)' % expected, timeout=5.0)
        assert node.diagnostic_values()['use_sim_time'] is True
    finally:
        ex.shutdown(timeout_sec=5.0)
        thread.join(timeout=5.0)
        feeder.destroy_node()
        node.destroy_node()


def test_managed_node_configures_activates_holds_and_closes_its_bag(context, tmp_path):
    from crimp_twin.node.managed import ManagedSimNode
    from rclpy.lifecycle import TransitionCallbackReturn
    ok = TransitionCallbackReturn.SUCCESS
    bag = str(tmp_path / 'managed')
    node = ManagedSimNode(node_name='crimp_twin_managed', namespace='managed', context=context,
                          parameter_overrides=[Parameter('record_bag', value=bag),
                                               Parameter('max_lag_s', value=2.0)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin_until(predicate, what):
        end = time.monotonic() + WAIT_S
        while not predicate():
            assert time.monotonic() < end, 'timed out waiting for %s' % what
            executor.spin_once(timeout_sec=0.05)
    try:
        # unconfigured: parameters only, no model, no bag, no topics
        assert node.stepper is None and not os.path.exists(bag + '.partial')
        assert node.get_publishers_info_by_topic('/managed/ram') == []
        assert node.trigger_configure() == ok
        assert node.stepper is not None and os.path.isdir(bag + '.partial')
        spin_until(lambda: True, 'nothing')
        assert node.stepper.t == 0.0  # inactive: not stepping
        assert node.trigger_activate() == ok
        spin_until(lambda: node.stepper.t > 0.2, 'the model to step')
        assert node.trigger_deactivate() == ok
        held = node.stepper.t
        for _ in range(20):
            executor.spin_once(timeout_sec=0.02)
        assert node.stepper.t == held  # deactivated: the state is held
        assert node.trigger_activate() == ok
        spin_until(lambda: node.stepper.t > held + 0.1, 'the model to resume')
        # resumed from the held time: no jump over the inactive spell
        assert node.stats.total.skips == 0
        assert node.trigger_deactivate() == ok
        assert node.trigger_cleanup() == ok
        assert node.stepper is None and node.get_publishers_info_by_topic('/managed/ram') == []
        assert os.path.isdir(bag) and not os.path.exists(bag + '.partial')
        # configure again, and a bag path that exists now fails configure, not the node
        assert node.trigger_configure() == TransitionCallbackReturn.FAILURE
        assert node.stepper is None
    finally:
        executor.shutdown()
        node.destroy_node()


def test_battery_and_joint_states_are_stamped_in_the_frame_bags_use(rig, tool, short_run,
                                                                    tmp_path):
    import pathlib
    from crimp_twin import streams
    from crimp_twin.bag.writer import write_result_bag
    from rosbags.highlevel import AnyReader
    from sensor_msgs.msg import BatteryState
    probe = rig.probe
    got = {}
    probe.create_subscription(BatteryState, 'battery', lambda m: got.setdefault('battery', m),
                              10)
    probe.create_subscription(JointState, 'joint_states',
                              lambda m: got.setdefault('joint_states', m), 10)
    probe.create_subscription(JointState, 'ram', lambda m: got.setdefault('ram', m), 10)
    wait_for(lambda: len(got) == 3, 'battery, joint_states and ram')
    battery, joints = got['battery'], got['joint_states']
    assert list(joints.name) == ['ram', 'motor'] and len(joints.position) == 2
    assert battery.voltage == pytest.approx(18.0)
    pack = tool.battery
    capacity = pack.pack_energy_j / pack.nominal_voltage_v / 3600.0
    assert battery.capacity == pytest.approx(capacity, rel=1e-6)
    assert 0.0 < battery.charge <= battery.capacity and battery.present
    # the same frame live (root namespace: the node's name) and in an offline bag
    assert {battery.header.frame_id, joints.header.frame_id, got['ram'].header.frame_id} == {
        'crimp_twin'}
    path = write_result_bag(short_run, tool, str(tmp_path / 'frames'), rate_hz=100.0)
    frames = set()
    with AnyReader([pathlib.Path(path)]) as bag:
        conns = [c for c in bag.connections if c.topic in ('/ram', '/battery', '/joint_states')]
        assert len(conns) == 3
        for conn, _, raw in bag.messages(connections=conns):
            frames.add(bag.deserialize(raw, conn.msgtype).header.frame_id)
    assert frames == {'crimp_twin'}
    assert streams.default_frame_id('/tool1/a', 'crimp_twin') == 'tool1_a'


def test_stepped_by_clock_the_node_crimps_exactly_as_offline(context):
    # exact agreement without the wall clock: the test owns /clock and steps it one tick
    # at a time, waiting for the node each time, so the machine's load cannot matter
    from builtin_interfaces.msg import Time as TimeMsg
    from rosgraph_msgs.msg import Clock

    node = SimNode(node_name='crimp_twin_stepped', namespace='stepped', context=context,
                   parameter_overrides=[Parameter('use_sim_time', value=True), IDEAL,
                                        Parameter('cutoff_pressure_bar', value=CUTOFF_BAR)])
    driver = Node('clock_driver', namespace='stepped', context=context)
    clock_pub = driver.create_publisher(Clock, '/clock', 10)
    trigger = driver.create_publisher(Bool, 'trigger', COMMAND_QOS)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    thread = threading.Thread(target=ex.spin, daemon=True)
    thread.start()
    period_ns = 10**7  # the node's 100 Hz
    now = [500 * 10**9]

    def step():
        now[0] += period_ns
        ticks = node.stats.total.ticks
        clock_pub.publish(Clock(clock=TimeMsg(sec=now[0] // 10**9, nanosec=now[0] % 10**9)))
        wait_for(lambda: node.stats.total.ticks > ticks, 'the tick at %d ns' % now[0])

    try:
        wait_for(lambda: clock_pub.get_subscription_count() > 0
                 and trigger.get_subscription_count() > 0, 'the stepped twin')
        for _ in range(3):
            step()
        trigger.publish(Bool(data=True))  # arrives while the clock stands
        wait_for(lambda: node.inputs_received == 1, 'the press')
        while not node.crimps:
            step()
            assert node.stepper.t < 30.0, 'no cutoff'
        record = node.crimps[0]
        stats = node.stats.total
    finally:
        ex.shutdown(timeout_sec=5.0)
        thread.join(timeout=5.0)
        driver.destroy_node()
        node.destroy_node()
    ref = offline(node.tool)
    # the same samples: the press and the cutoff latch on the offline run's samples
    assert record.crimp_time_s == pytest.approx(ref.crimp_time_s, abs=1e-9)
    assert record.energy_j == pytest.approx(ref.energy_j, rel=1e-6)
    assert stats.late == 0 and stats.skips == 0 and stats.missed == 0


class SteppedClocks:
    """The tick thread's clocks, stepped by the test: ``step()`` lets it run one tick."""

    def __init__(self, start_ns):
        self.ns = start_ns
        self.waits = 0  # calls of wait: the thread stands between two ticks
        self._go = threading.Semaphore(0)
        self._cv = threading.Condition()

    def steady_ns(self):
        return self.ns

    system_ns = steady_ns

    def wait(self, stop, timeout_s):
        with self._cv:
            self.waits += 1
            self._cv.notify_all()
        while not self._go.acquire(timeout=0.01):
            if stop.acquire(blocking=False):
                return True
        if stop.acquire(blocking=False):
            return True
        self.ns += max(int(round(timeout_s * 1e9)), 0)  # to the deadline, exactly
        return False

    def step(self):
        with self._cv:
            assert self._cv.wait_for(lambda: self.waits > 0, WAIT_S), 'no tick thread'
            n = self.waits
            self._go.release()
            assert self._cv.wait_for(lambda: self.waits > n, WAIT_S), 'no tick'


def test_the_tick_thread_publishes_what_the_executor_timer_publishes(context):
    # the same inputs at the same clock times: one node ticks from its thread (on clocks
    # this test steps), the other from the executor's timer (on a /clock the test steps);
    # every message of every tick and the tool states must be the same, stamps included
    from builtin_interfaces.msg import Time as TimeMsg
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    from crimp_twin.node.serialized import SerializedStreams
    from test_serialized import assert_same, TYPES

    start_ns, period_ns = 500 * 10**9, 10**7  # the nodes' 100 Hz
    clocks = SteppedClocks(start_ns)

    class SteppedThreadSim(SimNode):
        tick_clocks = clocks

    overrides = [Parameter('cutoff_pressure_bar', value=CUTOFF_BAR),
                 Parameter('frame_id', value='crimp_twin')]
    threaded = SteppedThreadSim(node_name='crimp_twin', namespace='by_thread', context=context,
                                parameter_overrides=overrides)
    timed = SimNode(node_name='crimp_twin', namespace='by_timer', context=context,
                    parameter_overrides=overrides + [Parameter('use_sim_time', value=True)])
    assert threaded.ticking.thread is not None and threaded.ticking.timer is None
    assert timed.ticking.thread is None and timed.ticking.timer is not None
    sent = {}
    for node in (threaded, timed):
        sent[node] = []
        topics = node.streams.serialized.topics

        def keeper(publish, topic, log):
            def keep(data):
                log.append((topic, data))
                publish(data)
            return keep
        node.streams.stream_publish = [keeper(p, topic, sent[node]) for p, topic
                                       in zip(node.streams.stream_publish, topics)]
        node.streams.pub_state = types.SimpleNamespace(publish=keeper(
            node.streams.pub_state.publish, 'tool_state', sent[node]))
    driver = Node('tick_paths_driver', context=context)
    clock_pub = driver.create_publisher(Clock, '/clock', 10)
    inputs = {ns: {topic: driver.create_publisher(kind, '/%s/%s' % (ns, topic), COMMAND_QOS)
                   for topic, kind in (('trigger', Bool), ('retract', Bool),
                                       ('battery_voltage', Float64))}
              for ns in ('by_thread', 'by_timer')}
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(threaded)
    ex.add_node(timed)
    thread = threading.Thread(target=ex.spin, daemon=True)
    thread.start()
    now = [start_ns]

    def step():
        now[0] += period_ns
        ticks = timed.stats.total.ticks
        clock_pub.publish(Clock(clock=TimeMsg(sec=now[0] // 10**9, nanosec=now[0] % 10**9)))
        wait_for(lambda: timed.stats.total.ticks > ticks, 'the timer tick at %d ns' % now[0])
        clocks.step()
        assert clocks.ns == now[0]

    def send(topic, value):
        received = (threaded.inputs_received, timed.inputs_received)
        for ns in inputs:
            kind = Float64 if topic == 'battery_voltage' else Bool
            inputs[ns][topic].publish(kind(data=value))
        wait_for(lambda: threaded.inputs_received > received[0]
                 and timed.inputs_received > received[1], 'the %s message' % topic)

    script = {3: ('trigger', True), 20: ('battery_voltage', 16.5), 40: ('trigger', False),
              45: ('retract', True), 55: ('retract', False)}
    try:
        wait_for(lambda: clock_pub.get_subscription_count() > 0
                 and all(p.get_subscription_count() > 0 for pubs in inputs.values()
                         for p in pubs.values()), 'the two twins')
        for k in range(65):
            if k in script:
                send(*script[k])  # while both clocks stand
            step()
    finally:
        ex.shutdown(timeout_sec=5.0)
        thread.join(timeout=5.0)
        driver.destroy_node()
        threaded.destroy_node()
        timed.destroy_node()
    assert threaded.ticking.thread is None  # destroy_node stopped the thread
    a, b = sent[threaded], sent[timed]
    assert [topic for topic, _ in a] == [topic for topic, _ in b]
    topic_types = dict(TYPES)
    if threaded.interfaces is not None:
        topic_types.update(motor_current_stamped=threaded.interfaces[1],
                           energy_stamped=threaded.interfaces[1])
    assert set(threaded.streams.serialized.topics) <= set(topic_types)
    states = []
    for (topic, got), (_, want) in zip(a, b):
        if topic == 'tool_state':
            assert got.data == want.data
            states.append(got.data)
        else:
            assert_same(deserialize_message(got, topic_types[topic]),
                        deserialize_message(want, topic_types[topic]), topic)
    assert len(a) > 65 * len(SerializedStreams.TOPICS)
    assert states == ['ADVANCING', 'IDLE', 'RETRACTING', 'IDLE']  # (IDLE at activation)
    assert threaded.outputs == timed.outputs
    assert threaded.outputs['voltage_v'] == 16.5
    assert threaded.stats.total.ticks == timed.stats.total.ticks == 65


def test_a_crash_in_the_tick_thread_is_a_fault_and_the_ticking_goes_on(context):
    clocks = SteppedClocks(700 * 10**9)

    class SteppedThreadSim(SimNode):
        tick_clocks = clocks

    node = SteppedThreadSim(node_name='crimp_twin_crash', context=context)
    real = node.streams.publish_streams
    calls = []

    def broken(out):
        calls.append(out['t'])
        if len(calls) == 3:
            raise KeyError('a bug in publishing')
        real(out)
    node.streams.publish_streams = broken
    try:
        for _ in range(6):
            clocks.step()
        assert node.ticking.thread.alive
        assert node.fault.startswith('the tick failed (KeyError')
        assert node.tick_errors == 1
        assert node.state == realtime.FAULT
        assert node.diagnostic_values()['tick_errors'] == 1
        ticks = node.stats.total.ticks
        clocks.step()
        assert node.stats.total.ticks == ticks + 1  # in FAULT: ticking, not publishing
        assert len(calls) == 3
        response = node.locked(node._reset)(Trigger.Request(), Trigger.Response())
        assert response.success and node.fault is None
        clocks.step()
        assert node.state == realtime.IDLE and len(calls) == 4
    finally:
        node.destroy_node()
    assert node.ticking.thread is None


def test_lost_inputs_are_named_by_their_topic():
    """Issue 29 item 9: the warning said 'voltage_v message(s) lost' for battery_voltage."""
    from crimp_twin.node.inputs import Inputs

    class Node:
        """The little of a node the input part uses here."""

        def __init__(self):
            self.taken, self.logged = [], []
            self.diagnostics = types.SimpleNamespace(warn=lambda: None)

        def get_logger(self):
            return types.SimpleNamespace(
                warning=lambda text, **kw: self.logged.append(text))

        def resolve_topic_name(self, topic):
            return '/tool/' + topic

    node = Node()
    inputs = Inputs(node)
    take = inputs.counting(node.taken.append, 'battery_voltage', realtime.VOLTAGE)
    for seq in (1, 5):
        take(Float64(data=18.0), {'publisher_gid': {'data': b'p'},
                                  'publication_sequence_number': seq})
    assert len(node.taken) == 2 and inputs.gaps[realtime.VOLTAGE].lost == 3
    assert node.logged == ['3 message(s) on /tool/battery_voltage lost before this one '
                           '(3 in total): the input queue overflowed or the network '
                           'dropped them']
