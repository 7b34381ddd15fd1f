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
The live monitor: ``ros2 run crimp_twin monitor`` follows a tool over DDS, crimp by crimp.

It subscribes to a tool's trigger, battery voltage, cylinder pressure, ram and motor
current, and its winding and oil temperatures where it publishes them (the node's names
and types; ``--map``, ``--joint``, ``--unit`` and ``--map-file``
as for ``validate``, and a BatteryState is accepted for the voltage and the current, as in
a bag), buffers them, and hands each crimp to the same ``monitor.core.Monitor`` as the
offline ``monitor``: a Recording built from the buffers, cut and judged by the same code.
Times are the header stamps of stamped messages; for the others, the time they were sent
(the DDS source timestamp), or under ``use_sim_time`` the node clock (``/clock``) at
their receipt, as a bag's log time.

A crimp is judged once every stream has data up to SETTLE_S after its cutoff (the
pressure at the set point) or RELEASE_GRACE_S after the release of the trigger (or, if
the inputs stop, WALL_GRACE_S of wall clock after the last one), or MAX_CRIMP_S after
the press (node clock) when neither comes.  Per crimp it publishes
``~/verdict`` and ``~/wear`` (diagnostic_msgs/DiagnosticArray, stamped with the crimp's
cutoff or release), ``~/record`` (std_msgs/String, the monitor.json record) and the
parameters' states on ``/diagnostics`` (ERROR while in alarm; also once a second).
With a diagnoser on the Monitor (``ros2 run crimp_twin monitor`` makes one unless
``--no-diagnose``) ``/diagnostics`` carries the diagnosis too, a status ``NAME: diagnosis``:
WARN while it names a part (key ``causes``; each named cause's estimate and 95 % interval;
``diagnosis``, its sentence), OK otherwise; the record's ``alarms`` are the diagnosis's,
and a wear parameter's own alarm (``wear_alarms``) is a WARN that defers to it.
A stamp more than STEP_BACK_S behind its topic's newest one (a bag played in a loop, an
NTP step) is a clock that stepped back: the node says so in a warning, drops its buffers
and the crimp it follows, and goes on with the new timeline (a shorter step back is a
late message, dropped and counted).  While no crimp is followed, each topic keeps only
KEEP_S before its newest sample (and the value in force before that span), so the
buffers stay bounded however long the tool idles.
``~/reset_baseline`` (std_srvs/Trigger) is the service reset: the baseline is read again
from the ``baseline`` parameter (default ``--baseline``; '' is the packaged file) and the
wear state starts cleared against it.  ``--out DIR`` rewrites monitor.csv, .json and
trend.png after each crimp, atomically.
"""

import json
import math
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import BatteryState, FluidPressure, JointState, Temperature
from std_msgs.msg import Bool, Float64, String
from std_srvs.srv import Trigger

from . import clock_guard
from ..bag.mapping import PRESSURE_UNITS, to_si
from ..bag.reader import Recording, Series
from ..bag.topics import BY_KEY
from ..monitor import crimps as cr
from ..monitor import report
from ..monitor.service import service_reset

KEYS = ('trigger', 'battery_voltage', 'cylinder_pressure', 'pressure_sensor', 'ram',
        'motor_current', 'winding_temperature', 'oil_temperature')
TYPES = {'std_msgs/msg/Bool': Bool, 'std_msgs/msg/Float64': Float64,
         'sensor_msgs/msg/FluidPressure': FluidPressure,
         'sensor_msgs/msg/JointState': JointState,
         'sensor_msgs/msg/BatteryState': BatteryState,
         'sensor_msgs/msg/Temperature': Temperature}
ACCEPTED = {k: [BY_KEY[k].msgtype] for k in KEYS}
ACCEPTED['battery_voltage'].append('sensor_msgs/msg/BatteryState')
ACCEPTED['motor_current'].append('sensor_msgs/msg/BatteryState')
SETTLE_S = cr.SETTLE_S
RELEASE_GRACE_S = 0.2
MAX_CRIMP_S = 65.0         # the tool's 60 s time limit and a margin
WALL_GRACE_S = 2.0         # or once no input came for this long (wall clock)
KEEP_S = 2.0               # buffered before a press (and all that is kept while idle)
# A stamp this far behind the newest one of its topic is a clock that stepped back (a bag
# played in a loop, an NTP step), not a late message: the buffers start over [s].  Each
# topic's messages come in the order they were sent; a shorter step back is dropped.
STEP_BACK_S = 1.0
INPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2000,   # 10 s at 200 Hz
                       reliability=ReliabilityPolicy.RELIABLE)
RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
LEVEL = {'ok': DiagnosticStatus.OK, 'cleared': DiagnosticStatus.OK,
         'alarm': DiagnosticStatus.ERROR}


def _stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _time_msg(ns):
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def _text(value):
    if isinstance(value, float):
        return '' if not math.isfinite(value) else '%.6g' % value
    return '' if value is None else str(value)


class MonitorNode(Node):
    """Subscriptions, buffers and publishers around a ``Monitor`` (see the module doc)."""

    def __init__(self, monitor, *, names=None, joints=None, units=None, voltage_v=None,
                 out_dir=None, reload=None, baseline='', node_name='crimp_twin_monitor',
                 **kwargs):
        super().__init__(node_name, **kwargs)
        self.clock_guard = clock_guard.guard(self)  # no /clock message ends the node
        self.monitor = monitor
        self.reload = reload    # baseline file -> Monitor (monitor.service.service_reset)
        if reload is not None:
            self.declare_parameter('baseline', baseline or '')
        self.names = {k: (names or {}).get(k, BY_KEY[k].name.lstrip('/')) for k in KEYS}
        self.joints = dict(joints or {})
        self.units = dict(units or {})
        self.voltage_v = voltage_v
        self.out_dir = out_dir
        self.buffers = {k: ([], []) for k in KEYS}
        self.types = {}
        self.subs = {}
        self.records = []
        self.rejected = 0
        self.received = 0
        self.clock_steps_back = 0
        self.last_rx_wall = time.monotonic()
        self.pressed_ns = None      # the press being followed
        self.due_ns = None          # judge it at this node time ...
        self.event_seen = None     # a cutoff or a release was seen
        self.last_trigger = False
        self.update_wall_s = []
        self.pub_verdict = self.create_publisher(DiagnosticArray, '~/verdict', RECORD_QOS)
        self.pub_wear = self.create_publisher(DiagnosticArray, '~/wear', RECORD_QOS)
        self.pub_record = self.create_publisher(String, '~/record', RECORD_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_service(Trigger, '~/reset_baseline', self._on_reset)
        self._subscribe_known()
        # wall-clock timers: they must run while a /clock stands
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.5, self._subscribe_known, clock=steady)
        self.create_timer(0.05, self._check_due, clock=steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)

    # --- inputs ------------------------------------------------------------------------

    def _subscribe_known(self):
        """Subscribe to each input once its topic's type is known (the graph, else default)."""
        graph = dict(self.get_topic_names_and_types())
        for key in KEYS:
            if key in self.subs:
                continue
            name = self.resolve_topic_name(self.names[key])
            offered = [t for t in graph.get(name, []) if t in ACCEPTED[key]]
            msgtype = offered[0] if offered else (ACCEPTED[key][0] if key != 'pressure_sensor'
                                                  else None)
            if msgtype is None:
                continue
            self.types[key] = msgtype
            self.subs[key] = self.create_subscription(
                TYPES[msgtype], self.names[key],
                lambda msg, info, key=key: self._on_input(key, msg, info), INPUT_QOS)

    def _on_input(self, key, msg, info=None):
        try:
            t_ns, value = self._convert(key, msg, info)
        except (ValueError, IndexError, AttributeError, TypeError):
            self.rejected += 1
            return
        ts, vs = self.buffers[key]
        if ts and t_ns < ts[-1] - int(STEP_BACK_S * 1e9):
            self._start_over(key, ts[-1], t_ns)
        elif ts and t_ns < ts[-1]:
            self.rejected += 1  # a stamp going backwards: the reader refuses it too
            return
        ts.append(t_ns)
        vs.append(value)
        self.received += 1
        self.last_rx_wall = time.monotonic()
        if key == 'trigger':
            self._on_trigger(t_ns, bool(value))
        elif key in ('cylinder_pressure', 'pressure_sensor'):
            self._on_pressure(key, t_ns, value)

    def _start_over(self, key, newest_ns, t_ns):
        """Start over after a clock step back: say so, drop the buffers and the followed crimp."""
        self.clock_steps_back += 1
        self.get_logger().warning(
            'the clock stepped back %.3f s on %s (%.3f s after %.3f s): a new recording or '
            'a clock step; the buffers start over%s' % (
                (newest_ns - t_ns) * 1e-9, self.names[key], t_ns * 1e-9, newest_ns * 1e-9,
                ', the crimp pressed at %.3f s is not judged' % (self.pressed_ns * 1e-9)
                if self.pressed_ns is not None else ''))
        for ts, vs in self.buffers.values():
            del ts[:]
            del vs[:]
        self.pressed_ns = self.due_ns = self.event_seen = None
        self.last_trigger = False

    def _bound_idle(self):
        """While no crimp is followed, keep only KEEP_S before each topic's newest sample."""
        if self.pressed_ns is not None:
            return
        for key, (ts, vs) in self.buffers.items():
            if len(ts) < 2 or ts[-1] - ts[0] <= int(KEEP_S * 1e9):
                continue
            k = int(np.searchsorted(np.asarray(ts, dtype=np.int64),
                                    ts[-1] - int(KEEP_S * 1e9)))
            if key in ('trigger', 'battery_voltage') and k > 0:
                k -= 1  # the value in force at the start of the kept span (sent on change)
            del ts[:k]
            del vs[:k]

    def _unstamped_ns(self, info):
        """
        Return the time of an unstamped message: as a bag's log time, when it was sent.

        Under use_sim_time the node clock at its receipt (the recording's clock, stepped);
        else the DDS source timestamp, the publisher's clock when it sent the message, so
        that a node that falls behind under load does not shift these samples against
        the stamped ones.
        """
        if not self.get_parameter('use_sim_time').value and isinstance(info, dict) and \
                info.get('source_timestamp'):
            return int(info['source_timestamp'])
        return self.get_clock().now().nanoseconds

    def _convert(self, key, msg, info=None):
        if isinstance(msg, BatteryState):
            value = float(msg.voltage) if key == 'battery_voltage' else -float(msg.current)
            return _stamp_ns(msg), value
        if isinstance(msg, FluidPressure):
            return _stamp_ns(msg), float(msg.fluid_pressure)
        if isinstance(msg, Temperature):
            return _stamp_ns(msg), float(msg.temperature)
        if isinstance(msg, JointState):
            joint = self.joints.get(key, 'ram')
            names = list(msg.name)
            j = names.index(joint) if joint in names else (0 if len(names) == 1 else None)
            if j is None:
                raise ValueError('no joint %s' % joint)
            return _stamp_ns(msg), (float(msg.position[j]), float(msg.velocity[j])
                                    if len(msg.velocity) > j else math.nan)
        if isinstance(msg, Bool):
            return self._unstamped_ns(info), 1.0 if msg.data else 0.0
        return self._unstamped_ns(info), float(msg.data)

    def _on_trigger(self, t_ns, on):
        if on and not self.last_trigger and self.pressed_ns is None:
            self.pressed_ns = t_ns
            self.due_ns = t_ns + int(MAX_CRIMP_S * 1e9)   # the time limit, node clock
            self.event_seen = None
        elif not on and self.last_trigger and self.pressed_ns is not None:
            self._due(t_ns + int(RELEASE_GRACE_S * 1e9))
        self.last_trigger = on

    def _on_pressure(self, key, t_ns, value):
        if self.pressed_ns is None or t_ns < self.pressed_ns:
            return
        if key == 'pressure_sensor' and 'cylinder_pressure' in self.types and \
                self.buffers['cylinder_pressure'][0]:
            return  # the cylinder pressure is the one judged when both come
        gauge = self._to_gauge(key, value)
        if gauge >= self.monitor.reference.expectation.cutoff_pa - cr.CUTOFF_MARGIN_PA:
            self._due(t_ns + int(SETTLE_S * 1e9))

    def _to_gauge(self, key, value):
        scale, gauge = PRESSURE_UNITS.get(self.units.get(key, 'pa'), (1.0, False))
        atm = self.monitor.tool.fluid.atmospheric_pressure_pa
        return value * scale - (0.0 if gauge else atm)

    def _due(self, t_ns):
        """Judge once every stream has data up to ``t_ns`` (or the streams stopped)."""
        if self.due_ns is None or t_ns < self.due_ns or self.event_seen is None:
            self.due_ns = t_ns
        self.event_seen = True

    def _caught_up(self):
        """Tell if each stream that has data since the press has reached ``due_ns``."""
        for key in ('cylinder_pressure', 'pressure_sensor', 'ram', 'motor_current',
                    'battery_voltage'):
            ts = self.buffers[key][0]
            if ts and ts[-1] >= self.pressed_ns and ts[-1] < self.due_ns:
                return False
        return True

    def _check_due(self):
        if self.pressed_ns is None:
            self._bound_idle()
            return
        if self.event_seen is None:   # no cutoff nor release yet: the time limit
            if self.get_clock().now().nanoseconds >= self.due_ns:
                self._judge()
            return
        # a node behind its inputs waits for them; a tool that stopped sending is judged
        # on what came
        if self._caught_up() or time.monotonic() - self.last_rx_wall >= WALL_GRACE_S:
            self._judge()

    # --- one crimp -----------------------------------------------------------------------

    def recording(self):
        """Return the buffers as a bag Recording in the node's units (validate's units)."""
        series = {}
        for key, (ts, vs) in self.buffers.items():
            if not ts:
                continue
            t = np.asarray(ts, dtype=np.int64)
            if key == 'ram':
                v = np.asarray(vs, dtype=float).reshape(-1, 2)
                cols = {'position': v[:, 0], 'velocity': v[:, 1],
                        'effort': np.full(t.size, np.nan)}
            else:
                cols = {'value': np.asarray(vs, dtype=float)}
            series[key] = Series(topic=self.resolve_topic_name(self.names[key]),
                                 msgtype=self.types.get(key, ''), t_ns=t, columns=cols)
        rec = Recording(path='live', storage='dds', topics={}, series=series, custom_data={},
                        start_ns=min((int(s.t_ns[0]) for s in series.values()), default=0))
        to_si(rec, self.units, self.monitor.tool.fluid.atmospheric_pressure_pa)
        return rec

    def _judge(self):
        started = time.perf_counter()
        press, self.pressed_ns, self.due_ns, self.event_seen = self.pressed_ns, None, None, None
        try:
            rec = self.recording()
            crimps = [c for c in cr.crimps_of(rec, self.monitor.tool.fluid.atmospheric_pressure_pa,
                                              voltage_v=self.voltage_v)
                      if c.press_ns == press]
        except Exception as exc:  # noqa: B902  (the node never dies of a message)
            self.get_logger().warning('crimp at %.3f s not judged: %s'
                                      % (press * 1e-9, str(exc).splitlines()[0]))
            crimps = []
        self._trim(press)
        if not crimps:
            return
        record = self.monitor.process(crimps[0])
        self.records.append(record)
        if self.out_dir:
            try:
                report.write_outputs(self.out_dir, self.monitor, self.monitor.records)
            except Exception as exc:  # noqa: B902
                self.get_logger().warning('outputs not written: %s' % exc)
        self.update_wall_s.append(time.perf_counter() - started)
        self._publish(record, self.update_wall_s[-1])

    def _trim(self, press_ns):
        """Drop what the judged crimp used; keep KEEP_S for the next press's lead."""
        keep_from = self.get_clock().now().nanoseconds - int(KEEP_S * 1e9)
        for key, (ts, vs) in self.buffers.items():
            k = int(np.searchsorted(np.asarray(ts, dtype=np.int64), max(keep_from, press_ns + 1)))
            if key == 'trigger' and k > 0:
                k -= 1  # the trigger's state before the kept span
            del ts[:k]
            del vs[:k]

    # --- outputs -----------------------------------------------------------------------

    def _hardware_id(self):
        return self.get_namespace().strip('/') or 'tool'

    def _array(self, stamp_ns, statuses):
        msg = DiagnosticArray()
        msg.header.stamp = _time_msg(stamp_ns)
        msg.status = statuses
        return msg

    def _status(self, level, name, message, values):
        return DiagnosticStatus(level=level, name=name, message=message,
                                hardware_id=self._hardware_id(),
                                values=[KeyValue(key=k, value=_text(v))
                                        for k, v in values.items()])

    def _wear_statuses(self, params, record=None):
        out = []
        for p in params:
            message = '%s %.3fx baseline [%.3f, %.3f]' % (p.status, p.multiplier, p.ci95[0],
                                                          p.ci95[1])
            level = LEVEL[p.status]
            if p.status == 'alarm':
                message += ', above %.2fx since crimp %d' % (p.band[1], p.first_credible_crimp)
                if record is not None and record.diagnosis is not None:
                    # the wear filter defers to the diagnosis (core.Monitor.diagnosed_alarms)
                    level = DiagnosticStatus.WARN
                    message += '; the diagnosis: %s' % record.diagnosis.message
            out.append(self._status(level, '%s: wear %s' % (self.get_name(), p.label),
                                    message, {
                'multiplier': p.multiplier, 'ci95_low': p.ci95[0], 'ci95_high': p.ci95[1],
                'value': p.value, 'key': p.key, 'rate_per_crimp': p.rate_per_crimp,
                'crimps_left': p.crimps_left, 'first_credible_crimp': p.first_credible_crimp,
                'band_high': p.band[1], 'status': p.status}))
        return out

    def _diagnosis_status(self, record):
        """
        Return the diagnosis's status (WARN when it names a part, else OK), or None.

        Keys: ``diagnosis`` (its sentence), ``status``, ``causes`` (the parts named, ';'),
        ``alarms``, ``wear_alarms`` (the wear filter's, which defer to it), ``crimp``, and
        per cause named its estimate and 95 % interval (``<key>``, ``<key>_ci95_low``,
        ``<key>_ci95_high``), and the connector's shift when it differs.
        """
        if self.monitor.diagnoser is None:
            return None
        d = None if record is None else record.diagnosis
        if d is None:
            return self._status(DiagnosticStatus.OK, '%s: diagnosis' % self.get_name(),
                                'no crimp yet', {'diagnosis': 'no crimp yet', 'status': 'ok',
                                                 'causes': '', 'crimp': 0})
        values = {'diagnosis': d.message, 'status': d.status, 'causes': ';'.join(d.causes),
                  'alarms': ';'.join(record.alarms), 'wear_alarms': ';'.join(record.wear_alarms),
                  'crimp': record.crimp}
        for e in d.estimates:
            if e.label in d.causes:
                values.update({e.key: e.value, e.key + '_ci95_low': e.ci95[0],
                               e.key + '_ci95_high': e.ci95[1], e.key + '_unit': e.unit})
        if d.connector_differs:
            values.update(connector_mm=d.connector_mm[0], connector_ci95_low=d.connector_mm[1],
                          connector_ci95_high=d.connector_mm[2])
        level = DiagnosticStatus.WARN if record.alarms else DiagnosticStatus.OK
        return self._status(level, '%s: diagnosis' % self.get_name(), d.message, values)

    def _health(self, record, params):
        """Return the statuses of /diagnostics: the wear per parameter, the diagnosis."""
        out = self._wear_statuses(params, record)
        diag = self._diagnosis_status(record)
        return out if diag is None else out + [diag]

    def _publish(self, record, wall_s):
        stamp = record.press_ns + int(1e9 * (record.cutoff_s if math.isfinite(record.cutoff_s)
                                             else (record.release_s
                                                   if math.isfinite(record.release_s) else 0.0)))
        verdict = self._status(
            DiagnosticStatus.OK if record.verdict == 'pass' else DiagnosticStatus.ERROR,
            '%s: crimp verdict' % self.get_name(),
            record.verdict if not record.reason else '%s: %s' % (record.verdict, record.reason),
            dict({'crimp': record.crimp, 'reason': record.reason, 'detail': record.detail,
                  'cutoff_s': record.cutoff_s, 'voltage_v': record.voltage_v,
                  'used': record.used, 'outlier': record.outlier},
                 **dict(record.features)))
        self.pub_verdict.publish(self._array(stamp, [verdict]))
        wear = self._wear_statuses(record.parameters, record)
        self.pub_wear.publish(self._array(stamp, wear))
        self.pub_diag.publish(self._array(stamp, self._health(record, record.parameters)))
        doc = dict(record.as_dict(), node_wall_s=wall_s)   # buffers to outputs written
        self.pub_record.publish(String(data=json.dumps(doc, default=float)))

    def _publish_diagnostics(self):
        last = self.monitor.records[-1] if self.monitor.records else None
        params = last.parameters if last is not None else self.monitor.parameter_states()
        self.pub_diag.publish(self._array(self.get_clock().now().nanoseconds,
                                          self._health(last, params)))

    def _on_reset(self, request, response):
        baseline = self.get_parameter('baseline').value if self.reload is not None else None
        self.monitor, response.success, response.message = service_reset(
            self.monitor, self.reload, baseline)
        self._publish_diagnostics()
        return response
