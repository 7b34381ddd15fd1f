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

A mixin of ``SimNode``.
"""

import time

from . import convert
from ..twin import realtime

DIAGNOSTICS_PERIOD_S = 1.0
# Late ticks in one diagnostics window above this share make the status WARN [%].
LATE_WARN_PERCENT = 1.0


class DiagnosticsMixin:
    """Report the node's state, pacing, inputs and crimps on ``/diagnostics``."""

    def diagnostic_values(self):
        """Return the diagnostics key-value pairs as a dict (also for tests and benches)."""
        total = self.stats.total
        last = self.crimps[-1] if self.crimps else None
        values = {
            'state': self.state,
            'model_time_s': float(self.stepper.t),
            'real_time_factor': self._effective_rtf(),
            'use_sim_time': self._sim_time(),
            'publish_rate_hz': self.pacing.publish_rate_hz,
            'missed_periods': total.missed,
            'voltage_v': self.inputs.latest[realtime.VOLTAGE],
            'cutoff_pressure_bar': self.stepper.cutoff_pressure_pa / 1e5,
            'ticks': total.ticks,
            'late_ticks': total.late,
            'late_tick_percent': total.late_percent,
            'lag_mean_ms': 1e3 * total.lag_mean_s,
            'lag_max_ms': 1e3 * total.lag_max_s,
            'backlog_max_ms': 1e3 * total.backlog_max_s,
            'jump_aheads': total.skips,
            'jumped_s': total.skipped_s,
            'clock_jumps': self.stats.clock_jumps,
            'last_clock_jump_s': self.stats.last_clock_jump_s,
            'clock_refused': self.clock_guard.refused,
            'inputs_received': self.inputs_received,
            'inputs_lost': sum(g.lost for g in self.input_gaps.values()),
            'inputs_lost_by_topic': ' '.join('%s=%d' % (k, g.lost)
                                             for k, g in self.input_gaps.items()),
            'input_queue_overflows': self.inputs.dropped,
            'rejected_inputs': self.rejected_inputs,
            'last_rejection': self.last_rejection,
            'crimps': len(self.crimps),
            'last_crimp_time_s': last.crimp_time_s if last else None,
            'last_crimp_energy_j': last.energy_j if last else None,
            'last_press_stamp_ns': self._press_stamp_ns,
            'fault': self.fault or '',
            'tick_errors': self.tick_errors,
            'tick_thread': self._ticker is not None,
            'duplicate_node_name': self.duplicate_name,
            'crimp_goal': self._goal.phase if self.goal_running() else '',
            'faults_enabled': self.faults_enabled,
            'injected_faults': ' '.join(self.injected_faults()),
        }
        if hasattr(self, 'pack_diagnostic_values'):
            values.update(self.pack_diagnostic_values())  # with a pack (node/battery.py)
        return values

    def _check_duplicate_name(self):
        """
        Look in the ROS graph for another node of this name and namespace; return the answer.

        Every diagnostics period for the node's whole life (a twin started later is found
        then, however late), and at each goal (node/action.py refuses goals while the name
        is shared: both twins would execute one goal).  One log line when it starts being
        shared and one when it stops.
        """
        me = (self.get_name(), self.get_namespace())
        shared = sum(1 for found in self.get_node_names_and_namespaces() if found == me) > 1
        if shared != self.duplicate_name:
            self.duplicate_name = shared
            if shared:
                self.get_logger().warning(
                    'another node is named %s on this ROS graph: both take the same inputs '
                    'and publish the same streams, and ~/crimp goals are refused while it is '
                    'there; give each its own namespace (-r __ns:=/tool2)'
                    % self.get_fully_qualified_name())
            else:
                self.get_logger().info('the other node named %s is gone: ~/crimp goals are '
                                       'accepted again' % self.get_fully_qualified_name())
        return shared

    def _on_diagnostics(self):
        self._check_duplicate_name()
        # the figures under the model lock, the message built and sent without it (a
        # tick waiting for the lock that long would be late)
        with self._model_lock:
            recorder = self.recorder
            if recorder is not None:  # also while no message is written (FAULT, ...)
                self._record_call(recorder.flush)
            window = self.stats.roll_window()
            steady_ns = self._steady_now_ns()
            values = self.diagnostic_values()
        elapsed_s = max((steady_ns - self._diag_steady_ns) * 1e-9, 1e-9)
        self._diag_steady_ns = steady_ns
        # what the timer achieved, per second of steady time, next to its set point
        values['achieved_rate_hz'] = window.ticks / elapsed_s
        values['window_missed_periods'] = window.missed
        values['window_late_tick_percent'] = window.late_percent
        values['window_lag_max_ms'] = 1e3 * window.lag_max_s
        missed_share = 100.0 * window.missed / max(window.ticks + window.missed, 1)
        clock_ns = self.get_clock().now().nanoseconds
        if values['fault']:
            level, message = convert.ERROR, 'FAULT: %s' % values['fault']
        elif self._sim_time() and (clock_ns <= 0 or window.ticks == 0):
            level, message = convert.WARN, (
                'use_sim_time: no /clock received, the model waits' if clock_ns <= 0 else
                'use_sim_time: /clock stands at %.3f s, the model waits' % (clock_ns * 1e-9))
        elif self.duplicate_name:
            level, message = convert.WARN, ('another node is named %s: give each its own '
                                            'namespace' % self.get_fully_qualified_name())
        elif time.monotonic() < self._warn_until and self.last_rejection:
            level, message = convert.WARN, 'rejected %s' % self.last_rejection
        elif (time.monotonic() < self._warn_until or window.late_percent > LATE_WARN_PERCENT
              or missed_share > LATE_WARN_PERCENT):
            level, message = convert.WARN, (
                '%.1f %% late ticks, %d missed periods (%.0f of %g Hz), %d jumps ahead '
                '(%.3f s), %d inputs lost' % (
                    window.late_percent, window.missed, values['achieved_rate_hz'],
                    self.pacing.publish_rate_hz, window.skips, window.skipped_s,
                    values['inputs_lost']))
        else:
            level, message = convert.OK, 'running, %s' % values['state']
        msg = convert.diagnostics(
            self.get_clock().now().to_msg(), name='%s: real-time model'
            % self.get_fully_qualified_name(), hardware_id=self.tool.name, level=level,
            message=message, values=values)
        self._pub_diag.publish(msg)
        if self.recorder is not None:
            with self._model_lock:
                self._record_message('diagnostics', msg)  # with record_diagnostics
