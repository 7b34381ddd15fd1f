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
node in two messages.  ``guard(node)`` wraps the node's time source callback: such a
message is dropped, counted, and said in a rate-limited warning; the clock keeps the last
time it held.
"""

import time

from . import realtime
from .interface import LOG_BURST, LOG_PERIOD_S


class ClockGuard:
    """The refused ``/clock`` messages of one node: how many, and the last one's reason."""

    def __init__(self, node):
        self.node = node
        self.refused = 0
        self.last = ''
        self._throttle = realtime.LogThrottle(LOG_PERIOD_S, LOG_BURST)

    def refuse(self, msg, exc):
        self.refused += 1
        self.last = ('/clock %d s %d ns refused: %s' % (msg.clock.sec, msg.clock.nanosec, exc))
        held = self._throttle.allow(time.monotonic())
        if held is not None:
            self.node.get_logger().warning(
                '%s; the clock holds its last time%s' % (
                    self.last, ' (%d similar lines held back)' % held if held else ''))


def guard(node):
    """
    Make ``node``'s ``/clock`` subscription refuse what rclpy cannot convert; return the guard.

    rclpy gives no public hook into the time source of a node: its ``clock_callback`` is
    wrapped on the instance (used by the ``/clock`` subscription created when
    ``use_sim_time`` turns true), and the subscription made already, if any (the node was
    created with ``use_sim_time``), gets the wrapped callback through its public setter.
    """
    watch = ClockGuard(node)
    source = getattr(node, '_time_source', None)
    if source is None:
        return watch
    original = source.clock_callback

    def clock_callback(msg):
        try:
            original(msg)
        except (ValueError, OverflowError, TypeError) as exc:
            watch.refuse(msg, exc)

    source.clock_callback = clock_callback
    subscription = getattr(source, '_clock_sub', None)
    if subscription is not None:
        subscription.callback = clock_callback
    return watch
