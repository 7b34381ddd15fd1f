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
The node's inputs: trigger, retract and battery voltage, queued to act at model times.

A mixin of ``SimNode``: the queue itself is ``realtime.InputQueue``.
"""

import time

from std_msgs.msg import Bool, Float64

from . import settings
from .interface import COMMAND_QOS, WARN_HOLD_S, WARN_THROTTLE_S
from ..twin import realtime


class InputsMixin:
    """Receive, check, count and apply the node's input messages."""

    def _make_subscriptions(self):
        """Subscribe to the input topics (counting lost messages where rclpy can)."""
        for msg_type, topic, callback in ((Bool, 'trigger', self._on_trigger),
                                          (Bool, 'retract', self._on_retract),
                                          (Float64, 'battery_voltage', self._on_voltage)):
            if self.count_lost_inputs:
                callback = self._counting(callback, topic)
            self._entities.append(self.create_subscription(
                msg_type, topic, self._locked(callback), COMMAND_QOS))

    def _model_now(self):
        if not self._active:
            return self.stepper.t  # held: applies from the first sample after activation
        return self.model_clock.model_time(self._clock_now_ns())

    def _counting(self, callback, topic):
        """Wrap an input callback to count the messages lost before each one on ``topic``."""
        kind = {self._on_trigger: realtime.TRIGGER, self._on_retract: realtime.RETRACT,
                self._on_voltage: realtime.VOLTAGE}[callback]
        gaps = self.input_gaps[kind]

        def with_info(msg, info):
            gid = info.get('publisher_gid') if isinstance(info, dict) else None
            seq = info.get('publication_sequence_number') if isinstance(info, dict) else None
            if gid is not None and seq and seq < 2**63:  # (0 or 2**64-1: unsupported)
                lost = gaps.see(bytes(gid.get('data', b'')), seq)
                if lost:
                    self._warn_until = time.monotonic() + WARN_HOLD_S
                    # (named by its topic: the kind, 'voltage_v', is no name a user sees)
                    self.get_logger().warning(
                        '%d message(s) on %s lost before this one (%d in total): the input '
                        'queue overflowed or the network dropped them'
                        % (lost, self.resolve_topic_name(topic), gaps.lost),
                        throttle_duration_sec=WARN_THROTTLE_S)
            callback(msg)

        return with_info

    def _on_trigger(self, msg):
        self.inputs_received += 1
        if not self._refused_in_goal('trigger', msg.data):
            self.inputs.put(realtime.TRIGGER, msg.data, self._model_now())

    def _on_retract(self, msg):
        self.inputs_received += 1
        if not self._refused_in_goal('retract', msg.data):
            self.inputs.put(realtime.RETRACT, msg.data, self._model_now())

    def _refused_in_goal(self, topic, value):
        """Refuse a trigger message while a ~/crimp goal holds the triggers (node/action.py)."""
        if not self.goal_running():
            return False
        self._reject('%s %s: a ~/crimp goal holds the triggers (cancel it first)'
                     % (topic, str(bool(value)).lower()))
        return True

    def _on_voltage(self, msg):
        self.inputs_received += 1
        problem = settings.voltage_problem(self.tool, msg.data)
        if problem is not None:
            self._reject('battery_voltage %s: kept %g V'
                         % (problem, self.inputs.latest[realtime.VOLTAGE]))
            return
        self.inputs.put(realtime.VOLTAGE, msg.data, self._model_now())
        goal = self._goal
        if goal is not None and goal.voltage_after is not None:
            goal.voltage_after = float(msg.data)  # the topic's voltage, after the goal

    def _reject(self, why):
        self.rejected_inputs += 1
        self.last_rejection = why
        self._warn_until = time.monotonic() + WARN_HOLD_S
        self.get_logger().warning('rejected %s (%d rejected so far)'
                                  % (why, self.rejected_inputs),
                                  throttle_duration_sec=WARN_THROTTLE_S)

    def _apply(self, kind, value):
        if kind == realtime.TRIGGER:
            if value and not self._applied_trigger:
                self._press_energy_j = self.stepper.outputs()['energy_j']
                self._press_stamp_ns = self.model_clock.clock_ns(self.stepper.t)
                if self.heat is not None:
                    self._pack_press()  # the tool at the temperatures now (battery.py)
            self._applied_trigger = value
            self.stepper.set_input(trigger=value)
        elif kind == realtime.RETRACT:
            self.stepper.set_input(retract=value)
        else:
            self.stepper.set_input(voltage_v=value)
        # the input kinds are write_inputs' keywords; it applies from the next sample on
        self._record('write_inputs', self.stepper.t, **{kind: value})
