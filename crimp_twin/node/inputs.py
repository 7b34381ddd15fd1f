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
The node's inputs: trigger, retract and battery voltage, handed to the twin's queue.

``Inputs`` owns the subscriptions and the input counters (received, lost, rejected); the
twin queues each change at its model time (``Twin.put``) and refuses a trigger while a
``~/crimp`` goal holds the triggers.
"""

from std_msgs.msg import Bool, Float64

from . import settings
from .interface import COMMAND_QOS, WARN_THROTTLE_S
from ..twin import realtime
from ..twin.realtime import RETRACT, TRIGGER, VOLTAGE


class Inputs:
    """Receive, check, count and hand on the node's input messages."""

    def __init__(self, node):
        self.node = node
        self.configure()

    def configure(self):
        """Start the counters afresh (a new twin)."""
        self.received = 0
        self.rejected = 0
        self.last_rejection = ''
        self.gaps = {kind: realtime.SequenceGaps() for kind in realtime.INPUTS}

    def make(self):
        """Subscribe to the input topics (counting lost messages where rclpy can)."""
        node = self.node
        for msg_type, topic, kind, callback in (
                (Bool, 'trigger', TRIGGER, self.on_trigger),
                (Bool, 'retract', RETRACT, self.on_retract),
                (Float64, 'battery_voltage', VOLTAGE, self.on_voltage)):
            if node.count_lost_inputs:
                callback = self.counting(callback, topic, kind)
            node.entities.append(node.create_subscription(
                msg_type, topic, node.locked(callback), COMMAND_QOS))

    def model_now(self):
        twin = self.node.twin
        if not self.node.active:
            return twin.t  # held: applies from the first sample after activation
        return twin.clock.model_time(self.node.ticking.clock_now_ns())

    def counting(self, callback, topic, kind):
        """Wrap an input callback to count the messages lost before each one on ``topic``."""
        gaps = self.gaps[kind]
        node = self.node

        def with_info(msg, info):
            gid = info.get('publisher_gid') if isinstance(info, dict) else None
            seq = info.get('publication_sequence_number') if isinstance(info, dict) else None
            if gid is not None and seq and seq < 2**63:  # (0 or 2**64-1: unsupported)
                lost = gaps.see(bytes(gid.get('data', b'')), seq)
                if lost:
                    node.diagnostics.warn()
                    # (named by its topic: the kind, 'voltage_v', is no name a user sees)
                    node.get_logger().warning(
                        '%d message(s) on %s lost before this one (%d in total): the input '
                        'queue overflowed or the network dropped them'
                        % (lost, node.resolve_topic_name(topic), gaps.lost),
                        throttle_duration_sec=WARN_THROTTLE_S)
            callback(msg)

        return with_info

    def on_trigger(self, msg):
        self._put(TRIGGER, msg.data)

    def on_retract(self, msg):
        self._put(RETRACT, msg.data)

    def on_voltage(self, msg):
        twin = self.node.twin
        problem = settings.voltage_problem(self.node.params.tool, msg.data)
        if problem is not None:
            self.received += 1
            self.reject('battery_voltage %s: kept %g V' % (problem, twin.inputs.latest[VOLTAGE]))
            return
        self._put(VOLTAGE, float(msg.data))

    def _put(self, kind, value):
        self.received += 1
        refused = self.node.twin.put(kind, value, self.model_now())
        if refused is not None:
            self.reject(refused)

    def reject(self, why):
        self.rejected += 1
        self.last_rejection = why
        self.node.diagnostics.warn()
        self.node.get_logger().warning('rejected %s (%d rejected so far)'
                                       % (why, self.rejected),
                                       throttle_duration_sec=WARN_THROTTLE_S)
