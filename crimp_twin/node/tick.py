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
The node's real-time loop: each tick steps the model to the clock and publishes.

A mixin of ``SimNode``: the pacing arithmetic lives in ``realtime``; a failed integration
is a FAULT until ``~/reset``, which is here too.
"""

import math
import time

from rclpy.timer import TimerInfo

from . import realtime
from .interface import WARN_HOLD_S, WARN_THROTTLE_S
from ..model.simulate import IntegrationError


class TickMixin:
    """Step the model on the timer; note crimps and faults; reset on request."""

    def _on_tick(self, info: TimerInfo = None):
        # one read of the node's clock per tick (issue 22: two were a good part of a
        # tick); the lag below adds the steady time the tick took, under the system clock
        clock_ns = self.get_clock().now().nanoseconds
        if clock_ns <= 0:
            return  # use_sim_time and no /clock yet
        steady_ns = self._steady_now_ns()
        jump_s = 0.0 if self._anchor_stale else realtime.clock_jump_s(
            clock_ns - self._last_clock_ns, steady_ns - self._last_steady_ns)
        self._last_steady_ns = steady_ns
        if jump_s:
            self.stats.record_jump(jump_s)
            self.get_logger().warning(
                'the clock jumped %s by %.6g s between two ticks: the model carries on from '
                'its state (a jump, not missed periods)' % ('back' if jump_s < 0 else
                                                            'forward', abs(jump_s)),
                throttle_duration_sec=WARN_THROTTLE_S)
        if self._anchor_stale or jump_s:
            # first tick, clock source switched or the clock jumped: carry on from here
            self.model_clock.restart(clock_ns, self.stepper.t, self._effective_rtf())
            self._anchor_stale = False
            # /clock does not move within a callback of this executor: no steady time then
            self._tick_on_sim_time = self._sim_time()
            lateness_s = 0.0
        elif info is not None:
            lateness_s = max(0.0, (clock_ns - info.expected_call_time.nanoseconds) * 1e-9)
        else:
            lateness_s = 0.0
        self._last_clock_ns = clock_ns
        ts = self.sample_period_s
        target = self.model_clock.model_time(clock_ns)
        backlog = target - self.stepper.t
        skipped = 0.0
        if backlog > self.pacing.max_lag_s:
            skipped = backlog
            self.stepper.skip_to(target)
            self._warn_until = time.monotonic() + WARN_HOLD_S
            self.get_logger().warning(
                'model %.0f ms behind the clock (max_lag_s %g): jumped ahead, state held'
                % (1e3 * backlog, self.pacing.max_lag_s), throttle_duration_sec=WARN_THROTTLE_S)
        events = self.inputs.pop_all()
        if self.fault is None:
            try:
                budget = int(math.ceil(self.pacing.max_lag_s / ts)) + 1
                # a change never acts on a sample already published: one that arrived
                # within the sample the last tick published applies from the next one
                earliest = self._published_t + ts
                for t_event, kind, value in events:
                    budget -= self.stepper.step_until(max(t_event, earliest) - ts,
                                                      max_samples=max(budget, 0))
                    self._apply(kind, value)
                self.stepper.step_until(target - ts, max_samples=max(budget, 0))
            except IntegrationError as exc:
                self._enter_fault(exc)
        if self.fault is not None:
            for _, kind, value in events:
                self._apply(kind, value)
            self.stepper.skip_to(target)
        reached = self.stepper.t > target - ts - 1e-9
        # the lag: how far the model's time trails the clock once the tick has stepped
        now_ns = clock_ns
        if not self._tick_on_sim_time:
            now_ns += self._steady_now_ns() - steady_ns
        lag = self.model_clock.model_time(now_ns) - self.stepper.t
        self.stats.record(lateness_s=lateness_s, period_s=self.pacing.period_s,
                          reached=reached, lag_s=max(lag, 0.0), backlog_s=max(backlog, 0.0),
                          skipped_s=skipped)
        out = self.stepper.outputs()
        self.outputs = out  # the latest outputs, for readers in other threads (tests)
        self._published_t = out['t']
        if self.fault is None:  # the state of a failed integration is no crimp
            self._note_crimp(out)
        state = realtime.tool_state(out, self.fault is not None)
        if self.fault is None:
            self._publish_streams(out)
            self._record('write_outputs', out['t'], dict(out, tool_state=state))
        self._publish_state(state)
        self._crimp_progress(out, state)  # the ~/crimp goal, if one runs (node/action.py)

    def _enter_fault(self, exc):
        self.fault = str(exc)
        self.get_logger().error('model failed, FAULT until ~/reset: %s' % exc)

    def _note_crimp(self, out):
        cut = out['cutoff_time_s']
        if cut is None or cut == self._last_cutoff_s:
            return
        self._last_cutoff_s = cut
        start = out['trigger_time_s'] if out['trigger_time_s'] is not None else cut
        record = realtime.CrimpRecord(
            trigger_time_s=start, cutoff_time_s=cut, crimp_time_s=cut - start,
            energy_j=out['energy_j'] - self._press_energy_j)
        self.crimps.append(record)
        self.get_logger().info('cutoff: crimp %d took %.3f s, %.1f J'
                               % (len(self.crimps), record.crimp_time_s, record.energy_j))

    def _on_reset(self, request, response):
        # inputs that arrived before the request act before it: a press queued for the
        # next tick must not run the freshly reset model (it is held, not replayed)
        for _, kind, value in self.inputs.pop_all():
            self._apply(kind, value)
        self.stepper.reset()
        self.fault = None
        self._press_energy_j = 0.0
        self._last_cutoff_s = None
        self._publish_state(realtime.tool_state(self.stepper.outputs()))
        self._crimp_abort('~/reset during the goal')
        response.success = True
        response.message = 'model reset at model time %.3f s' % self.stepper.t
        self._log_limited(self._log_reset, response.message)
        return response
