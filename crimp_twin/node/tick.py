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
The node's real-time loop: each tick steps the twin to the clock and publishes.

``Ticking`` owns the ticking (the timer or the tick thread), the tick statistics and the
anchoring of the twin's model clock; the pacing arithmetic lives in ``twin.realtime``, the
thread in ``ticker``.  A failed integration (or a crash of the tick) is a FAULT until
``~/reset``.

Two paths call the same tick.  On the system clock a tick thread (``ticker.TickThread``)
paces it by the steady clock, off the executor (a wake-up of rclpy's default executor
costs most of a 1 kHz period, issue 22).  Under ``use_sim_time`` the executor's timer on
the node clock calls it, so a stepped ``/clock`` steps the model deterministically.  The
model is stepped by one thread at a time: the tick, and every executor callback that
touches the twin, hold the node's model lock.
"""

import traceback

from rclpy.timer import TimerInfo

from . import ticker
from .interface import WARN_THROTTLE_S
from ..config import clip
from ..twin import realtime


class Ticking:
    """Step the twin on the tick, publish what it gives; the timer or the tick thread."""

    def __init__(self, node):
        self.node = node
        self.timer = None  # the executor's timer (use_sim_time)
        self.thread = None  # the tick thread (the system clock)
        self.configure()

    def configure(self):
        """Start the figures afresh (a new twin)."""
        self.stats = realtime.TickStats()
        self.errors = 0  # ticks that raised (the tick thread carries on, in FAULT)
        self.anchor_stale = True
        self.on_sim_time = False
        self._last_clock_ns = 0
        self._last_steady_ns = self.node.tick_clocks.steady_ns()

    # -- starting and stopping --------------------------------------------------------

    def start(self):
        """Tick on the executor's timer under use_sim_time, else on a tick thread."""
        node = self.node
        if node.params.sim_time():
            self.timer = node.create_timer(node.params.pacing.period_s, self.on_timer)
        else:
            self.thread = ticker.TickThread(
                self.on_thread_tick, node.params.pacing.period_s, lock=node.lock,
                on_error=self.on_error, clocks=node.tick_clocks,
                name='%s-tick' % node.get_name())
            self.thread.start()

    def stop(self):
        """Stop the timer or the tick thread (after the tick in progress)."""
        if self.timer is not None:
            self.node.destroy_timer(self.timer)
            self.timer = None
        tick_thread, self.thread = self.thread, None
        if tick_thread is not None and not tick_thread.stop():
            self.node.get_logger().error('the tick thread did not stop within 5 s')

    def retime(self):
        """Tick at the new ``publish_rate_hz`` (or on the clock ``use_sim_time`` names)."""
        if self.thread is not None and not self.node.params.sim_time():
            self.thread.set_period(self.node.params.pacing.period_s)
        elif self.timer is not None or self.thread is not None:
            self.stop()
            self.start()

    def clock_now_ns(self):
        """Return the node clock [ns]: the tick thread's system clock, else rclpy's."""
        if self.thread is not None:
            return self.node.tick_clocks.system_ns()
        return self.node.get_clock().now().nanoseconds

    # -- the tick ---------------------------------------------------------------------

    def on_timer(self, info: TimerInfo = None):
        """Tick from the executor's timer (use_sim_time)."""
        clock_ns = self.node.get_clock().now().nanoseconds
        if clock_ns <= 0:
            return  # use_sim_time and no /clock yet
        lateness_s = 0.0
        if info is not None:
            lateness_s = max(0.0, (clock_ns - info.expected_call_time.nanoseconds) * 1e-9)
        with self.node.lock:
            self.tick(clock_ns, lateness_s)

    def on_thread_tick(self, lateness_s):
        """Tick from the tick thread, which holds the model lock."""
        self.tick(self.node.tick_clocks.system_ns(), max(lateness_s, 0.0))

    def on_error(self, exc):
        """Enter FAULT after a tick raised; tick on (True) unless the context went."""
        node = self.node
        if not node.context.ok():
            return False  # the context went (SIGINT): the node is being destroyed
        self.errors += 1
        # (one log per fault: the same error may repeat every tick)
        if node.twin.fail('the tick failed (%s: %s)' % (type(exc).__name__, clip(exc))):
            node.get_logger().error('the tick failed, FAULT until ~/reset:\n%s' % ''.join(
                traceback.format_exception(type(exc), exc, exc.__traceback__)).rstrip())
        try:
            node.streams.publish_state(realtime.FAULT)
        except Exception:  # noqa: B902  (the state is best effort here)
            pass
        return True

    def tick(self, clock_ns, lateness_s):
        node = self.node
        twin, clocks, pacing = node.twin, node.tick_clocks, node.params.pacing
        # one read of the node's clock per tick (issue 22: two were a good part of a
        # tick); the lag below adds the steady time the tick took, under the system clock
        steady_ns = clocks.steady_ns()
        jump_s = 0.0 if self.anchor_stale else realtime.clock_jump_s(
            clock_ns - self._last_clock_ns, steady_ns - self._last_steady_ns)
        self._last_steady_ns = steady_ns
        if jump_s:
            self.stats.record_jump(jump_s)
            node.get_logger().warning(
                'the clock jumped %s by %.6g s between two ticks: the model carries on from '
                'its state (a jump, not missed periods)' % ('back' if jump_s < 0 else
                                                            'forward', abs(jump_s)),
                throttle_duration_sec=WARN_THROTTLE_S)
        if self.anchor_stale or jump_s:
            # first tick, clock source switched or the clock jumped: carry on from here
            twin.clock.restart(clock_ns, twin.t, node.params.effective_rtf())
            self.anchor_stale = False
            # /clock does not move within a callback of this executor: no steady time then
            self.on_sim_time = node.params.sim_time()
            lateness_s = 0.0
        self._last_clock_ns = clock_ns
        node.action.before_tick()  # a cancel the action server took
        tick = twin.advance(clock_ns, pacing.max_lag_s)
        if tick.skipped_s:
            node.diagnostics.warn()
            node.get_logger().warning(
                'model %.0f ms behind the clock (max_lag_s %g): jumped ahead, state held'
                % (1e3 * tick.backlog_s, pacing.max_lag_s),
                throttle_duration_sec=WARN_THROTTLE_S)
        # the lag: how far the model's time trails the clock once the tick has stepped
        now_ns = clock_ns
        if not self.on_sim_time:
            now_ns += clocks.steady_ns() - steady_ns
        lag = twin.clock.model_time(now_ns) - twin.t
        self.stats.record(lateness_s=lateness_s, period_s=pacing.period_s,
                          reached=tick.reached, lag_s=max(lag, 0.0),
                          backlog_s=max(tick.backlog_s, 0.0), skipped_s=tick.skipped_s)
        node.streams.publish_tick(tick)
        node.action.after_tick(tick)  # the ~/crimp goal's feedback and result, if any
