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
The node's diagnostics: the key-value pairs and the periodic ``/diagnostics`` status.

``Diagnostics`` owns the diagnostics timer (on the steady clock), the window's start, the
warning hold (a rejected input, a lost message, a jump ahead keep the status WARN for
WARN_HOLD_S) and the duplicate-name watch.
"""

import time

from . import convert
from .interface import WARN_HOLD_S
from ..twin import realtime

DIAGNOSTICS_PERIOD_S = 1.0
# Late ticks in one diagnostics window above this share make the status WARN [%].
LATE_WARN_PERCENT = 1.0


class Diagnostics:
    """Report the node's state, pacing, inputs and crimps on ``/diagnostics``."""

    def __init__(self, node):
        self.node = node
        self.timer = None
        self.duplicate_name = False
        self.configure()

    def configure(self):
        """Start afresh (a new twin)."""
        self.warn_until = 0.0
        self.steady_ns = self.node.tick_clocks.steady_ns()

    def start(self):
        """Report every DIAGNOSTICS_PERIOD_S of steady time (a standing /clock too)."""
        self.steady_ns = self.node.tick_clocks.steady_ns()
        self.timer = self.node.create_timer(DIAGNOSTICS_PERIOD_S, self.on_timer,
                                            clock=self.node.steady_clock)

    def stop(self):
        if self.timer is not None:
            self.node.destroy_timer(self.timer)
            self.timer = None

    def warn(self):
        """Hold the status at WARN for WARN_HOLD_S from now."""
        self.warn_until = time.monotonic() + WARN_HOLD_S

    def values(self):
        """Return the diagnostics key-value pairs as a dict (under the model lock)."""
        node = self.node
        twin, ticking, inputs, params = node.twin, node.ticking, node.input_topics, node.params
        stats = ticking.stats
        total = stats.total
        last = twin.crimps[-1] if twin.crimps else None
        values = {
            'state': node.streams.state,
            'model_time_s': float(twin.t),
            'real_time_factor': params.effective_rtf(),
            'use_sim_time': params.sim_time(),
            'publish_rate_hz': params.pacing.publish_rate_hz,
            'missed_periods': total.missed,
            'voltage_v': twin.inputs.latest[realtime.VOLTAGE],
            'cutoff_pressure_bar': twin.stepper.cutoff_pressure_pa / 1e5,
            'ticks': total.ticks,
            'late_ticks': total.late,
            'late_tick_percent': total.late_percent,
            'lag_mean_ms': 1e3 * total.lag_mean_s,
            'lag_max_ms': 1e3 * total.lag_max_s,
            'backlog_max_ms': 1e3 * total.backlog_max_s,
            'jump_aheads': total.skips,
            'jumped_s': total.skipped_s,
            'clock_jumps': stats.clock_jumps,
            'last_clock_jump_s': stats.last_clock_jump_s,
            'clock_refused': node.clock_guard.refused,
            'inputs_received': inputs.received,
            'inputs_lost': sum(g.lost for g in inputs.gaps.values()),
            'inputs_lost_by_topic': ' '.join('%s=%d' % (k, g.lost)
                                             for k, g in inputs.gaps.items()),
            'input_queue_overflows': twin.inputs.dropped,
            'rejected_inputs': inputs.rejected,
            'last_rejection': inputs.last_rejection,
            'crimps': len(twin.crimps),
            'last_crimp_time_s': last.crimp_time_s if last else None,
            'last_crimp_energy_j': last.energy_j if last else None,
            'last_press_stamp_ns': twin.press_stamp_ns,
            'fault': twin.fault or '',
            'tick_errors': ticking.errors,
            'tick_thread': ticking.thread is not None,
            'duplicate_node_name': self.duplicate_name,
            'crimp_goal': twin.goal.phase if twin.goal is not None else '',
            'faults_enabled': params.faults_enabled,
            'injected_faults': ' '.join(twin.injected_faults()),
        }
        values.update(twin.pack_values())  # with a pack
        return values

    def check_duplicate_name(self):
        """
        Look in the ROS graph for another node of this name and namespace; return the answer.

        Every diagnostics period for the node's whole life (a twin started later is found
        then, however late), and at each goal (node/action.py refuses goals while the name
        is shared: both twins would execute one goal).  One log line when it starts being
        shared and one when it stops.
        """
        node = self.node
        me = (node.get_name(), node.get_namespace())
        shared = sum(1 for found in node.get_node_names_and_namespaces() if found == me) > 1
        if shared != self.duplicate_name:
            self.duplicate_name = shared
            if shared:
                node.get_logger().warning(
                    'another node is named %s on this ROS graph: both take the same inputs '
                    'and publish the same streams, and ~/crimp goals are refused while it is '
                    'there; give each its own namespace (-r __ns:=/tool2)'
                    % node.get_fully_qualified_name())
            else:
                node.get_logger().info('the other node named %s is gone: ~/crimp goals are '
                                       'accepted again' % node.get_fully_qualified_name())
        return shared

    def on_timer(self):
        node = self.node
        self.check_duplicate_name()
        # the figures under the model lock, the message built and sent without it (a
        # tick waiting for the lock that long would be late)
        with node.lock:
            node.recording.flush()  # also while no message is written (FAULT, ...)
            window = node.ticking.stats.roll_window()
            steady_ns = node.tick_clocks.steady_ns()
            values = self.values()
        elapsed_s = max((steady_ns - self.steady_ns) * 1e-9, 1e-9)
        self.steady_ns = steady_ns
        # what the timer achieved, per second of steady time, next to its set point
        values['achieved_rate_hz'] = window.ticks / elapsed_s
        values['window_missed_periods'] = window.missed
        values['window_late_tick_percent'] = window.late_percent
        values['window_lag_max_ms'] = 1e3 * window.lag_max_s
        missed_share = 100.0 * window.missed / max(window.ticks + window.missed, 1)
        clock_ns = node.get_clock().now().nanoseconds
        if values['fault']:
            level, message = convert.ERROR, 'FAULT: %s' % values['fault']
        elif node.params.sim_time() and (clock_ns <= 0 or window.ticks == 0):
            level, message = convert.WARN, (
                'use_sim_time: no /clock received, the model waits' if clock_ns <= 0 else
                'use_sim_time: /clock stands at %.3f s, the model waits' % (clock_ns * 1e-9))
        elif self.duplicate_name:
            level, message = convert.WARN, ('another node is named %s: give each its own '
                                            'namespace' % node.get_fully_qualified_name())
        elif time.monotonic() < self.warn_until and values['last_rejection']:
            level, message = convert.WARN, 'rejected %s' % values['last_rejection']
        elif (time.monotonic() < self.warn_until or window.late_percent > LATE_WARN_PERCENT
              or missed_share > LATE_WARN_PERCENT):
            level, message = convert.WARN, (
                '%.1f %% late ticks, %d missed periods (%.0f of %g Hz), %d jumps ahead '
                '(%.3f s), %d inputs lost' % (
                    window.late_percent, window.missed, values['achieved_rate_hz'],
                    node.params.pacing.publish_rate_hz, window.skips, window.skipped_s,
                    values['inputs_lost']))
        else:
            level, message = convert.OK, 'running, %s' % values['state']
        msg = convert.diagnostics(
            node.get_clock().now().to_msg(), name='%s: real-time model'
            % node.get_fully_qualified_name(), hardware_id=node.params.tool.name,
            level=level, message=message, values=values)
        node.streams.pub_diag.publish(msg)
        node.recording.record_message('diagnostics', msg)  # with record_diagnostics
