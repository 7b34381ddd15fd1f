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
``~/inject_fault`` of the node, through a real rclpy client (crimp_twin_interfaces/srv).

Refused while ``faults_enabled`` is false; bad requests refused with their reason while
the node ticks on; a stuck sensor injected into a running twin: the relief valve holds
the published cylinder pressure in its band, and the diagnostics name the fault.
"""

from crimp_twin.model.states import F
import helpers
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import FluidPressure
from std_msgs.msg import Bool

WAIT_S = 60.0


def wait_for(predicate, what, timeout=WAIT_S):
    helpers.wait_for(predicate, what, timeout)


class Bench:
    """A SimNode in ``namespace`` and a client node: the service client, trigger, pressure."""

    def __init__(self, context, srv, namespace, enabled, bag=None):
        from crimp_twin.node.sim_node import SimNode
        self.srv = srv
        params = [Parameter('real_time_factor', value=4.0), Parameter('max_lag_s', value=5.0),
                  Parameter('faults_enabled', value=enabled)]
        if bag:
            params.append(Parameter('record_bag', value=bag))
        self.node = SimNode(context=context, namespace=namespace, parameter_overrides=params)
        self.client_node = Node('bench', namespace=namespace, context=context)
        self.client = self.client_node.create_client(srv, 'crimp_twin/inject_fault')
        self.trigger = self.client_node.create_publisher(Bool, 'trigger', 10)
        self.pressure = []
        self.client_node.create_subscription(FluidPressure, 'cylinder_pressure',
                                             self.pressure.append, 10)
        self.spinning = helpers.Spinning(context, (self.node, self.client_node))
        assert self.client.wait_for_service(timeout_sec=WAIT_S)
        wait_for(lambda: self.trigger.get_subscription_count() > 0, 'the trigger subscription')

    def call(self, *faults):
        future = self.client.call_async(self.srv.Request(faults=list(faults)))
        wait_for(future.done, 'the ~/inject_fault response')
        return future.result()

    def ticks_on(self):
        """Wait for the model clock to move on: the node kept ticking."""
        t0 = self.node.stepper.t
        wait_for(lambda: self.node.stepper.t > t0 + 0.05, 'the model clock to advance')

    def close(self):
        self.spinning.stop()
        self.client_node.destroy_node()
        self.node.destroy_node()


@pytest.fixture(scope='module')
def srv(interfaces):
    from crimp_twin.node.faults import load_service
    service = load_service()
    assert service is not None, 'crimp_twin_interfaces built without InjectFault'
    return service


def _bench(srv, namespace, enabled, bag=None):
    yield from helpers.in_context(lambda context: Bench(context, srv, namespace, enabled, bag))


@pytest.fixture(scope='module')
def enabled(srv):
    yield from _bench(srv, '/flt', True)


def test_refused_while_faults_are_disabled(srv):
    for bench in _bench(srv, '/flt_off', False):
        response = bench.call('sensor:stuck:0')
        assert not response.accepted and 'faults are disabled' in response.message
        assert list(response.active) == []
        assert bench.node.diagnostic_values()['injected_faults'] == ''
        bench.ticks_on()


@pytest.mark.parametrize('faults, words', [
    (('pump:stuck:1',), "unknown unit 'pump'"),
    (('sensor:stuck:900',), 'sensor:stuck: magnitude must be in [0, 700] bar'),
    (('oil:air',), 'oil:air: magnitude: missing'),
    (('cell9:capacity:0.5',), 'the pack has cells cell1 ... cell5'),   # (the default cp2.0)
    (('sensor:off', 'sensor:off'), 'sensor:off: given twice'),
    (('sensor:offset:1:-2',), 'onset_s must be in [0, 600] s'),
])
def test_bad_requests_are_refused_with_the_reason_and_the_node_ticks_on(enabled, faults,
                                                                        words):
    response = enabled.call(*faults)
    assert not response.accepted and words in response.message, response.message
    assert enabled.node.fault is None
    enabled.ticks_on()


def test_stuck_sensor_the_relief_valve_bounds_the_published_pressure(enabled):
    node = enabled.node
    prm = node.stepper.prm
    crack, full = prm[F.REL_CRACK], prm[F.REL_FULL]
    response = enabled.call('sensor:stuck:0')
    assert response.accepted and list(response.active) == ['sensor:stuck:0:0:0']
    assert node.diagnostic_values()['injected_faults'] == 'sensor:stuck:0:0:0'
    assert node.diagnostic_values()['faults_enabled'] is True
    atm = node.stepper.tool.fluid.atmospheric_pressure_pa
    n0 = len(enabled.pressure)
    enabled.trigger.publish(Bool(data=True))
    # no cutoff: the cylinder climbs to the relief valve's cracking pressure ...
    wait_for(lambda: any(m.fluid_pressure - atm > crack for m in enabled.pressure[n0:]),
             'the cylinder pressure above the cracking pressure', timeout=120.0)
    t_open = node.stepper.t
    wait_for(lambda: node.stepper.t > t_open + 2.0, 'two more seconds of model time')
    seen = [m.fluid_pressure - atm for m in enabled.pressure[n0:]]
    # ... and stays in its band while the motor runs on: the tool survives
    assert max(seen) < full
    assert node.outputs['motor_on'] and node.fault is None
    enabled.trigger.publish(Bool(data=False))
    healthy = enabled.call()
    assert healthy.accepted and list(healthy.active) == []
    assert node.diagnostic_values()['injected_faults'] == ''


def test_the_nodes_bag_records_what_was_injected(srv, tmp_path):
    import json
    import pathlib
    from rosbags.highlevel import AnyReader
    bag = str(tmp_path / 'bench_bag')
    for bench in _bench(srv, '/flt_bag', True, bag):
        assert bench.call('oil:air:0.05:1:2').accepted
        assert not bench.call('oil:air:0.5').accepted     # refused: not recorded
        assert bench.call().accepted
        bench.ticks_on()
    with AnyReader([pathlib.Path(bag)]) as reader:
        cons = [c for c in reader.connections if c.topic == '/flt_bag/fault_truth']
        truths = [json.loads(reader.deserialize(raw, c.msgtype).data)['faults']
                  for c, _, raw in reader.messages(connections=cons)]
    assert [[f['spec'] for f in t] for t in truths] == [['oil:air:0.05:1:2'], []]
    assert truths[0][0]['level'] == 0.0      # at injection, before its onset
