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

A mixin of ``SimNode``: the pacing arithmetic lives in ``realtime``, the tick thread in
``ticker``; a failed integration (or a crash of the tick) is a FAULT until ``~/reset``,
which is here too.

Two paths call the same tick.  On the system clock a tick thread (``ticker.TickThread``)
paces it by the steady clock, off the executor (a wake-up of rclpy's default executor
costs most of a 1 kHz period, issue 22).  Under ``use_sim_time`` the executor's timer on
the node clock calls it, so a stepped ``/clock`` steps the model deterministically.  The
model is stepped by one thread at a time: the tick, and every executor callback that
touches the model (inputs, ``~/reset``, parameters, diagnostics, the action's goals,
lifecycle transitions), hold the node's model lock.
"""

import functools
import math
import threading
import time
import traceback

from rclpy.timer import TimerInfo

from . import ticker
from .interface import WARN_HOLD_S, WARN_THROTTLE_S
from ..config import clip
from ..model.simulate import IntegrationError
from ..twin import realtime


class TickMixin:
    """Step the model on the tick; note crimps and faults; reset on request."""

    # the tick thread's clocks (a test steps its own)
    tick_clocks = ticker.SYSTEM_CLOCKS

    def _make_model_lock(self):
        self._model_lock = threading.RLock()
        self._ticker = None

    def _locked(self, callback):
        """Wrap an executor callback to run under the model lock."""
        lock = self._model_lock

        @functools.wraps(callback)
        def locked(*args):
            with lock:
                return callback(*args)
        return locked

    # -- starting and stopping --------------------------------------------------------

    def _start_ticking(self):
        """Tick on the executor's timer under use_sim_time, else on a tick thread."""
        if self._sim_time():
            self._timer = self.create_timer(self.pacing.period_s, self._on_tick)
        else:
            self._ticker = ticker.TickThread(
                self._on_thread_tick, self.pacing.period_s, lock=self._model_lock,
                on_error=self._on_tick_error, clocks=self.tick_clocks,
                name='%s-tick' % self.get_name())
            self._ticker.start()

    def _stop_ticking(self):
        """Stop the timer or the tick thread (after the tick in progress)."""
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = None
        tick_thread, self._ticker = self._ticker, None
        if tick_thread is not None and not tick_thread.stop():
            self.get_logger().error('the tick thread did not stop within 5 s')

    def _retime_ticking(self):
        """Tick at the new ``publish_rate_hz`` (or on the clock ``use_sim_time`` names)."""
        if self._ticker is not None and not self._sim_time():
            self._ticker.set_period(self.pacing.period_s)
        elif self._timer is not None or self._ticker is not None:
            self._stop_ticking()
            self._start_ticking()

    def _clock_now_ns(self):
        """Return the node clock [ns]: the tick thread's system clock, else rclpy's."""
        if self._ticker is not None:
            return self.tick_clocks.system_ns()
        return self.get_clock().now().nanoseconds

    # -- the tick ---------------------------------------------------------------------

    def _on_tick(self, info: TimerInfo = None):
        """Tick from the executor's timer (use_sim_time)."""
        clock_ns = self.get_clock().now().nanoseconds
        if clock_ns <= 0:
            return  # use_sim_time and no /clock yet
        lateness_s = 0.0
        if info is not None:
            lateness_s = max(0.0, (clock_ns - info.expected_call_time.nanoseconds) * 1e-9)
        with self._model_lock:
            self._tick(clock_ns, lateness_s)

    def _on_thread_tick(self, lateness_s):
        """Tick from the tick thread, which holds the model lock."""
        self._tick(self.tick_clocks.system_ns(), max(lateness_s, 0.0))

    def _on_tick_error(self, exc):
        """Enter FAULT after a tick raised; tick on (True) unless the context went."""
        if not self.context.ok():
            return False  # the context went (SIGINT): the node is being destroyed
        self.tick_errors += 1
        if self.fault is None:  # (one log per fault: the same error may repeat every tick)
            self.fault = 'the tick failed (%s: %s)' % (type(exc).__name__, clip(exc))
            self.get_logger().error('the tick failed, FAULT until ~/reset:\n%s' % ''.join(
                traceback.format_exception(type(exc), exc, exc.__traceback__)).rstrip())
        try:
            self._publish_state(realtime.FAULT)
        except Exception:  # noqa: B902  (the state is best effort here)
            pass
        return True

    def _tick(self, clock_ns, lateness_s):
        # one read of the node's clock per tick (issue 22: two were a good part of a
        # tick); the lag below adds the steady time the tick took, under the system clock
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
        stepper, pacing, model_clock = self.stepper, self.pacing, self.model_clock
        if self._anchor_stale or jump_s:
            # first tick, clock source switched or the clock jumped: carry on from here
            model_clock.restart(clock_ns, stepper.t, self._effective_rtf())
            self._anchor_stale = False
            # /clock does not move within a callback of this executor: no steady time then
            self._tick_on_sim_time = self._sim_time()
            lateness_s = 0.0
        self._last_clock_ns = clock_ns
        ts = self.sample_period_s
        target = model_clock.model_time(clock_ns)
        backlog = target - stepper.t
        skipped = 0.0
        max_lag_s = pacing.max_lag_s
        if backlog > max_lag_s:
            skipped = backlog
            stepper.skip_to(target)
            self._warn_until = time.monotonic() + WARN_HOLD_S
            self.get_logger().warning(
                'model %.0f ms behind the clock (max_lag_s %g): jumped ahead, state held'
                % (1e3 * backlog, max_lag_s), throttle_duration_sec=WARN_THROTTLE_S)
        events = self.inputs.pop_all()
        if self.fault is None:
            try:
                budget = int(math.ceil(max_lag_s / ts)) + 1
                # a change never acts on a sample already published: one that arrived
                # within the sample the last tick published applies from the next one
                earliest = self._published_t + ts
                for t_event, kind, value in events:
                    budget -= stepper.step_until(max(t_event, earliest) - ts,
                                                 max_samples=max(budget, 0))
                    self._apply(kind, value)
                stepper.step_until(target - ts, max_samples=max(budget, 0))
            except IntegrationError as exc:
                self._enter_fault(exc)
        if self.fault is not None:
            for _, kind, value in events:
                self._apply(kind, value)
            stepper.skip_to(target)
        t_model = stepper.t
        reached = t_model > target - ts - 1e-9
        # the lag: how far the model's time trails the clock once the tick has stepped
        now_ns = clock_ns
        if not self._tick_on_sim_time:
            now_ns += self._steady_now_ns() - steady_ns
        lag = model_clock.model_time(now_ns) - t_model
        self.stats.record(lateness_s=lateness_s, period_s=pacing.period_s, reached=reached,
                          lag_s=max(lag, 0.0), backlog_s=max(backlog, 0.0), skipped_s=skipped)
        out = stepper.outputs()
        if self.heat is not None:
            self._pack_tick(out)  # the temperatures (node/battery.py)
        self.outputs = out  # the latest outputs, for readers in other threads (tests)
        self._published_t = out['t']
        if self.fault is None:  # the state of a failed integration is no crimp
            self._note_crimp(out)
        state = realtime.tool_state(out, self.fault is not None)
        if self.fault is None:
            self._publish_streams(out)
            self._publish_temperatures(out)
            if self.recorder is not None:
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
