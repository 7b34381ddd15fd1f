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
Real-time pacing of the model, free of ROS: clock mapping, input queue, tick statistics.

The node's timer only calls into these helpers and the stepper; everything here works
on plain numbers (clock times as integer nanoseconds, model times as float seconds), so
it is tested without rclpy.  (Moved here from ``node/``: the ``Twin`` steps by it.)
"""

import dataclasses
import math

from ..streams import ToolState

# the tool states (one enum, streams.ToolState) under their names of before
IDLE, ADVANCING, CUTOFF = ToolState.IDLE, ToolState.ADVANCING, ToolState.CUTOFF
RETRACTING, FAULT, UNDERVOLTAGE = ToolState.RETRACTING, ToolState.FAULT, ToolState.UNDERVOLTAGE
LOADING, INACTIVE = ToolState.LOADING, ToolState.INACTIVE
STATES = (IDLE, ADVANCING, CUTOFF, RETRACTING, FAULT, UNDERVOLTAGE)
NODE_STATES = (LOADING, INACTIVE)  # the node's own, while no model steps; never in a bag

TRIGGER = 'trigger'
RETRACT = 'retract'
VOLTAGE = 'voltage_v'
INPUTS = (TRIGGER, RETRACT, VOLTAGE)


def tool_state(outputs, fault=False):
    """
    Classify the tool from the stepper outputs.

    FAULT after an integration failure (until a reset); RETRACTING while the release
    trigger is held (it wins over the advance trigger: the return valve is open and the
    motor off); CUTOFF while the advance trigger is held and the cutoff has latched;
    UNDERVOLTAGE while it is held and the pack's under-voltage cutoff has latched (a pack
    in the loop only); ADVANCING while the advance trigger is held before either; IDLE
    otherwise.
    """
    if fault:
        return FAULT
    if outputs['retract']:
        return RETRACTING
    if outputs['trigger']:
        if outputs['latched']:
            return CUTOFF
        return UNDERVOLTAGE if outputs.get('uv_latched') else ADVANCING
    return IDLE


STAMP_MAX_NS = 2**63 - 1  # builtin_interfaces/Time as int64 nanoseconds


class ModelClock:
    """
    Map a clock (integer nanoseconds) to model time: t = t0 + rtf * (ns - ns0) * 1e-9.

    The model starts near t = 0 rather than at the epoch: the integrator's steps are
    microseconds, which a float holding 1.7e9 s could not resolve.
    """

    def __init__(self, clock_ns, model_s=0.0, rtf=1.0):
        self.restart(clock_ns, model_s, rtf)

    def restart(self, clock_ns, model_s, rtf=None):
        """Anchor the model time ``model_s`` at ``clock_ns`` (optionally a new factor)."""
        self.anchor_ns = int(clock_ns)
        self.anchor_s = float(model_s)
        if rtf is not None:
            self.rtf = float(rtf)

    def rebase(self, clock_ns, rtf):
        """Change the factor from ``clock_ns`` on, without a jump in model time."""
        self.restart(clock_ns, self.model_time(clock_ns), rtf)

    def model_time(self, clock_ns):
        """Model time [s] at clock time ``clock_ns``."""
        return self.anchor_s + self.rtf * (int(clock_ns) - self.anchor_ns) * 1e-9

    def clock_ns(self, model_s):
        """
        Clock time [ns] of model time ``model_s`` (for message stamps).

        Saturated to what a ROS stamp carries (0 to 2^63 - 1 ns): settings.RTF_MIN keeps
        the node's stamps far inside, this keeps the arithmetic total for any factor.
        """
        offset = (float(model_s) - self.anchor_s) / self.rtf * 1e9
        if math.isnan(offset):
            return self.anchor_ns
        if self.anchor_ns + offset >= STAMP_MAX_NS:
            return STAMP_MAX_NS
        if self.anchor_ns + offset <= 0:
            return 0
        return self.anchor_ns + int(round(offset))


class InputQueue:
    """
    Time-stamped input changes between two ticks, coalesced per electronics sample.

    A subscription callback only calls ``put``; the next tick replays the changes at
    their model times (to the sample), so a press lands on the sample it arrived in, not
    on the next tick.  Repeats of the current value are dropped and changes of one input
    within one sample replace each other, so a flood of messages costs memory bounded by
    the samples between two ticks (and at most ``limit`` entries in any case).
    """

    def __init__(self, sample_period_s, *, trigger=False, retract=False, voltage_v=0.0,
                 limit=1024):
        self.sample_period_s = float(sample_period_s)
        self.latest = {TRIGGER: bool(trigger), RETRACT: bool(retract),
                       VOLTAGE: float(voltage_v)}
        self.limit = int(limit)
        self.dropped = 0
        self._events = []

    def put(self, kind, value, model_s):
        """Queue input ``kind`` taking ``value`` at model time ``model_s``; True if kept."""
        if kind not in self.latest:
            raise KeyError(kind)
        value = float(value) if kind == VOLTAGE else bool(value)
        k = math.floor(model_s / self.sample_period_s + 1e-9)
        if self._events and self._events[-1][1] == kind and self._events[-1][3] == k:
            self._events[-1] = (model_s, kind, value, k)
        elif value == self.latest[kind]:
            return False
        else:
            self._events.append((model_s, kind, value, k))
            if len(self._events) > self.limit:
                del self._events[0]
                self.dropped += 1
        self.latest[kind] = value
        return True

    def pop_all(self):
        """Return the queued changes as [(model_s, kind, value), ...] in time order."""
        events = [(t, kind, value) for t, kind, value, _ in self._events]
        self._events = []
        return events

    def __len__(self):
        return len(self._events)


@dataclasses.dataclass
class CrimpRecord:
    """The figures of one crimp as the model latched them (model seconds, joules)."""

    trigger_time_s: float
    cutoff_time_s: float
    crimp_time_s: float
    energy_j: float


class TickCounters:
    """Accumulated figures of a run of ticks (seconds of model time, counts)."""

    def __init__(self):
        self.ticks = 0
        self.missed = 0
        self.late = 0
        self.skips = 0
        self.skipped_s = 0.0
        self.lag_sum_s = 0.0
        self.lag_max_s = 0.0
        self.backlog_max_s = 0.0
        self.lateness_max_s = 0.0

    @property
    def late_percent(self):
        return 100.0 * self.late / self.ticks if self.ticks else 0.0

    @property
    def lag_mean_s(self):
        return self.lag_sum_s / self.ticks if self.ticks else 0.0

    def add(self, late, lateness_s, lag_s, backlog_s, skipped_s, missed=0):
        self.ticks += 1
        self.missed += missed
        self.late += late
        self.lag_sum_s += lag_s
        self.lag_max_s = max(self.lag_max_s, lag_s)
        self.backlog_max_s = max(self.backlog_max_s, backlog_s)
        self.lateness_max_s = max(self.lateness_max_s, lateness_s)
        if skipped_s > 0.0:
            self.skips += 1
            self.skipped_s += skipped_s


class TickStats:
    """
    Counters of the real-time loop, in total and per diagnostics window.

    A tick is *late* when its callback started more than one timer period after the
    time the timer was due (``lateness_s > period_s``), or when the model could not
    reach the tick's target time within the tick (``reached`` false, or a jump ahead).
    A timer that falls behind skips the periods it missed and runs once (rcl's rule);
    ``missed_periods`` counts those skipped periods, which never become ticks.
    ``lag_s`` is how far the model state trails the clock-derived model time when the
    tick publishes; ``backlog_s`` how far it trailed when the tick began.
    """

    def __init__(self):
        self.total = TickCounters()
        self.window = TickCounters()
        self.clock_jumps = 0
        self.last_clock_jump_s = 0.0

    def record_jump(self, jump_s):
        """Count a clock jump of ``jump_s`` seconds (forward > 0)."""
        self.clock_jumps += 1
        self.last_clock_jump_s = float(jump_s)

    def record(self, *, lateness_s, period_s, reached, lag_s, backlog_s, skipped_s=0.0):
        """Count one tick; return True if it was late."""
        late = lateness_s > period_s or not reached or skipped_s > 0.0
        missed = missed_periods(lateness_s, period_s)
        self.total.add(late, lateness_s, lag_s, backlog_s, skipped_s, missed)
        self.window.add(late, lateness_s, lag_s, backlog_s, skipped_s, missed)
        return late

    def roll_window(self):
        """Return the counters since the previous call and start a new window."""
        window, self.window = self.window, TickCounters()
        return window


# Between two ticks the clock may run ahead of the process's steady clock by a timer's
# lateness at most; beyond this much it jumped (a /clock source skipping ahead, a wall
# clock set forward), which is reported as a jump, never as missed timer periods.
CLOCK_JUMP_S = 10.0


def clock_jump_s(clock_delta_ns, steady_delta_ns):
    """
    Return how far the clock jumped between two ticks [s] (< 0: back), else 0.0.

    ``clock_delta_ns`` is the node clock's advance since the previous tick, and
    ``steady_delta_ns`` the steady clock's over the same ticks.  Any step back is a jump;
    forward, the advance beyond the steady clock's by more than CLOCK_JUMP_S.
    """
    if clock_delta_ns < 0:
        return clock_delta_ns * 1e-9
    excess_s = (clock_delta_ns - max(steady_delta_ns, 0)) * 1e-9
    return excess_s if excess_s > CLOCK_JUMP_S else 0.0


def missed_periods(lateness_s, period_s):
    """Timer periods that passed without a tick, for a tick ``lateness_s`` after it was due."""
    return int(math.floor(lateness_s / period_s + 1e-9)) if lateness_s > 0.0 else 0


class SequenceGaps:
    """
    Messages lost between publishers and a subscription, from their sequence numbers.

    Each publisher numbers its messages 1, 2, 3, ... (rmw ``publication_sequence_number``);
    a jump from n to n + k means k - 1 messages never reached the callback (a full
    subscription queue under a flood, or a lossy network).  ``see`` returns how many were
    lost before this one.  A number that does not rise starts that publisher afresh; at
    most ``sources`` publishers are remembered (the oldest is forgotten).
    """

    def __init__(self, sources=64):
        self.sources = int(sources)
        self.lost = 0
        self._last = {}

    def see(self, source, sequence):
        """Note message ``sequence`` of publisher ``source``; return the messages lost."""
        last = self._last.pop(source, None)
        self._last[source] = sequence
        if len(self._last) > self.sources:
            del self._last[next(iter(self._last))]
        if last is None or sequence <= last:
            return 0
        lost = sequence - last - 1
        self.lost += lost
        return lost


class LogThrottle:
    """
    At most ``burst`` log lines per ``period_s`` for one kind of event; say what was held.

    ``allow(now_s)`` returns None when the line is to be suppressed, else the number of
    lines suppressed since the last one allowed (to be appended to it).
    """

    def __init__(self, period_s=5.0, burst=5):
        self.period_s = float(period_s)
        self.burst = int(burst)
        self.suppressed = 0
        self._window_start = -math.inf
        self._in_window = 0

    def allow(self, now_s):
        if now_s - self._window_start >= self.period_s:
            self._window_start = now_s
            self._in_window = 0
        if self._in_window >= self.burst:
            self.suppressed += 1
            return None
        self._in_window += 1
        held, self.suppressed = self.suppressed, 0
        return held
