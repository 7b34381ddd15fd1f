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
The monitor: a tool followed crimp after crimp (verdict, wear state, alarms).

``Monitor(tool, connector)`` runs the full model once at the baseline (the expected crimp:
set point, ram window, pressure-against-ram curve, and the level of the features), then
``Monitor.process(crimp)`` judges each crimp, updates the wear state with the crimps that
passed, and returns a ``Record``.  ``Monitor.reset_baseline()`` is the service: the wear
state goes back to the baseline (cleared), its alarms with it.
"""

import dataclasses
import math
import time

import numpy as np

from . import crimps as cr
from .estimator import critical_theta, Known, ReducedFeatures, TrendFilter, WEAR, Z95
from ..config import DEFAULT_PACK, load_pack, load_thermal
from ..model.params import ParamError
from ..model.reduced import reduced_crimp
from ..model.simulate import InputSchedule, simulate
from ..model.states import S, Y
from ..model.thermal import adjusted

LEAD_S = 0.5
CLEARED, OK, ALARM = 'cleared', 'ok', 'alarm'
UNEXPLAINED = 'unexplained fault'   # the alarm of a diagnosis that names no part


@dataclasses.dataclass
class Reference:
    """The baseline twin's crimp: what a healthy crimp looks like."""

    expectation: cr.Expectation
    features: dict
    voltage_v: float
    cutoff_s: float
    wall_time_s: float


def reference_crimp(tool, connector, voltage_v):
    """Run the full model once (press at LEAD_S, held to the cutoff) as a monitored crimp."""
    started = time.perf_counter()
    sched = InputSchedule(np.array([0.0, LEAD_S]), np.array([0.0, 1.0]),
                          np.array([voltage_v, voltage_v]), np.zeros(2))
    res = simulate(tool, connector, sched, LEAD_S + tool.solver.time_limit_s,
                   stop_after_cutoff=cr.SETTLE_S)
    t = res.t - LEAD_S
    p = res.x[:, S.P_CYL]
    crimp = cr.Crimp(press_ns=0, source='twin', trigger=(t, res.trigger > 0.5),
                     pressure=(t, p), ram=(t, res.x[:, S.X_RAM]),
                     current=(t, res.y[:, Y.CURRENT]), constant_voltage_v=voltage_v)
    cut_pa = tool.electronics.cutoff_pressure_pa
    i = cr.first_at_or_above(t, p, cut_pa - cr.CUTOFF_MARGIN_PA, 0.0)
    if i is None:
        raise ValueError('the baseline twin never reaches the %.0f bar cutoff (%s at %g V): '
                         'no healthy crimp to compare with' % (cut_pa / 1e5, connector,
                                                               voltage_v))
    cutoff = float(t[i])
    x_cut = float(np.interp(cutoff, t, res.x[:, S.X_RAM]))
    cx, cp = cr.pressure_curve(t, res.x[:, S.X_RAM], p, cutoff)
    exp = cr.Expectation(cutoff_pa=cut_pa, ram_at_cutoff_m=x_cut, curve_x_m=cx, curve_p_pa=cp)
    feats = cr.features(t, p, crimp.current, cutoff)
    return Reference(expectation=exp, features=feats, voltage_v=voltage_v, cutoff_s=cutoff,
                     wall_time_s=time.perf_counter() - started)


@dataclasses.dataclass
class ParameterState:
    """One wear parameter after a crimp."""

    key: str
    label: str
    multiplier: float
    ci95: tuple
    value: float            # multiplier x baseline, in the parameter's unit
    rate_per_crimp: float   # ln(multiplier) per crimp
    rate_sigma: float
    status: str             # CLEARED, OK or ALARM
    first_credible_crimp: int
    crimps_left: float      # before the cutoff is unreachable, at the present drift
    band: tuple

    def as_dict(self):
        d = dataclasses.asdict(self)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in d.items()}


@dataclasses.dataclass
class Record:
    """Everything the monitor says about one crimp."""

    crimp: int              # 1-based, since the baseline was set
    source: str
    press_ns: int
    verdict: str
    reason: str
    detail: str
    cutoff_s: float
    release_s: float
    peak_pressure_bar: float
    ram_at_cutoff_mm: float
    voltage_v: float
    winding_c: float        # recorded at the press, None if the bag has no such topic
    oil_c: float
    features: dict
    used: bool
    outlier: bool
    restarted: bool
    mahalanobis2: float
    state: str              # the tool's after this crimp: OK or ALARM (CLEARED is before one)
    parameters: list
    alarms: list            # the parts in alarm: the diagnosis's, else the wear filter's
    new_alarms: list        # those that were not in alarm at the crimp before
    update_wall_s: float
    diagnosis: object = None  # diagnosis.Diagnosis after this crimp, with a Diagnoser
    wear_alarms: list = dataclasses.field(default_factory=list)  # the wear filter's own

    def as_dict(self):
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        d['parameters'] = [p.as_dict() for p in self.parameters]
        d['diagnosis'] = None if self.diagnosis is None else self.diagnosis.as_dict()
        return _clean(d)


def _clean(value):
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class Monitor:
    """Follow one tool: see the module docstring."""

    def __init__(self, tool, connector, *, voltage_v=None, params=WEAR, baseline_label='',
                 feature_sigma=None, thermal=None, pack_share_ohm=None, terminal=False,
                 diagnoser=None):
        # motor.resistance_ohm is a lumped fit: the motor's own resistance and a pack's
        # share (pack_share_ohm, Pack.lumped_share_ohm; default the packaged CP2.0's, the
        # pack of the paper's 18 V).  Copper's coefficient acts on the motor's own part.
        # With ``terminal`` the bags' voltage is that pack's terminal voltage (a node on
        # a pack): its sag is the pack's resistance already at work, so the crimp's
        # voltage is taken as the source behind the fit, V + share x I (I the recorded
        # motor current), and the lumped resistance is not applied to a sagged voltage
        # a second time (simulate(terminal_of=...) reads it the same way).
        if pack_share_ohm is None:
            pack_share_ohm = load_pack(DEFAULT_PACK).lumped_share_ohm()
        pack_share_ohm = float(pack_share_ohm)
        if not 0.0 <= pack_share_ohm < tool.motor.resistance_ohm:
            raise ValueError('the pack takes all of motor.resistance_ohm (%g of %g ohm)'
                             % (pack_share_ohm, tool.motor.resistance_ohm))
        self.pack_share_ohm, self.terminal = pack_share_ohm, bool(terminal)
        self.copper_share_ohm = pack_share_ohm   # the part of the fit that is not copper
        self.tool, self.connector = tool, connector
        self._thermal = thermal       # model.thermal.ThermalParams, loaded at need
        self.params = tuple(params)
        self.baseline_label = baseline_label
        v = tool.battery.nominal_voltage_v if voltage_v is None else float(voltage_v)
        self.reference = reference_crimp(tool, connector, v)
        check = reduced_crimp(tool, connector, voltage_v=v)[1]
        if not check.valid:
            # its features are the reduced model's: outside its validity they are wrong
            # by more than the wear they should show (docs/reduced.md)
            raise ValueError("the baseline is outside the reduced model's validity (%s): the "
                             'monitor cannot follow this tool' % check.reason)
        keys = [p.key for p in self.params]
        self.model = ReducedFeatures(tool, connector, keys, cr.PULSE_FROM_PA)
        self.offset = (np.array([self.reference.features[f] for f in ('press_s', 'stroke_hz')])
                       - self.model(np.zeros(len(keys)), v))
        if not np.all(np.isfinite(self.offset[:1])):
            raise ValueError('the reduced model does not reach the cutoff at the baseline')
        self._critical = None
        self.reference_voltage_v = v
        self.baselines = [float(getattr(getattr(tool, k.split('.', 1)[0]), k.split('.', 1)[1]))
                          for k in keys]
        self.filter = TrendFilter(self.params, feature_sigma)
        self.diagnoser = diagnoser    # diagnosis.Diagnoser: which part (issue 32), or None
        self.reset_baseline()

    @property
    def critical(self):
        """Return each parameter's ln multiplier at which the cutoff is unreachable (lazily)."""
        if self._critical is None:
            self._critical = [critical_theta(self.model, i, self.reference_voltage_v)
                              for i in range(len(self.params))]
        return self._critical

    def reset_baseline(self):
        """Reset the wear state to the baseline (the service): cleared, no alarm."""
        self.filter.reset()
        self.count = 0
        self.first_credible = [None] * len(self.params)
        self.records = []
        if getattr(self, 'diagnoser', None) is not None:
            self.diagnoser.reset()

    def h(self, theta, known):
        """Return the features the twin expects of a tool at ln multipliers ``theta``."""
        return self.model(theta, known) + self.offset

    @property
    def thermal(self):
        """Return the thermal laws the recorded temperatures act by (the packaged file)."""
        if self._thermal is None:
            self._thermal = load_thermal()
        return self._thermal

    def known(self, crimp, voltage_v):
        """
        Return (Known, '') for this crimp's model, or (None, why it cannot be had).

        The recorded winding and oil temperatures, where the crimp has them; outside the
        thermal data the crimp is judged but not used for the wear state.
        """
        if crimp.winding_c is None and crimp.oil_c is None:
            return Known(voltage_v), ''
        th = self.thermal
        try:
            if any(t is not None and not math.isfinite(t)
                   for t in (crimp.winding_c, crimp.oil_c)):
                raise ParamError('temperature: not a number')
            # the laws at the baseline: an oil outside its data, a winding whose
            # resistance would not be positive, refused here, not in the filter
            adjusted(self.tool, th, th.motor.calibration_temperature_c
                     if crimp.winding_c is None else crimp.winding_c,
                     th.oil.calibration_temperature_c if crimp.oil_c is None else crimp.oil_c,
                     self.copper_share_ohm)
        except ParamError as exc:
            return None, str(exc)
        return Known(voltage_v, crimp.winding_c, crimp.oil_c, th, self.copper_share_ohm), ''

    def parameter_states(self):
        """Return the state of each tracked parameter now (multiplier, interval, status)."""
        out = []
        for i, p in enumerate(self.params):
            m, lo, hi, rate, rate_sd = self.filter.estimate(i)
            low, high = p.band
            credible = (high is not None and lo > high) or (low is not None and hi < low)
            if credible and self.first_credible[i] is None:
                self.first_credible[i] = self.count
            alarm = self.first_credible[i] is not None
            left = math.inf
            if rate - Z95 * rate_sd > 0.0 and math.isfinite(self.critical[i]):
                left = max(0.0, (self.critical[i] - math.log(m)) / rate)
            out.append(ParameterState(
                key=p.key, label=p.label, multiplier=m, ci95=(lo, hi),
                value=m * self.baselines[i], rate_per_crimp=rate, rate_sigma=rate_sd,
                status=ALARM if alarm else (CLEARED if self.count == 0 else OK),
                first_credible_crimp=self.first_credible[i], crimps_left=left,
                band=tuple(p.band)))
        return out

    def behind_the_pack(self, crimp):
        """
        Return ``crimp`` with a terminal voltage read as the source behind the fit.

        V_source(t) = V_terminal(t) + pack_share_ohm x I(t), I the recorded motor current
        (the drive's own draw left out); None if the crimp has no current to do it with.
        """
        if not self.terminal or crimp.voltage is None:
            return crimp
        if crimp.current is None or not crimp.current[0].size:
            return None
        t, v = crimp.voltage
        current = np.interp(t, crimp.current[0], crimp.current[1])
        return dataclasses.replace(crimp, voltage=(t, v + self.pack_share_ohm * current))

    def process(self, crimp):
        """Judge one crimp, update the wear state; return its Record."""
        started = time.perf_counter()
        raw = crimp    # the diagnosis reads the recorded (terminal) voltage as it is
        source = self.behind_the_pack(crimp)
        crimp = crimp if source is None else source
        j = cr.judge(crimp, self.reference.expectation)
        self.count += 1
        before = [a is not None for a in self.first_credible]
        self.filter.predict()
        upd = None
        known, why = self.known(crimp, j.voltage_v)
        if source is None:
            known, why = None, ('a terminal voltage (--pack) is read with the motor '
                                'current, and this crimp has none')
        diag = None if self.diagnoser is None else self.diagnoser.process(raw, j.voltage_v)
        if known is not None and diag is not None and diag.connector_differs:
            known, why = None, 'the diagnosis reads a different connector'
        detail = j.detail if known is not None else '%s; not used for the wear: %s' % (
            j.detail, why)
        if j.passed and known is not None:
            upd = self.filter.update(j.features, self.h, known)
        params = self.parameter_states()
        wear = [p.label for p in params if p.status == ALARM]
        alarms = wear if diag is None else self.diagnosed_alarms(diag)
        new = ([p.label for p, was in zip(params, before) if p.status == ALARM and not was]
               if diag is None else [a for a in alarms if a not in self.previous_alarms()])
        rec = Record(
            crimp=self.count, source=crimp.source, press_ns=int(crimp.press_ns),
            verdict=j.verdict, reason=j.reason, detail=detail, cutoff_s=j.cutoff_s,
            release_s=j.release_s, peak_pressure_bar=j.peak_pressure_pa / 1e5,
            ram_at_cutoff_mm=j.ram_at_cutoff_m * 1e3, voltage_v=j.voltage_v,
            winding_c=crimp.winding_c, oil_c=crimp.oil_c,
            features=dict(j.features), used=bool(upd and upd.used),
            outlier=bool(upd and upd.outlier), restarted=bool(upd and upd.restarted),
            mahalanobis2=upd.mahalanobis2 if upd else math.nan,
            state=ALARM if alarms else OK, parameters=params, alarms=alarms, new_alarms=new,
            update_wall_s=time.perf_counter() - started,
            diagnosis=diag, wear_alarms=wear)
        self.records.append(rec)
        return rec

    def previous_alarms(self):
        """Return the alarms of the last crimp followed ([] after the baseline)."""
        return list(self.records[-1].alarms) if self.records else []

    def diagnosed_alarms(self, diag):
        """
        Return the alarms with a Diagnoser: the parts its diagnosis names (issue 32).

        The wear filter's lumped leakage and resistance read an air drift as leakage and a
        changed connector as wear: beside a diagnosis its alarms are kept as ``wear_alarms``
        and never contradict the part named.  A fault no single cause explains is an alarm
        naming no part (UNEXPLAINED); a crimp that gives no signature (no cutoff) leaves the
        diagnosis, and its alarms, as they were.
        """
        if diag.status == 'unused':
            return self.previous_alarms()
        if diag.status != 'alarm':
            return []
        return list(diag.causes) or [UNEXPLAINED]

    def summary(self):
        """Return the settings and the baseline, for monitor.json."""
        ref = self.reference
        return _clean({
            'connector': self.connector, 'baseline': self.baseline_label,
            'pack_share_ohm': self.pack_share_ohm, 'terminal_voltage': self.terminal,
            'reference': {'voltage_v': ref.voltage_v, 'cutoff_s': ref.cutoff_s,
                          'features': ref.features,
                          'ram_at_cutoff_mm': ref.expectation.ram_at_cutoff_m * 1e3,
                          'wall_time_s': ref.wall_time_s},
            'parameters': [dict(dataclasses.asdict(p), baseline=b,
                                unreachable_multiplier=math.exp(c) if math.isfinite(c)
                                else None)
                           for p, b, c in zip(self.params, self.baselines, self.critical)],
            'feature_sigma': self.filter.sigma,
            'verdict_settings': {
                'cutoff_margin_bar': cr.CUTOFF_MARGIN_PA / 1e5,
                'ram_window_mm': ref.expectation.ram_window_m * 1e3,
                'band_rms_pct': 100 * ref.expectation.band_rms_fraction,
                'band_max_pct': 100 * ref.expectation.band_max_fraction,
                'stall_window_s': cr.STALL_WINDOW_S, 'stall_rise_bar': cr.STALL_RISE_PA / 1e5},
        })
