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
The node's tick thread: the tick paced by the steady clock, off the executor's path.

A wake-up of rclpy's SingleThreadedExecutor rebuilds its wait set in Python (every
subscription, service, timer, guard condition and QoS event handler of the node): about
0.7 ms of CPU for a bare node, more for the twin's, which at 1 kHz is most of a core
(issue 22).  On the system clock the node therefore ticks from a thread of its own: it
sleeps to absolute deadlines on CLOCK_MONOTONIC, takes the node's model lock and calls the
tick, which steps the model and publishes (rcl's publish is thread-safe).  The executor
keeps the subscriptions, services, parameters, diagnostics and the action server, and
wakes only when one of them has work.

The deadlines follow rcl's timer rule: a tick that wakes more than a period late skips the
periods it missed and runs once, so the tick statistics (late ticks, missed periods) mean
what they mean on the executor's timer, with the lateness measured on the steady clock.
No ROS here: the thread is tested with a stepped clock of the test's own.

The thread asks for the real-time policy SCHED_FIFO at a low priority (TICK_PRIORITY),
as control loops do where the system allows it, and ticks at normal priority where it
does not (no CAP_SYS_NICE or RLIMIT_RTPRIO, another OS); ``priority`` says which.  On the
nearly idle 2-core machine of issue 22 the 1 kHz tick was late (begun more than a period
after its deadline) 0.16-0.22 % of the time without it and 0.008 % with it: the late
ticks were the operating system running other processes first.  It sleeps between ticks
and the kernel's real-time throttling bounds it, so it cannot take a whole core.
``CRIMP_TWIN_TICK_PRIORITY`` sets the priority (1-99), 0 turns it off.
"""

import gc
import os
import sys
import threading
import time

TICK_PRIORITY = 10


class SystemClocks:
    """The tick thread's clocks: steady (CLOCK_MONOTONIC) and system (CLOCK_REALTIME) [ns]."""

    steady_ns = staticmethod(time.monotonic_ns)
    # the node clock without use_sim_time: rcl's ROS time is the system clock then
    system_ns = staticmethod(time.time_ns)

    @staticmethod
    def wait(stop, timeout_s):
        """Sleep up to ``timeout_s`` or until ``stop`` (a held lock) is released; True if so."""
        if timeout_s > 0.0:
            return stop.acquire(timeout=timeout_s)
        # behind: the next tick is due now, but the GIL goes to a waiting thread first (the
        # executor's callbacks would otherwise get it only at forced switches)
        time.sleep(0)
        return stop.acquire(blocking=False)


SYSTEM_CLOCKS = SystemClocks()


def request_realtime(environ=os.environ):
    """Put the calling thread under SCHED_FIFO (best effort); return what it got, in words."""
    text = environ.get('CRIMP_TWIN_TICK_PRIORITY', '').strip()
    try:
        priority = int(text) if text else TICK_PRIORITY
    except ValueError:
        return 'normal priority (CRIMP_TWIN_TICK_PRIORITY=%r is not an integer)' % text
    if priority <= 0:
        return 'normal priority (CRIMP_TWIN_TICK_PRIORITY=%d)' % priority
    if not hasattr(os, 'sched_setscheduler'):
        return 'normal priority (no SCHED_FIFO on this system)'
    try:
        priority = min(priority, os.sched_get_priority_max(os.SCHED_FIFO))
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))  # this thread
    except OSError as exc:
        return 'normal priority (SCHED_FIFO refused: %s)' % (exc.strerror or exc)
    return 'SCHED_FIFO priority %d' % priority


# A thread waiting for the GIL gets it after at most this share of a tick period (the
# interpreter's switch interval, 5 ms by default, is five 1 kHz periods); only lowered.
SWITCH_SHARE = 0.25


class ProcessSettings:
    """
    What a ticking node changes for its whole process, given back by the last one.

    ``hold(period_s)`` at each activation: the heap is frozen (``gc.freeze``) and the
    interpreter's switch interval lowered to SWITCH_SHARE of the tick period.  A full
    collection walks every tracked object: with the model, numba and rclpy loaded that is
    about 120,000 objects and 30 ms, thirty 1 kHz periods in which no tick runs, whenever
    the ticks' own garbage triggers one (issue 22); what the node holds while it ticks
    lives as long as it does, so the collector need only walk what is made after.
    ``release()`` at each deactivation or destruction: when no node of the process holds
    them any more, the heap thaws and the switch interval is the one found at the first
    hold.  (The tick thread's SCHED_FIFO priority is that thread's own and ends with it.)
    """

    def __init__(self):
        self._lock = threading.Lock()
        self.count = 0
        self._switch_s = None  # the interval found at the first hold

    def hold(self, period_s):
        with self._lock:
            if self.count == 0:
                self._switch_s = sys.getswitchinterval()
            self.count += 1
            switch_s = SWITCH_SHARE * float(period_s)
            if switch_s < sys.getswitchinterval():
                sys.setswitchinterval(switch_s)
            gc.collect()
            gc.freeze()

    def release(self):
        with self._lock:
            if self.count == 0:
                return  # (one call too many gives back nothing it did not take)
            self.count -= 1
            if self.count == 0:
                gc.unfreeze()
                sys.setswitchinterval(self._switch_s)


PROCESS = ProcessSettings()  # the process's one


class TickThread:
    """
    Call ``tick(lateness_s)`` once per period, holding ``lock``, until ``stop``.

    ``lateness_s`` is how long after its deadline the call began [s, steady clock].
    An exception of ``tick`` goes to ``on_error(exc)``: the thread carries on if it
    returns True, else it ends.  ``clocks`` supplies ``steady_ns()`` and
    ``wait(stop_lock, timeout_s)`` (``SYSTEM_CLOCKS`` unless a test steps its own).
    """

    def __init__(self, tick, period_s, *, lock, on_error, clocks=SYSTEM_CLOCKS,
                 name='crimp_twin-tick'):
        self._tick = tick
        self._lock = lock
        self._on_error = on_error
        self._clocks = clocks
        self.period_ns = self._period_ns(period_s)
        self._new_period_ns = None
        self._stop = threading.Lock()
        self._stop.acquire()  # released by stop()
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        # what the thread got: 'SCHED_FIFO priority N', or why it runs at normal priority
        self.priority = None
        self._scheduled = threading.Event()

    @staticmethod
    def _period_ns(period_s):
        period_ns = int(round(float(period_s) * 1e9))
        if period_ns <= 0:
            raise ValueError('tick period must be > 0 s, got %r' % (period_s,))
        return period_ns

    def start(self):
        """Start ticking: the first tick is one period from now."""
        self._thread.start()
        self._scheduled.wait(1.0)   # ``priority`` is set once the thread has asked

    def set_period(self, period_s):
        """Tick every ``period_s`` from the next tick on (deadlines re-anchored there)."""
        self._new_period_ns = self._period_ns(period_s)

    @property
    def alive(self):
        """Return True while the thread runs."""
        return self._thread.is_alive()

    def stop(self, timeout_s=5.0):
        """Stop after the tick in progress (if any); return True once the thread has ended."""
        if not self._stopped:
            self._stopped = True
            self._stop.release()
        if self._thread is threading.current_thread() or self._thread.ident is None:
            return True
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def _run(self):
        self.priority = request_realtime()
        self._scheduled.set()
        clocks, stop = self._clocks, self._stop
        period = self.period_ns
        deadline = clocks.steady_ns() + period
        while True:
            if clocks.wait(stop, (deadline - clocks.steady_ns()) * 1e-9):
                return
            now = clocks.steady_ns()
            late = now - deadline
            with self._lock:
                if self._stopped:
                    return
                try:
                    self._tick(late * 1e-9)
                except Exception as exc:  # noqa: B902  (a crash must not end the ticking)
                    if not self._on_error(exc):
                        return
            new, self._new_period_ns = self._new_period_ns, None
            if new is not None:
                period = self.period_ns = new
                deadline = now + new
            else:
                # rcl's rule: the periods missed are skipped, the next deadline is the
                # first one after the wake-up
                deadline += period * (max(late, 0) // period + 1)
