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
The ``~/crimp`` action of the node, in process.

A goal to the cutoff, a cancel, a stall, a fault, the refusals, and the stamped streams;
and on the managed node, the same server through its lifecycle (a goal rejected while
inactive, a running goal ended by deactivate).

The action type comes from crimp_twin_interfaces: importable already (a sourced workspace)
or from the session's colcon workspace (conftest.ros_workspace); without colcon the tests
skip.
"""

import gc
import threading
import time

from crimp_twin.config import DEFAULT_CONNECTOR
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.simulate import IntegrationError
from crimp_twin.node import action
import helpers
import pytest
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Bool

CUTOFF_BAR = 30.0
NS = '/act'
MANAGED_NS = '/act_managed'  # its own: a client in /act would find both servers
WAIT_S = 60.0
SUCCESS = TransitionCallbackReturn.SUCCESS


def wait_for(predicate, what, timeout=WAIT_S):
    helpers.wait_for(predicate, what, timeout)


class Cell:
    """The twin (a SimNode in /act unless told) and a client node: action client, trigger."""

    def __init__(self, context, types, node_class=None, namespace=NS):
        from crimp_twin.node.sim_node import SimNode
        self.Crimp, self.Stamped = types
        self.namespace = namespace
        # the paper's reading: its goals are compared with the offline crimp, and a goal's
        # voltage_v drives the motor (with the default pack it would not)
        params = [Parameter('battery_source', value='ideal'),
                  Parameter('cutoff_pressure_bar', value=CUTOFF_BAR),
                  Parameter('real_time_factor', value=4.0),
                  Parameter('max_lag_s', value=5.0)]  # a loaded machine: lag, never jump
        self.node = (node_class or SimNode)(context=context, namespace=namespace,
                                            parameter_overrides=params)
        self.client_node = Node('cell', namespace=namespace, context=context)
        self.client = ActionClient(self.client_node, self.Crimp, 'crimp_twin/crimp')
        self.trigger = self.client_node.create_publisher(Bool, 'trigger', 10)
        self.stamped = []
        self.client_node.create_subscription(self.Stamped, 'energy_stamped',
                                             self.stamped.append, 10)
        from sensor_msgs.msg import FluidPressure
        self.sensor_abs_pa = [0.0]
        self.client_node.create_subscription(
            FluidPressure, 'pressure_sensor',
            lambda m: self.sensor_abs_pa.append(m.fluid_pressure), 10)
        self.spinning = helpers.Spinning(context, (self.node, self.client_node))

    def result_of(self, future, what):
        wait_for(future.done, what)
        return future.result()

    def send(self, **goal):
        feedback = []
        handle = self.result_of(self.client.send_goal_async(
            self.Crimp.Goal(**goal), feedback_callback=lambda m: feedback.append(m.feedback)),
            'the goal response')
        return handle, feedback

    def close(self):
        self.spinning.stop()
        self.client.destroy()
        self.client_node.destroy_node()
        self.node.destroy_node()


def ready(cell):
    """Wait for the action server and the trigger subscription of the twin."""
    assert cell.client.wait_for_server(timeout_sec=WAIT_S)
    wait_for(lambda: cell.trigger.get_subscription_count() > 0, 'the trigger subscription')


def opened(types, setup, **cell_kwargs):
    """Yield a Cell in a context of its own once ``setup(cell)`` is done; close both."""
    yield from helpers.in_context(lambda context: Cell(context, types, **cell_kwargs), setup)


@pytest.fixture(scope='module')
def cell(interfaces):
    yield from opened(interfaces, ready)


def configured(cell):
    assert cell.node.trigger_configure() == SUCCESS
    ready(cell)


@pytest.fixture
def managed(interfaces, request):
    """
    Yield a ManagedSimNode's cell, configured (its action server exists), not active.

    Each test's node in a namespace of its own: the node refuses goals while another of
    its name is on the graph (issue 29.6), and the last test's, just destroyed, can still
    be in this process's graph for a moment.
    """
    from crimp_twin.node.managed import ManagedSimNode
    namespace = '%s_%s' % (MANAGED_NS, request.node.name.rpartition('_')[2])
    yield from opened(interfaces, configured, node_class=ManagedSimNode, namespace=namespace)


def idle_and_home(cell):
    wait_for(lambda: cell.node.state == 'IDLE' and not cell.node.goal_running()
             and cell.node.outputs['ram_position_m'] <= action.HOME_TOLERANCE_M,
             'IDLE with the ram home')


def crimps_as_offline(cell):
    """Send a goal with its own set point (40 bar); check it against the offline crimp."""
    cell.sensor_abs_pa[:] = [0.0]  # (what this goal publishes)
    handle, feedback = cell.send(connector=DEFAULT_CONNECTOR, cutoff_pressure_pa=40e5)
    assert handle.accepted
    result = cell.result_of(handle.get_result_async(), 'the result').result
    ref, _ = run_crimp(cell.node.tool, DEFAULT_CONNECTOR, voltage_v=18.0,
                       cutoff_pressure_pa=40e5)
    assert result.success and result.outcome == 'cutoff' and result.reason == ''
    assert result.energy_j == pytest.approx(ref.energy_j, rel=0.01)
    assert result.crimp_time_s == pytest.approx(ref.crimp_time_s, rel=0.01)
    assert result.peak_gauge_pressure_pa >= 40e5 - 0.2e5
    assert result.cutoff_ram_position_m > 1e-3  # the die closed on the connector
    # retracted: home and IDLE; the node's own set point back in force
    assert result.final_state == 'IDLE'
    assert result.final_ram_position_m <= action.HOME_TOLERANCE_M
    assert cell.node.stepper.cutoff_pressure_pa == pytest.approx(CUTOFF_BAR * 1e5)
    states = {f.state for f in feedback}
    assert 'ADVANCING' in states and 'RETRACTING' in states
    assert all(b.elapsed_s >= a.elapsed_s for a, b in zip(feedback, feedback[1:]))
    # issue 29.18: the first feedback is the press (it said IDLE), elapsed_s to the
    # microsecond (0.10000000000000142), the pressures gauge as named: the absolute
    # FluidPressure topic less the atmosphere
    assert feedback[0].state == 'ADVANCING'
    assert all(f.elapsed_s == round(f.elapsed_s, 6) for f in feedback)
    assert all(f.elapsed_s == round(f.elapsed_s, 3) for f in feedback)  # on the 1 ms samples
    atm = cell.node.tool.fluid.atmospheric_pressure_pa
    assert result.peak_gauge_pressure_pa == pytest.approx(
        max(cell.sensor_abs_pa) - atm, abs=0.2e5)
    # the stamped energy: the node's frame, and the energy of the crimp reached
    assert cell.stamped and cell.stamped[-1].header.frame_id == cell.namespace.strip('/')
    assert max(m.data for m in cell.stamped) >= result.energy_j - 1e-9


@pytest.fixture
def fresh(interfaces):
    """
    Yield a Cell whose twin has run no goal yet, in a namespace of its own.

    The offline reference starts from rest; the module's ``cell`` carries what earlier goals
    left (oil, ram within HOME_TOLERANCE_M), about 2 % on a 40 bar crimp, so a comparison
    within 1 % needs a twin that starts from rest whatever ran before (random order).
    """
    yield from opened(interfaces, ready, namespace=NS + '_fresh')


def test_goal_with_its_set_point_crimps_to_the_cutoff_as_offline(fresh):
    idle_and_home(fresh)
    crimps_as_offline(fresh)


def test_a_second_goal_and_trigger_messages_are_refused_while_a_goal_runs(cell):
    idle_and_home(cell)
    handle, _ = cell.send(hold_closed=True)
    assert handle.accepted
    second, _ = cell.send()
    assert not second.accepted
    assert 'a goal is running' in cell.node.last_rejection
    rejected = cell.node.rejected_inputs
    cell.trigger.publish(Bool(data=False))
    wait_for(lambda: cell.node.rejected_inputs > rejected, 'the refused trigger message')
    assert 'a ~/crimp goal holds the triggers' in cell.node.last_rejection
    result = cell.result_of(handle.get_result_async(), 'the result').result
    assert result.success
    # hold_closed: IDLE with the die closed, and the next goal waits for a retract
    assert result.final_state == 'IDLE' and result.final_ram_position_m > 1e-3
    refused, _ = cell.send()
    assert not refused.accepted and 'the ram is not home' in cell.node.last_rejection
    cell.node.get_logger().info('retracting by topic')
    retract = cell.client_node.create_publisher(Bool, 'retract', 10)
    wait_for(lambda: retract.get_subscription_count() > 0, 'the retract subscription')
    retract.publish(Bool(data=True))
    wait_for(lambda: cell.node.outputs['ram_position_m'] <= action.HOME_TOLERANCE_M, 'home')
    retract.publish(Bool(data=False))
    idle_and_home(cell)


def test_cancel_releases_the_trigger_retracts_and_says_so(cell):
    idle_and_home(cell)
    handle, feedback = cell.send(cutoff_pressure_pa=600e5)
    assert handle.accepted
    wait_for(lambda: feedback and feedback[-1].gauge_pressure_pa > 5e5, 'the pressure to rise')
    cancel = cell.result_of(handle.cancel_goal_async(), 'the cancel response')
    assert len(cancel.goals_canceling) == 1
    done = cell.result_of(handle.get_result_async(), 'the result')
    result = done.result
    assert done.status == 5  # GoalStatus.STATUS_CANCELED
    assert not result.success and result.outcome == 'cancelled'
    assert result.final_state == 'IDLE'
    assert result.final_ram_position_m <= action.HOME_TOLERANCE_M
    assert 5e5 < result.peak_gauge_pressure_pa < 600e5
    idle_and_home(cell)


def test_a_stall_ends_the_goal_without_success_and_retracts(cell):
    idle_and_home(cell)
    node = cell.node
    # a rule no crimp meets: progress only at 1000 bar per 0.5 s
    node.stall_window_s, node.stall_pressure_pa, node.stall_travel_m = 0.5, 1000e5, 1.0
    try:
        handle, _ = cell.send(cutoff_pressure_pa=300e5)
        result = cell.result_of(handle.get_result_async(), 'the result').result
    finally:
        del node.stall_window_s, node.stall_pressure_pa, node.stall_travel_m
    assert not result.success and result.outcome == 'stall'
    assert result.reason.startswith('stall: no pressure rise')
    assert result.final_ram_position_m <= action.HOME_TOLERANCE_M
    idle_and_home(cell)


def test_a_fault_ends_the_goal_and_reset_frees_the_tool(cell, monkeypatch):
    idle_and_home(cell)
    node = cell.node

    def fail(*args, **kwargs):
        raise IntegrationError('injected failure')

    handle, feedback = cell.send()
    wait_for(lambda: feedback and feedback[-1].state == 'ADVANCING', 'ADVANCING')
    monkeypatch.setattr(node.stepper, 'step_until', fail)
    result = cell.result_of(handle.get_result_async(), 'the result').result
    monkeypatch.undo()
    assert not result.success and result.outcome == 'fault'
    assert 'injected failure' in result.reason and result.final_state == 'FAULT'
    refused, _ = cell.send()
    assert not refused.accepted and 'FAULT' in node.last_rejection
    from std_srvs.srv import Trigger
    reset = cell.client_node.create_client(Trigger, 'crimp_twin/reset')
    assert reset.wait_for_service(timeout_sec=WAIT_S)
    assert cell.result_of(reset.call_async(Trigger.Request()), 'the reset').success
    idle_and_home(cell)


@pytest.mark.parametrize('goal, reason', [
    ({'connector': 'no_such_splice'}, "unknown connector 'no_such_splice'"),
    ({'voltage_v': 25.0}, 'voltage_v above the pack maximum'),
    ({'voltage_v': float('nan')}, 'voltage_v not finite'),
    ({'cutoff_pressure_pa': 5000e5}, 'cutoff_pressure_pa: must be a number in'),
    # issue 29.2: a set point no crimp can reach (the ram never moved, success=true)
    ({'cutoff_pressure_pa': 1e-295}, 'cutoff_pressure_pa: must be a number in [185705, '),
    ({'cutoff_pressure_pa': 5e-324}, 'got 5e-324 Pa'),
    ({'voltage_v': 5e-324}, 'voltage_v below the pack minimum 12.5 V'),
    # issue 29.9: a cutoff in Pa said in Pa, and the value refused beside the limit
    ({'cutoff_pressure_pa': -1e5}, '7e+07] Pa (from the pressure that brings the die to '
                                   'the connector against the return spring to the sensor '
                                   'range), got -100000.0 Pa'),
    ({'voltage_v': 21.0000001}, 'voltage_v above the pack maximum 21 V, got 21.0000001 V'),
])
def test_goals_the_tool_cannot_run_are_rejected_with_the_reason(cell, goal, reason):
    idle_and_home(cell)
    handle, _ = cell.send(**goal)
    assert not handle.accepted
    assert reason in cell.node.last_rejection
    assert cell.node.diagnostic_values()['last_rejection'] == cell.node.last_rejection


def test_a_goal_for_another_connector_names_the_die_set(cell):
    other = sorted(set(cell.node.tool.connectors) - {cell.node.connector})
    if not other:
        pytest.skip('the tool file has one connector')
    handle, _ = cell.send(connector=other[0])
    assert not handle.accepted
    assert 'needs a twin started with connector:=%s' % other[0] in cell.node.last_rejection


def test_the_operator_crimps_through_the_action_and_refuses_a_rejected_voltage(cell):
    import io
    from crimp_twin.cli import operator
    idle_and_home(cell)
    node = cell.node
    op = operator.make_operator_node(context=node.context, namespace=NS)
    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(op)
    out = io.StringIO()
    try:
        script = operator.Script(op, ex, timeout_s=WAIT_S, out=out)
        results = script.run(2)
        # each crimp's figures are the node's own (its crimp records)
        for (crimp_time, energy), record in zip(results, node.crimps[-2:]):
            assert energy == pytest.approx(record.energy_j, rel=1e-9)
            assert crimp_time == pytest.approx(record.crimp_time_s, rel=1e-9)
        assert out.getvalue().count('crimp ') == 2
        rejected = node.rejected_inputs
        script = operator.Script(op, ex, timeout_s=WAIT_S, voltage_v=25.0)
        with pytest.raises(operator.Rejected, match='above the pack maximum 21 V'):
            script.crimp()
        assert node.rejected_inputs == rejected + 1
        assert node.state == 'IDLE'  # and the trigger was never pressed
        # leaving mid-crimp, the operator cancels its goal: the sim retracts the ram
        future = op.client.send_goal_async(op.Crimp.Goal())
        script.wait('the goal response', future.done)
        op.goal = future.result()
        assert op.goal.accepted
        script.wait('ADVANCING', lambda: node.state == 'ADVANCING')
        operator.release(op, ex)
        assert op.goal is None
        idle_and_home(cell)
        assert node.crimps[-1].crimp_time_s == results[-1][0]  # no cutoff: no new record
    finally:
        ex.shutdown(timeout_sec=5.0)
        op.destroy_node()


def test_the_managed_node_rejects_a_goal_until_active_then_crimps_as_offline(managed):
    node = managed.node
    assert node.state == 'INACTIVE'
    rejected = node.rejected_inputs
    handle, _ = managed.send()
    assert not handle.accepted
    assert node.rejected_inputs == rejected + 1
    assert node.last_rejection == '~/crimp goal: the node is not active'
    assert node.stepper.t == 0.0  # the trigger was never pressed, the model never stepped
    assert node.trigger_activate() == SUCCESS
    idle_and_home(managed)
    crimps_as_offline(managed)


def test_deactivating_the_managed_node_ends_its_running_goal(managed):
    node = managed.node
    assert node.trigger_activate() == SUCCESS
    idle_and_home(managed)
    handle, feedback = managed.send(cutoff_pressure_pa=600e5)  # no cutoff before deactivate
    assert handle.accepted
    wait_for(lambda: feedback and feedback[-1].gauge_pressure_pa > 5e5, 'the pressure to rise')
    assert node.trigger_deactivate() == SUCCESS
    done = managed.result_of(handle.get_result_async(), 'the result')
    result = done.result
    assert done.status == 6  # GoalStatus.STATUS_ABORTED
    assert not result.success and result.outcome == 'aborted'
    assert result.reason == 'the node was deactivated'
    assert 5e5 < result.peak_gauge_pressure_pa < 600e5
    assert not node.goal_running()
    # the node's own set point back in force, for the next activation
    assert node.stepper.cutoff_pressure_pa == pytest.approx(CUTOFF_BAR * 1e5)


def test_the_cutoff_floor_is_the_return_spring_at_the_die_contact(cell):
    """Issue 29.2: the floor from the tool file's numbers, by hand (an independent path)."""
    import math
    from crimp_twin.node import settings
    tool = cell.node.tool
    cyl, load = tool.cylinder, tool.connectors[DEFAULT_CONNECTOR]
    force_n = cyl.spring_rate_n_per_m * (cyl.spring_preload_m + load.contact_position_m)
    area_m2 = math.pi / 4 * cyl.ram_diameter_m ** 2
    floor = force_n / area_m2
    # above the preload's pressure (the spring compressed on to the contact) and, the
    # whole no-load stroke, under the paper's 1 % of the 700 bar sensor
    assert cyl.spring_rate_n_per_m * cyl.spring_preload_m / area_m2 < floor
    helpers.within_paper('cylinder_no_load_pressure_bar', floor / 1e5)
    assert settings.cutoff_floor_pa(tool, DEFAULT_CONNECTOR) == pytest.approx(floor)
    described = cell.node.describe_parameter('cutoff_pressure_bar')
    assert described.floating_point_range[0].from_value == pytest.approx(floor / 1e5)
    assert not cell.node.set_parameters(
        [Parameter('cutoff_pressure_bar', value=1e-300)])[0].successful


def test_a_cutoff_before_the_die_reaches_the_connector_is_no_success(cell):
    """Issue 29.2: 2 bar stops the motor with the ram 4 mm out, the splice at 6.9 mm."""
    idle_and_home(cell)
    handle, _ = cell.send(cutoff_pressure_pa=2.0e5)
    assert handle.accepted
    result = cell.result_of(handle.get_result_async(), 'the result').result
    contact = cell.node.tool.connectors[DEFAULT_CONNECTOR].contact_position_m
    assert result.outcome == 'cutoff' and not result.success
    assert 'short of the connector' in result.reason
    assert 0.0 < result.cutoff_ram_position_m < contact - action.CLOSED_TOLERANCE_M
    idle_and_home(cell)


def test_a_goal_voltage_applies_to_that_goal_only(cell):
    """Issue 29.2: a goal's voltage_v stayed in force after the goal."""
    from crimp_twin.twin import realtime
    idle_and_home(cell)
    node = cell.node
    before = node.inputs.latest[realtime.VOLTAGE]
    handle, _ = cell.send(voltage_v=15.0, cutoff_pressure_pa=40e5)
    assert handle.accepted
    result = cell.result_of(handle.get_result_async(), 'the result').result
    at = {v: run_crimp(node.tool, DEFAULT_CONNECTOR, voltage_v=v, cutoff_pressure_pa=40e5)[0]
          for v in (15.0, 18.0)}
    assert result.success
    # the crimp at 15 V (2.68 s offline; at 18 V 2.27 s): within the 3 % the state a goal
    # starts from (the crimps before it) makes
    assert result.crimp_time_s == pytest.approx(at[15.0].crimp_time_s, rel=0.03)
    assert at[18.0].crimp_time_s < 0.9 * at[15.0].crimp_time_s
    assert before == 18.0 and node.inputs.latest[realtime.VOLTAGE] == before
    wait_for(lambda: node.diagnostic_values()['voltage_v'] == before, 'the voltage back')
    idle_and_home(cell)


def test_two_sims_of_one_name_refuse_goals_while_the_name_is_shared(interfaces):
    """
    Issue 29.6: two twins of one name both executed one goal.

    Each twin a DDS participant of its own, the client a third; the first twin has run
    long past the old 10 s look-out when the second one starts.
    """
    from crimp_twin.node.sim_node import SimNode
    Crimp, _ = interfaces
    ns = '/act_twins'
    contexts, nodes, executors, threads = [], [], [], []

    def participant(make):
        context = rclpy.Context()
        rclpy.init(context=context)
        node = make(context)
        ex = SingleThreadedExecutor(context=context)
        ex.add_node(node)
        thread = threading.Thread(target=ex.spin, daemon=True)
        thread.start()
        contexts.append(context)
        nodes.append(node)
        executors.append(ex)
        threads.append(thread)
        return node

    params = [Parameter('real_time_factor', value=4.0), Parameter('max_lag_s', value=5.0)]
    try:
        first = participant(lambda c: SimNode(context=c, namespace=ns,
                                              parameter_overrides=params))
        client_node = participant(lambda c: Node('cell', namespace=ns, context=c))
        client = ActionClient(client_node, Crimp, 'crimp_twin/crimp')
        assert client.wait_for_server(timeout_sec=WAIT_S)
        first_start = time.monotonic()
        wait_for(lambda: first.stats.total.ticks > 0 and first.state == 'IDLE', 'IDLE')
        first._started_s = first_start - 100.0  # (the old look-out ended 10 s after this)
        second = participant(lambda c: SimNode(context=c, namespace=ns,
                                               parameter_overrides=params))
        wait_for(lambda: first.duplicate_name and second.duplicate_name,
                 'both twins to see the other')
        rejected = [n.rejected_inputs for n in (first, second)]
        future = client.send_goal_async(Crimp.Goal(cutoff_pressure_pa=40e5))
        wait_for(future.done, 'the goal response')
        assert not future.result().accepted
        wait_for(lambda: all(n.rejected_inputs > r for n, r in zip((first, second), rejected)),
                 'both twins to refuse the goal')
        for node in (first, second):
            assert 'another node is named %s/crimp_twin' % ns in node.last_rejection
            assert 'neither does while the name is shared' in node.last_rejection
            assert not node.stepper.outputs()['trigger']  # never pressed
        # the second one gone, the first takes goals again
        executors[2].shutdown(timeout_sec=5.0)
        second.destroy_node()
        wait_for(lambda: not first.duplicate_name, 'the name to be free',
                 timeout=WAIT_S)
        future = client.send_goal_async(Crimp.Goal(cutoff_pressure_pa=40e5))
        wait_for(future.done, 'the goal response')
        assert future.result().accepted
        result = future.result().get_result_async()
        wait_for(result.done, 'the result')
        assert result.result().result.success
        client.destroy()
    finally:
        for ex in executors:
            ex.shutdown(timeout_sec=5.0)
        for thread in threads:
            thread.join(timeout=5.0)
        for node in nodes:
            node.destroy_node()
        for context in contexts:
            rclpy.try_shutdown(context=context)
        gc.collect()
