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
Names, QoS profiles and warning rates that the parts of the ``crimp_twin`` node share.

The node's clients (``operator``, ``live``, the tests and benches) use the same profiles;
``sim_node`` re-exports them under their old names.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..streams import NODE_NAME  # noqa: F401  (the parts of the node take it from here)
# Diagnostics stay at WARN this long after a rejected input or a jump ahead [s].
WARN_HOLD_S = 5.0
# Rate limit of the warnings about rejected inputs and jumps ahead [s].
WARN_THROTTLE_S = 5.0
# State-change and reset log lines: at most LOG_BURST per LOG_PERIOD_S, then a count.
LOG_PERIOD_S = 5.0
LOG_BURST = 5
# rclpy (Iron and newer) passes the rmw message info, with the publishers' sequence
# numbers, to a two-argument callback: the node counts the input messages lost with it.
try:
    from rclpy.subscription import Subscription as _Subscription
    WITH_MESSAGE_INFO = hasattr(_Subscription.CallbackType, 'WithMessageInfo')
except (ImportError, AttributeError):
    WITH_MESSAGE_INFO = False


def _reliable_volatile():
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


COMMAND_QOS = _reliable_volatile()
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
# the streams (REP 2003: reliable, as SystemDefaultsQoS; qos_reliability best_effort gives
# qos_profile_sensor_data instead)
STREAM_QOS = _reliable_volatile()
DIAGNOSTICS_QOS = _reliable_volatile()
# Services (~/reset): the request queue holds a burst of callers, not rmw's default 10, so
# every request of a burst is answered (a request costs a few hundred bytes while queued).
SERVICE_QUEUE_DEPTH = 1000
SERVICE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SERVICE_QUEUE_DEPTH,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
