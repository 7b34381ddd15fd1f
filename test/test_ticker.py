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

"""The node's tick thread (node/ticker.py) on clocks of the test's own: no ROS, no timing."""

import gc
import os
import sys
import threading

from crimp_twin.node import ticker
from crimp_twin.node.ticker import SYSTEM_CLOCKS, TickThread
from crimp_twin.twin import realtime
from helpers import wait_for
import pytest

MS = 1_000_000


class JumpClocks:
    """A steady clock that jumps to each deadline at once (the thread never sleeps)."""

    def __init__(self):
        self.ns = 10**12

    def steady_ns(self):
        return self.ns

    def wait(self, stop, timeout_s):
        if stop.acquire(blocking=False):
            return True
        self.ns += max(int(round(timeout_s * 1e9)), 0)
        return False


def run(ticks, tick_ns=(), raises=(), on_error=lambda exc: True, period_ms=1):
    """Tick ``ticks`` times; tick k takes tick_ns[k] ns and raises if k in ``raises``."""
    clocks = JumpClocks()
    seen = []
    lock = threading.Lock()

    def tick(lateness_s):
        assert lock.locked()  # the tick runs under the lock it was given
        k = len(seen)
        seen.append((clocks.ns, lateness_s))
        clocks.ns += tick_ns[k] if k < len(tick_ns) else 0
        if k + 1 >= ticks:
            ticker.stop()
        if k in raises:
            raise RuntimeError('tick %d' % k)

    ticker = TickThread(tick, period_ms * 1e-3, lock=lock, on_error=on_error, clocks=clocks)
    start = clocks.ns
    ticker.start()
    assert ticker.stop(timeout_s=30.0) or not ticker.alive
    return start, seen


def test_ticks_on_absolute_deadlines_and_skips_missed_periods_as_rcl():
    # tick 2 takes 3.5 periods: the next tick is 0.5 period late, it has missed 2 periods
    start, seen = run(6, tick_ns=(0, 0.2 * MS, 3.5 * MS, 0, 0, 0))
    woke = [(ns - start) / MS for ns, _ in seen]
    assert woke == [1, 2, 3, 6.5, 7, 8]
    late = [lateness * 1e3 for _, lateness in seen]
    assert late == pytest.approx([0, 0, 0, 2.5, 0, 0])
    # what the node's statistics make of it: a late tick, two missed periods
    stats = realtime.TickStats()
    for _, lateness in seen:
        stats.record(lateness_s=lateness, period_s=1e-3, reached=True, lag_s=0.0,
                     backlog_s=0.0)
    assert (stats.total.ticks, stats.total.late, stats.total.missed) == (6, 1, 2)


def test_a_tick_that_raises_goes_to_on_error_and_the_ticking_goes_on():
    errors = []
    _, seen = run(5, raises=(1, 2), on_error=lambda exc: errors.append(str(exc)) or True)
    assert len(seen) == 5
    assert errors == ['tick 1', 'tick 2']


def test_on_error_false_ends_the_thread():
    _, seen = run(10, raises=(3,), on_error=lambda exc: False)
    assert len(seen) == 4


def test_a_new_period_applies_from_the_next_tick():
    clocks = JumpClocks()
    seen = []

    def tick(lateness_s):
        seen.append(clocks.ns)
        if len(seen) == 2:
            ticker.set_period(0.010)
        if len(seen) == 4:
            ticker.stop()

    ticker = TickThread(tick, 0.001, lock=threading.Lock(), on_error=None, clocks=clocks)
    ticker.start()
    assert ticker.stop(timeout_s=30.0)
    assert [(b - a) / MS for a, b in zip(seen, seen[1:])] == [1, 10, 10]
    assert ticker.period_ns == 10 * MS
    with pytest.raises(ValueError, match='period must be > 0'):
        ticker.set_period(0.0)


def test_stop_wakes_a_thread_waiting_for_a_distant_deadline():
    ticker = TickThread(lambda lateness_s: None, 3600.0, lock=threading.Lock(),
                        on_error=None, clocks=SYSTEM_CLOCKS)
    ticker.start()
    assert ticker.alive
    assert ticker.stop(timeout_s=30.0)  # woken: an hour's wait would time out
    assert not ticker.alive
    assert ticker.stop()  # stopping twice is harmless


def test_the_process_settings_are_held_while_any_node_ticks_and_given_back_by_the_last():
    # (a full collection of the loaded heap took 30 ms: thirty 1 kHz periods)
    gc.unfreeze()
    settings = ticker.ProcessSettings()
    before = sys.getswitchinterval()
    try:
        settings.hold(0.001)  # a first node activates at 1 kHz
        assert gc.get_freeze_count() > 0
        assert sys.getswitchinterval() == pytest.approx(ticker.SWITCH_SHARE * 0.001)
        settings.hold(0.01)  # a second one, at 100 Hz: the interval stays the lower one
        assert sys.getswitchinterval() == pytest.approx(ticker.SWITCH_SHARE * 0.001)
        settings.release()  # the first deactivates: the second still ticks
        assert gc.get_freeze_count() > 0 and sys.getswitchinterval() < before
        settings.release()  # the last: all given back
        assert gc.get_freeze_count() == 0 and sys.getswitchinterval() == before
        settings.release()  # one call too many gives back nothing it did not take
        assert gc.get_freeze_count() == 0 and sys.getswitchinterval() == before
    finally:
        gc.unfreeze()
        sys.setswitchinterval(before)


@pytest.mark.parametrize('value, says', [('0', 'normal priority (CRIMP_TWIN_TICK_PRIORITY=0)'),
                                         ('x', "normal priority (CRIMP_TWIN_TICK_PRIORITY='x'")])
def test_the_real_time_request_can_be_turned_off_and_refuses_a_bad_value(value, says):
    got = []
    th = threading.Thread(target=lambda: got.append(ticker.request_realtime(
        {'CRIMP_TWIN_TICK_PRIORITY': value})))
    th.start()
    th.join()
    assert got[0].startswith(says)


def test_the_tick_thread_runs_under_sched_fifo_where_allowed_and_says_which():
    """The thread's policy is what ``priority`` says: SCHED_FIFO, or normal and why."""
    seen = []

    def tick(_late):
        if not seen:
            seen.append(os.sched_getscheduler(0) if hasattr(os, 'sched_getscheduler')
                        else None)

    th = TickThread(tick, 0.001, lock=threading.Lock(), on_error=lambda exc: False)
    th.start()
    try:
        assert th.priority is not None
        wait_for(lambda: seen, 'the first tick', 5.0)
    finally:
        assert th.stop()
    assert seen
    if th.priority.startswith('SCHED_FIFO'):
        assert seen[0] == os.SCHED_FIFO
    else:
        assert th.priority.startswith('normal priority (') and seen[0] != getattr(
            os, 'SCHED_FIFO', -1)
