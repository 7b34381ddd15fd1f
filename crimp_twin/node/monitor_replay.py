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
Feed recorded crimps to a live monitor over DDS: stepped by ``/clock``, or in real time.

The monitor's own inputs only (trigger, battery voltage, cylinder pressure, ram, motor
current), in the node's types and units, from ``bag.reader`` Recordings.
"""

import time

from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Bool, Float64

from .monitor_node import INPUT_QOS

STAMPED = ('cylinder_pressure', 'ram')
KEYS = ('trigger', 'battery_voltage', 'cylinder_pressure', 'ram', 'motor_current')


def _time(ns):
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def events(recordings, shift_ns=0):
    """All inputs of the recordings as (t_ns, key, value), in time order (stable)."""
    out = []
    for rec in recordings:
        for key in KEYS:
            s = rec.series.get(key)
            if s is None:
                continue
            col = s.columns['position' if key == 'ram' else 'value']
            out += [(int(t) + shift_ns, key, float(v)) for t, v in zip(s.t_ns, col)]
    out.sort(key=lambda e: e[0])
    return out


def message(key, t_ns, value):
    if key == 'trigger':
        return Bool(data=value > 0.5)
    if key in ('battery_voltage', 'motor_current'):
        return Float64(data=value)
    if key == 'cylinder_pressure':
        msg = FluidPressure(fluid_pressure=value)
    else:
        msg = JointState(name=['ram'], position=[value])
    msg.header.stamp = _time(t_ns)
    return msg


class Replayer:
    """Publishers of the monitor's inputs (and /clock) on a node of the caller's."""

    def __init__(self, node):
        types = {'trigger': Bool, 'battery_voltage': Float64, 'motor_current': Float64,
                 'cylinder_pressure': FluidPressure, 'ram': JointState}
        self.node = node
        self.pubs = {k: node.create_publisher(types[k], k, INPUT_QOS) for k in KEYS}
        self.clock = node.create_publisher(Clock, '/clock', 10)

    def matched(self):
        return all(p.get_subscription_count() > 0 for p in self.pubs.values())

    def publish(self, key, t_ns, value):
        self.pubs[key].publish(message(key, t_ns, value))

    def publish_clock(self, t_ns):
        self.clock.publish(Clock(clock=_time(t_ns)))


def _wait(cond, timeout_s, what):
    end = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > end:
            raise TimeoutError('timed out waiting for %s' % what)
        time.sleep(0.0002)


def replay_stepped(recordings, monitor_node, driver, *, timeout_s=10.0):
    """
    Replay into an in-process MonitorNode under use_sim_time, exactly.

    Before each unstamped message (whose time is the node clock at receipt) the clock is
    stepped to its recorded time and the node seen to follow; every message is seen
    received before the clock moves again, so the node's buffers hold the recording's
    samples at the recording's times whatever the machine's load.  Returns when the node
    has judged a crimp per press.
    """
    rp = Replayer(driver)
    _wait(lambda: rp.matched() and rp.clock.get_subscription_count() > 0, timeout_s,
          'the monitor to subscribe')
    sent = monitor_node.received
    start = len(monitor_node.records)
    presses = 0
    last_trigger = False
    for t_ns, key, value in events(recordings):
        if key not in STAMPED and monitor_node.get_clock().now().nanoseconds != t_ns:
            _wait(lambda: monitor_node.received >= sent, timeout_s, 'the inputs')
            rp.publish_clock(t_ns)
            _wait(lambda: monitor_node.get_clock().now().nanoseconds == t_ns, timeout_s,
                  'the clock at %d ns' % t_ns)
        rp.publish(key, t_ns, value)
        sent += 1
        if key == 'trigger':
            presses += value > 0.5 and not last_trigger
            last_trigger = value > 0.5
    _wait(lambda: monitor_node.received >= sent, timeout_s, 'the inputs')
    _wait(lambda: len(monitor_node.records) - start >= presses, timeout_s + 30.0,
          'the verdicts')
    return monitor_node.records[start:]


def replay_realtime(recordings, driver, *, gap_s=None, speed=1.0):
    """
    Publish the recordings at their own pace, stamped when sent (no /clock).

    A tool stamps a sample when it measures it and sends it then; a replayer that falls
    behind its schedule on a loaded machine must do the same, or its stamped and
    unstamped samples would drift apart.

    ``gap_s``: replace the time between recordings by this (a crimp every gap_s).  Returns
    {press index: wall time of its cutoff's pressure sample} for latency measurements.
    """
    rp = Replayer(driver)
    _wait(rp.matched, 10.0, 'the monitor to subscribe')
    t_wall0 = time.time()
    out = []
    cursor = 0.0
    for rec in recordings:
        evs = events([rec])
        if not evs:
            continue
        first = evs[0][0]
        for t_ns, key, value in evs:
            at = cursor + (t_ns - first) * 1e-9 / speed
            delay = t_wall0 + at - time.time()
            if delay > 0:
                time.sleep(delay)
            rp.publish(key, time.time_ns(), value)
        span = (evs[-1][0] - first) * 1e-9 / speed
        out.append(t_wall0 + cursor + span)
        cursor += max(span, gap_s or span) if gap_s else span + 0.5
    return out
