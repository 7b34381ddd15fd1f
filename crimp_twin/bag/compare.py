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
Replay a recording's inputs through the model offline and compare its outputs (Table 1).

The recorded trigger, battery voltage and release trigger become a piecewise-constant
InputSchedule; the model starts at rest ``lead_s`` before the recorded trigger press and
runs with the same integrator and tolerances as the node.  Both sides are then put on a
time axis that starts at their own trigger rising edge, and the twin (1 kHz) is linearly
interpolated onto the recorded signal's sample times.  Per signal: max |twin - recorded|,
that as a percentage of the recorded signal's peak |value| over the compared window, and
the RMS error (the columns of the paper's Table 1; error = simulation minus experiment,
as in its Fig. 15).  NaN samples are excluded and counted.
"""

import dataclasses
import math

import numpy as np

from .errors import BagError
from ..model.params import ParamError, voltage_problem
from ..model.simulate import InputSchedule, MAX_T_END_S, simulate
from ..model.states import S, Y
from ..model.thermal import adjusted

LEAD_S = 0.5  # model time before the trigger press, if the recording has it [s]
# A gap in the twin's samples wider than this many typical spacings is not interpolated.
TWIN_GAP_FACTOR = 2.5
BLOCK = 1 << 16  # samples per block of a per-sample temporary (a bag of 10**6: issue 29)


@dataclasses.dataclass(frozen=True)
class Signal:
    """A comparable output: where it is in a bag and in a SimResult."""

    name: str
    label: str
    key: str        # topic key in the bag
    column: str     # field of the topic's Series
    unit: str       # display unit
    scale: float    # SI value * scale = display value
    pressure: bool = False  # FluidPressure: absolute in the bag, gauge in the model


SIGNALS = (
    Signal('ram_position', 'Ram position', 'ram', 'position', 'mm', 1e3),
    Signal('cylinder_pressure', 'Cylinder pressure', 'cylinder_pressure', 'value', 'bar', 1e-5,
           True),
    Signal('pump_pressure', 'Pump pressure', 'pump_pressure', 'value', 'bar', 1e-5, True),
    Signal('sensor_pressure', 'Pressure sensor', 'pressure_sensor', 'value', 'bar', 1e-5, True),
    Signal('motor_current', 'Motor current', 'motor_current', 'value', 'A', 1.0),
    Signal('energy', 'Energy', 'energy', 'value', 'J', 1.0),
)
SIGNAL_NAMES = tuple(s.name for s in SIGNALS)


@dataclasses.dataclass(frozen=True)
class Conditions:
    """
    What a recording tells the twin besides its inputs: its temperatures, whose voltage.

    ``thermal`` (model.thermal.ThermalParams): the twin runs at the winding and oil
    temperatures recorded at the press (``thermal.adjusted``; None: at the calibration's);
    ``share_ohm``: the part of ``motor.resistance_ohm`` that is not copper (the pack's share
    of the lumped fit, pack.Pack.lumped_share_ohm); ``terminal_of`` (pack.Pack): the
    recorded voltage is that pack's terminal voltage, so the twin drives the motor with it
    and leaves the pack's share out (it is in the recorded voltage already).
    """

    thermal: object = None
    share_ohm: float = 0.0
    terminal_of: object = None
    pack_label: str = ''     # the pack's name for the report (``--pack``)


TEMPERATURE_TOPICS = (('winding', 'winding_temperature'), ('oil', 'oil_temperature'))


def at_press(rec, key, edge_ns):
    """
    Return the last finite sample of ``key`` at or before ``edge_ns`` (else the first), or None.

    The twin holds a crimp's temperatures at their values at the press (model/thermal.py:
    a crimp warms the winding by about 1 K); a bag without the topic gives None.
    """
    if key not in rec.series:
        return None
    t, v, _ = _finite(rec.series[key], 'value', rec.path, valid_min=0)
    if not t.size:
        return None
    i = int(np.searchsorted(t, edge_ns, side='right')) - 1
    return float(v[max(i, 0)])


def conditioned(rec, tool, edge_ns, conditions):
    """
    Return (the tool at the recorded temperatures, the terminal pack or None, report text).

    A recorded temperature outside the thermal data makes the bag unusable (BagError
    naming the topic); without ``conditions`` the tool is returned as it is.
    """
    if conditions is None:
        return tool, None, ''
    notes = []
    th = conditions.thermal
    if th is not None:
        temps = {name: at_press(rec, key, edge_ns) for name, key in TEMPERATURE_TOPICS}
        if any(v is not None for v in temps.values()):
            cal = {'winding': th.motor.calibration_temperature_c,
                   'oil': th.oil.calibration_temperature_c}
            at = {k: cal[k] if v is None else v for k, v in temps.items()}
            try:
                tool = adjusted(tool, th, at['winding'], at['oil'], conditions.share_ohm)
            except ParamError as exc:
                topics = ', '.join(rec.series[k].topic for _, k in TEMPERATURE_TOPICS
                                   if k in rec.series)
                raise BagError('%s: topic %s: %s' % (rec.path, topics, exc)) from None
            notes.append('twin at the recorded temperatures at the press: %s' % ', '.join(
                '%s %.1f degC%s' % (k, at[k], '' if temps[k] is not None
                                    else " (not recorded: the calibration's)")
                for k in ('winding', 'oil')))
        else:
            notes.append("no temperatures recorded: twin at the calibration's (winding %.0f, "
                         'oil %.0f degC)' % (th.motor.calibration_temperature_c,
                                             th.oil.calibration_temperature_c))
    pack = conditions.terminal_of
    if pack is not None:
        label = conditions.pack_label or '%dS%dP' % (pack.pack.series, pack.pack.parallel)
        notes.append("voltage read as the terminal voltage of pack %s: the motor's own "
                     "resistance only (the pack's %.4f ohm is in the recorded voltage)"
                     % (label, pack.lumped_share_ohm()))
    return tool, pack, '; '.join(notes)


def twin_series(result, name):
    """Model counterpart [SI, gauge pressures] of signal ``name``, shape (n,)."""
    if name == 'ram_position':
        return result.x[:, S.X_RAM]
    if name == 'cylinder_pressure':
        return result.x[:, S.P_CYL]
    if name == 'pump_pressure':
        return result.x[:, S.P_PUMP]
    if name == 'sensor_pressure':
        return result.sensor_pa
    if name == 'motor_current':
        return result.y[:, Y.CURRENT]
    if name == 'energy':
        return result.x[:, S.ENERGY]
    raise KeyError(name)


@dataclasses.dataclass
class SignalResult:
    """Metrics of one signal, in display units."""

    name: str
    label: str
    topic: str
    unit: str
    samples: int
    nan_excluded: int
    full_scale: float     # peak |recorded| over the window
    max_error: float      # max |twin - recorded|
    max_error_signed: float
    max_error_time_s: float  # since the trigger press
    max_pct: float        # max_error / full_scale * 100
    rms_error: float
    rms_pct: float
    derived: str = ''     # how the recorded signal was obtained, if not recorded directly
    limit_max_pct: float = None
    limit_rms_pct: float = None
    passed: bool = True
    twin_gaps: int = 0    # recorded samples not compared: the twin had a gap there
    # for the plot
    t_s: np.ndarray = dataclasses.field(default=None, repr=False)
    recorded: np.ndarray = dataclasses.field(default=None, repr=False)
    twin: np.ndarray = dataclasses.field(default=None, repr=False)

    def as_dict(self):
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
             if f.name not in ('t_s', 'recorded', 'twin')}
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in d.items()}


@dataclasses.dataclass
class Comparison:
    """Everything a report needs."""

    bag: str
    storage: str
    synthetic: bool
    bag_note: str
    connector: str
    overrides: list
    signals: list
    missing: list            # signal names not in the bag
    trigger_topic: str
    trigger_edge_s: float    # recorded press, s after the bag's first sample
    twin_edge_s: float       # twin press, model time
    lead_s: float
    model_time_s: float
    wall_time_s: float
    voltage_source: str
    cutoff_time_s: float     # twin cutoff after its press, nan if none
    input_nan: dict
    twin_source: str = 'offline model'
    conditions: str = ''     # temperatures and terminal voltage taken from the recording

    @property
    def passed(self):
        return all(s.passed for s in self.signals)

    def as_dict(self):
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        d['signals'] = [s.as_dict() for s in self.signals]
        d['passed'] = self.passed
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in d.items()}


def _finite(series, column, rec_path, valid_min=1):
    """Return (t_ns, values, n_nan) without the NaN samples; BagError if none is left."""
    v = series.columns[column]
    ok = np.isfinite(v)
    n_nan = int(v.size - ok.sum())
    if ok.sum() < valid_min:
        raise BagError('%s: topic %s: all %d samples are NaN or infinite'
                       % (rec_path, series.topic, v.size))
    if not n_nan:  # (views: no copy of a million samples, issue 29)
        return series.t_ns, v, 0
    return series.t_ns[ok], v[ok], n_nan


def sample_hold(t_events, values, t_query):
    """Sample-and-hold of an event series at t_query (before the first event: first value)."""
    idx = np.searchsorted(t_events, t_query, side='right') - 1
    return values[np.clip(idx, 0, values.size - 1)]


def rising_edge(t, v):
    """Time of the first False -> True transition (a True first sample counts), or None."""
    on = v > 0.5
    if not on.any():
        return None
    k = int(np.argmax(on))
    return t[k]


def build_schedule(rec, t0_ns, *, tool, voltage_v=None):
    """
    Build the InputSchedule of the recorded inputs, model time 0 at ``t0_ns``.

    A recorded voltage the node would reject (``model.params.voltage_problem``: negative or
    above ``tool.battery.max_voltage_v``) makes the bag unusable.  Returns (schedule,
    voltage source text, {topic: NaN count}).
    """
    nan = {}
    events = []
    trig = rec.series['trigger']
    tt, tv, nan[trig.topic] = _finite(trig, 'value', rec.path)
    events.append(('trigger', tt, tv))
    if 'retract' in rec.series:
        r = rec.series['retract']
        rt, rv, nan[r.topic] = _finite(r, 'value', rec.path)
        events.append(('retract', rt, rv))
    if voltage_v is None:
        vs = rec.series['battery_voltage']
        vt, vv, nan[vs.topic] = _finite(vs, 'value', rec.path)
        bad = [v for v in vv if voltage_problem(tool, v)]
        if bad:  # the node's rule for its battery_voltage input, the pack's own limit
            raise BagError('%s: topic %s: %d unusable battery voltage reading(s), e.g. %s'
                           % (rec.path, vs.topic, len(bad),
                              voltage_problem(tool, bad[0])))
        events.append(('voltage', vt, vv))
        source = '%s (%d samples, %.2f-%.2f V)' % (vs.topic, vv.size, vv.min(), vv.max())
    else:
        source = 'constant %.2f V (--voltage)' % voltage_v
    times = np.unique(np.concatenate([np.maximum(e[1], t0_ns) for e in events]))
    cols = {name: sample_hold(t, v, times) for name, t, v in events}
    t_s = (times - t0_ns) * 1e-9
    t_s[0] = 0.0
    n = t_s.size
    sched = InputSchedule(
        t_s, cols['trigger'] > 0.5,
        cols['voltage'] if 'voltage' in cols else np.full(n, float(voltage_v)),
        cols['retract'] > 0.5 if 'retract' in cols else np.zeros(n))
    return sched, source, nan


def twin_covers(t_s, t_twin, factor=TWIN_GAP_FACTOR):
    """
    Mark the times ``t_s`` at which the twin's samples are close enough to interpolate.

    A live twin's stream can miss samples (best-effort delivery, a tick that stepped
    several samples and published the last); interpolating a rippling signal such as the
    motor current across that gap invents values.  A time is covered when it is one of
    the twin's sample times, or its two neighbours are at most ``factor`` typical twin
    spacings (the median) apart.  An offline twin's regular grid covers every time.
    """
    t_s = np.asarray(t_s, dtype=float)
    t_twin = np.asarray(t_twin, dtype=float)
    if t_twin.size < 2:
        return np.zeros(t_s.shape, dtype=bool)
    spacing = float(np.median(np.diff(t_twin)))
    out = np.empty(t_s.shape, dtype=bool)
    for a in range(0, t_s.size, BLOCK):  # in blocks: a few temporaries of BLOCK samples
        t = t_s[a:a + BLOCK]
        j = np.clip(np.searchsorted(t_twin, t), 1, t_twin.size - 1)
        near = 1e-9 + 1e-9 * np.abs(t)
        on_sample = (np.abs(t_twin[j] - t) <= near) | (np.abs(t_twin[j - 1] - t) <= near)
        out[a:a + BLOCK] = on_sample | (t_twin[j] - t_twin[j - 1] <= factor * spacing)
    return out


def held_at_press(t_s, v):
    """
    Return the energy at the press (t = 0): the last sample at or before it.

    The motor is off until the trigger is pressed, so the energy is flat up to the press
    and kinks there; interpolating across the kink would count part of the first
    sample interval's work as already done.  With no sample before the press, the first.
    """
    i = int(np.searchsorted(t_s, 0.0, side='right')) - 1
    return float(v[max(i, 0)])


def _derived_energy(rec, t_ns, current):
    """Integral of recorded voltage x current [J] on the current's sample times."""
    vs = rec.series['battery_voltage']
    ok = np.isfinite(vs.columns['value'])
    p = sample_hold(vs.t_ns[ok], vs.columns['value'][ok], t_ns)
    p *= current  # (in place, the same arithmetic: a bag of 10**6 samples, issue 29)
    dt = np.diff(t_ns * 1e-9)
    trap = p[1:] + p[:-1]
    del p
    trap *= 0.5
    trap *= dt
    del dt
    e = np.empty(trap.size + 1)
    e[0] = 0.0
    np.cumsum(trap, out=e[1:])
    return e


@dataclasses.dataclass
class Plan:
    """What a recording offers to compare: its trigger press, outputs and time window."""

    trigger: object       # the trigger Series
    edge_ns: int          # recorded press
    present: list         # Signals to compare
    missing: list         # signal names not in the bag
    t0_ns: int            # start of the twin's run: the press minus the lead
    lead_ns: int
    out_end_ns: int       # last recorded output sample


@dataclasses.dataclass
class Twin:
    """The twin's side: per signal, time since its own press [s] and value [SI, gauge Pa]."""

    series: dict          # signal name -> (t_s, values), t_s increasing
    edge_s: float         # its press on its own time axis [s]
    model_time_s: float
    wall_time_s: float
    cutoff_time_s: float  # after its press [s], nan if none
    source: str = 'offline model'


def plan(rec, *, lead_s=LEAD_S, signals=None):
    """
    Find the recorded press, the outputs to compare and the window of the twin's run.

    Parameters
    ----------
    rec : Recording
        From ``reader.read_bag`` with at least ``trigger``.
    lead_s : float
        Model time before the press, at most what the recording has [s].
    signals : iterable of str, optional
        Compare only these signals.

    Returns
    -------
    Plan

    """
    trig = rec.series.get('trigger')
    if trig is None:
        raise BagError('%s: topic /trigger: not in the bag' % rec.path)
    tt, tv, _ = _finite(trig, 'value', rec.path)
    edge_ns = rising_edge(tt, tv)
    if edge_ns is None:
        raise BagError('%s: topic %s: the trigger is never pressed (%d messages, all false)'
                       % (rec.path, trig.topic, tv.size))
    wanted = [s for s in SIGNALS if signals is None or s.name in signals]
    present, missing = [], []
    for sig in wanted:
        if sig.key in rec.series:
            present.append(sig)
        elif (sig.name == 'energy' and 'motor_current' in rec.series
              and 'battery_voltage' in rec.series):
            present.append(sig)
        else:
            missing.append(sig.name)
    if not present:
        raise BagError('%s: topic %s: no recorded output to compare (looked for %s)'
                       % (rec.path, trig.topic, ', '.join(s.key for s in wanted)))
    out_start = min(int(rec.series[s.key].t_ns[0]) for s in present if s.key in rec.series)
    out_end = max(int(rec.series[s.key].t_ns[-1]) for s in present if s.key in rec.series)
    lead_ns = int(round(max(0.0, min(lead_s, (edge_ns - min(out_start, int(tt[0]))) * 1e-9))
                        * 1e9))
    if out_end <= edge_ns:
        raise BagError('%s: topic %s: the recorded outputs end before the trigger press'
                       % (rec.path, present[0].key))
    span_s = (out_end - (int(edge_ns) - lead_ns)) * 1e-9
    if span_s > MAX_T_END_S:
        raise BagError('%s: topic %s: the recorded outputs run %.6g s past the trigger press, '
                       'longer than the %g s the offline model simulates (a stamp far '
                       'ahead?)' % (rec.path, present[0].key, span_s, MAX_T_END_S))
    return Plan(trigger=trig, edge_ns=int(edge_ns), present=present, missing=missing,
                t0_ns=int(edge_ns) - lead_ns, lead_ns=lead_ns, out_end_ns=out_end)


def compare(rec, tool, connector, *, thresholds=None, voltage_v=None, lead_s=LEAD_S,
            cutoff_pressure_pa=None, overrides=(), signals=None, conditions=None):
    """
    Drive the model with a Recording's inputs and compare the outputs it recorded.

    Parameters
    ----------
    rec : Recording
        From ``reader.read_bag`` with at least ``trigger`` (and ``battery_voltage`` unless
        ``voltage_v`` is given).
    tool : ToolParams
        The twin's parameters.
    connector : str
        Application load.
    thresholds : dict, optional
        Signal name -> {'max_pct': float or None, 'rms_pct': float or None}.
    voltage_v : float, optional
        Constant battery voltage instead of the recorded one [V].
    lead_s : float
        Model time simulated before the trigger press, at most what the recording has [s].
    cutoff_pressure_pa : float, optional
        Cutoff set point override [Pa, gauge].
    overrides : sequence of str
        The ``--set`` overrides, for the report.
    signals : iterable of str, optional
        Compare only these signals.
    conditions : Conditions, optional
        The recorded temperatures and whose voltage it is (default: neither).

    Returns
    -------
    Comparison

    """
    pl = plan(rec, lead_s=lead_s, signals=signals)
    sched, vsource, input_nan = build_schedule(rec, pl.t0_ns, tool=tool, voltage_v=voltage_v)
    model_tool, terminal_of, notes = conditioned(rec, tool, pl.edge_ns, conditions)
    t_end = (pl.out_end_ns - pl.t0_ns) * 1e-9 + 2e-3
    res = simulate(model_tool, connector, sched, t_end, cutoff_pressure_pa=cutoff_pressure_pa,
                   terminal_of=terminal_of)
    on = res.trigger > 0.5
    if not on.any():
        raise BagError('%s: topic %s: the twin never saw the trigger press'
                       % (rec.path, pl.trigger.topic))
    twin_edge = float(res.t[int(np.argmax(on))])
    t_twin = res.t - twin_edge
    cut = res.cutoff_time_s - twin_edge if math.isfinite(res.cutoff_time_s) else math.nan
    twin = Twin(series={s.name: (t_twin, twin_series(res, s.name)) for s in pl.present},
                edge_s=twin_edge, model_time_s=float(res.t_end), wall_time_s=res.wall_time_s,
                cutoff_time_s=cut)
    return assess(rec, pl, twin, tool, connector=connector, thresholds=thresholds,
                  overrides=overrides, voltage_source=vsource, input_nan=input_nan,
                  conditions=notes)


def assess(rec, pl, twin, tool, *, connector, thresholds=None, overrides=(),
           voltage_source='', input_nan=None, conditions=''):
    """
    Compare a twin's outputs with the recorded ones, signal by signal (Table 1).

    Parameters
    ----------
    rec : Recording
        The recording.
    pl : Plan
        From ``plan(rec)``.
    twin : Twin
        The twin's outputs on its own time axis, zero at its press.
    tool : ToolParams
        For the atmospheric pressure (the bag's pressures are absolute).
    connector : str
        For the report.
    thresholds : dict, optional
        Signal name -> {'max_pct': float or None, 'rms_pct': float or None}.
    overrides : sequence of str
        For the report.
    voltage_source : str
        For the report.
    input_nan : dict, optional
        Topic -> NaN input samples excluded, for the report.
    conditions : str
        What the twin took from the recording besides its inputs, for the report.

    Returns
    -------
    Comparison

    """
    thresholds = thresholds or {}
    edge_ns = pl.edge_ns
    atm = tool.fluid.atmospheric_pressure_pa
    results = []
    for sig in pl.present:
        derived = ''
        if sig.key in rec.series:
            s = rec.series[sig.key]
            t_ns, v, n_nan = _finite(s, sig.column, rec.path)
            topic = s.topic
            if sig.pressure:
                v = v - atm
        else:
            s = rec.series['motor_current']
            t_ns, cur, n_nan = _finite(s, 'value', rec.path, valid_min=2)
            v = _derived_energy(rec, t_ns, cur)
            topic = '%s x %s' % (rec.series['battery_voltage'].topic, s.topic)
            derived = 'integral of battery_voltage x motor_current (energy not recorded)'
        t_rec = (t_ns - edge_ns) * 1e-9
        t_twin, twin_full = twin.series.get(sig.name, (np.empty(0), np.empty(0)))
        keep = ((t_rec >= t_twin[0]) & (t_rec <= t_twin[-1]) if t_twin.size > 1
                else np.zeros(t_rec.size, dtype=bool))
        if not keep.any():
            raise BagError('%s: topic %s: no samples inside the %s window'
                           % (rec.path, topic, 'simulated' if twin.source == 'offline model'
                              else "twin's"))
        # one selection of what is inside the window and covered by the twin: every
        # per-sample copy counts in a bag of 10**6 samples (issue 29)
        covered = twin_covers(t_rec, t_twin)
        gaps = int(np.count_nonzero(keep & ~covered))
        keep &= covered
        del covered
        if not keep.any():
            raise BagError('%s: topic %s: the twin has no samples close enough to any '
                           'recorded one to compare' % (rec.path, topic))
        if not keep.all():
            t_rec, v = t_rec[keep], v[keep]
        del keep
        w = np.interp(t_rec, t_twin, twin_full)
        if sig.name == 'energy':
            # energy since the press: both zeroed at their trigger edge
            v = v - held_at_press(t_rec, v)
            w -= held_at_press(t_twin, twin_full)
        v = v * sig.scale
        w *= sig.scale
        err = w - v
        if sig.name == 'sensor_pressure':
            # a quantised instrument: readings one count apart (a pressure on a code
            # boundary) are no model error, so one resolution step is forgiven
            lsb = tool.electronics.sensor_resolution_pa * sig.scale
            err = np.sign(err) * np.maximum(np.abs(err) - lsb * (1.0 + 1e-9), 0.0)
        k = int(np.argmax(np.abs(err)))
        full = float(np.max(np.abs(v)))
        max_err = float(abs(err[k]))
        err_k = float(err[k])
        rms = float(np.sqrt(np.mean(err * err)))
        del err
        pct = 100.0 * max_err / full if full > 0 else math.inf
        rms_pct = 100.0 * rms / full if full > 0 else math.inf
        lim = thresholds.get(sig.name) or {}
        lmax, lrms = lim.get('max_pct'), lim.get('rms_pct')
        passed = (lmax is None or pct <= lmax) and (lrms is None or rms_pct <= lrms)
        results.append(SignalResult(
            name=sig.name, label=sig.label, topic=topic, unit=sig.unit, samples=int(v.size),
            nan_excluded=n_nan, twin_gaps=gaps, full_scale=full, max_error=max_err,
            max_error_signed=err_k, max_error_time_s=float(t_rec[k]), max_pct=pct,
            rms_error=rms, rms_pct=rms_pct, derived=derived, limit_max_pct=lmax,
            limit_rms_pct=lrms, passed=passed, t_s=t_rec, recorded=v, twin=w))
    meta = (rec.custom_data.get('synthetic', '') + ' ' + rec.metadata_text()).lower()
    synthetic = 'synthetic: true' in meta or rec.custom_data.get('synthetic') == 'true'
    return Comparison(
        bag=rec.path, storage=rec.storage, synthetic=synthetic,
        bag_note=rec.custom_data.get('description', ''), connector=connector,
        overrides=list(overrides), signals=results, missing=pl.missing,
        trigger_topic=pl.trigger.topic, trigger_edge_s=(edge_ns - rec.start_ns) * 1e-9,
        twin_edge_s=twin.edge_s, lead_s=pl.lead_ns * 1e-9, model_time_s=twin.model_time_s,
        wall_time_s=twin.wall_time_s, voltage_source=voltage_source,
        cutoff_time_s=twin.cutoff_time_s, input_nan=dict(input_nan or {}),
        twin_source=twin.source, conditions=conditions)
