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
A ``/clock`` message no ROS time can hold is refused, not raised into the executor.

rclpy's ``TimeSource`` turns every ``/clock`` message into a ``Time``, which raises for
negative seconds (an int32 overflow in a peer, say); the exception ends ``spin()`` and
with it the node.  Any peer can set ``use_sim_time`` true first, so any peer could end any
node in two messages.  ``guard(node)`` wraps the callback of the node's ``/clock``
subscription (the one rclpy's time source creates while ``use_sim_time`` is true) through
the subscription's public ``callback`` property, at once and after every parameter change
(the time source creates it anew when ``use_sim_time`` turns true): such a message is
dropped, counted, and said in a rate-limited warning; the clock keeps the last time it held.
"""

import time

from rosgraph_msgs.msg import Clock

from .interface import LOG_BURST, LOG_PERIOD_S
from ..twin import realtime

CLOCK_TOPIC = '/clock'


class ClockGuard:
    """The refused ``/clock`` messages of one node: how many, and the last one's reason."""

    def __init__(self, node):
        self.node = node
        self.refused = 0
        self.last = ''
        self._throttle = realtime.LogThrottle(LOG_PERIOD_S, LOG_BURST)
        self._guarded = set()  # the callbacks made here (not wrapped twice)

    def refuse(self, msg, exc):
        self.refused += 1
        self.last = '/clock %d s %d ns refused: %s' % (msg.clock.sec, msg.clock.nanosec, exc)
        held = self._throttle.allow(time.monotonic())
        if held is not None:
            self.node.get_logger().warning(
                '%s; the clock holds its last time%s' % (
                    self.last, ' (%d similar lines held back)' % held if held else ''))

    def guarded(self, callback):
        """Return ``callback`` refusing, not raising, what it cannot convert."""
        def clock_callback(msg):
            try:
                callback(msg)
            except (ValueError, OverflowError, TypeError) as exc:
                self.refuse(msg, exc)

        self._guarded.add(clock_callback)
        return clock_callback

    def wrap_all(self):
        """Guard the node's ``/clock`` subscriptions not guarded yet."""
        for sub in self.node.subscriptions:
            if (sub.topic_name == CLOCK_TOPIC and sub.msg_type is Clock
                    and sub.callback not in self._guarded):
                sub.callback = self.guarded(sub.callback)

    def on_parameters(self, params):
        if any(p.name == 'use_sim_time' for p in params):
            self.wrap_all()


def guard(node):
    """Make ``node``'s ``/clock`` subscription refuse what rclpy cannot convert; return it."""
    watch = ClockGuard(node)
    watch.wrap_all()
    node.add_post_set_parameters_callback(watch.on_parameters)
    return watch
