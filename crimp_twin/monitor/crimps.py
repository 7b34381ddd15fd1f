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
One crimp from its recorded signals: where it is, its verdict, the features it gives.

Free of ROS and of bags: a crimp is a set of time series (seconds since its trigger press,
SI units, gauge pressure), cut out of a ``bag.reader.Recording`` by ``crimps_of`` (the
offline monitor) or from the live node's buffers (the same Recording type), so both paths
judge a crimp with the same code.

Verdict (``judge``): pass when the pressure reached the cutoff set point with the ram in
the connector's window and the pressure-against-ram trace inside the twin's band; fail
otherwise, with the first reason that applies, in this order: trigger released early,
stall, cutoff never reached, ram outside the window, trace outside the band.

Features (``features``), the timing the wear estimator compares with the twin: the time
from 100 bar to the cutoff and the mean pump stroke rate over that span.  The rate comes
from the motor current: a single-piston pump draws one current pulse per cam revolution
(the current falls to the no-load offset between delivery strokes), so counting the
pulses counts cam revolutions.  Below about 50 bar the pulses vanish into the no-load
current, hence the 100 bar start.
"""

import dataclasses
import math

import numpy as np

from ..bag.compare import at_press
from ..bag.errors import BagError
from ..bag.topics import BY_KEY

PULSE_FROM_PA = 100e5      # the counted window starts at this pressure [Pa gauge]
CUTOFF_MARGIN_PA = 5e5     # the cutoff is reached at the set point less this [Pa]
STALL_WINDOW_S = 2.0       # a stall: the pressure rose less than STALL_RISE_PA over this
STALL_RISE_PA = 5e5
STALL_MIN_PA = 50e5        # ... above this pressure (a press against a load)
RAM_WINDOW_M = 1.5e-3      # ram at the cutoff within this of the twin's [m]
BAND_RMS_FRACTION = 0.03   # p(x) within the twin's: RMS difference / set point
BAND_MAX_FRACTION = 0.10   # ... and largest difference / set point
BAND_FROM_PA = 50e5        # the band is checked from this pressure up to the cutoff
ENVELOPE_S = 0.12          # current envelope window (a few stroke periods) [s]
PULSE_ON, PULSE_OFF = 0.5, 0.25  # pulse thresholds as fractions of the envelope
PULSE_MIN_A = 3.0          # no pulse is counted below this current [A]
SETTLE_S = 0.2             # data used after the cutoff [s]

PASS = 'pass'
FAIL = 'fail'
RELEASED = 'trigger released early'
STALL = 'stall'
NO_CUTOFF = 'cutoff never reached'
RAM_WINDOW = 'ram outside the connector window'
BAND = 'trace outside the band'
REASONS = (RELEASED, STALL, NO_CUTOFF, RAM_WINDOW, BAND)


@dataclasses.dataclass
class Crimp:
    """One crimp's signals, times in seconds since the trigger press."""

    press_ns: int                 # the press on the recording's clock [ns]
    source: str                   # bag path or 'live'
    trigger: tuple                # (t_s, pressed bool)
    pressure: tuple               # (t_s, gauge Pa)
    voltage: tuple = None         # (t_s, V); None with a constant voltage
    ram: tuple = None             # (t_s, m)
    current: tuple = None         # (t_s, A)
    constant_voltage_v: float = None
    pressure_topic: str = ''
    winding_c: float = None       # recorded winding temperature at the press [degC]
    oil_c: float = None           # recorded oil temperature at the press [degC]
    # (t_s, gauge Pa): the tool's own transducer where it is recorded beside the cylinder
    # pressure (the node's /pressure_sensor): what the diagnosis reads a sensor fault in
    sensor: tuple = None

    @property
    def end_s(self):
        return float(self.pressure[0][-1]) if self.pressure[0].size else 0.0


@dataclasses.dataclass
class Judgement:
    """The verdict of one crimp and what it measured."""

    verdict: str                  # PASS or FAIL
    reason: str                   # '' or one of REASONS
    detail: str                   # a sentence with the numbers
    cutoff_s: float               # since the press, nan if none
    release_s: float              # since the press, nan if held to the end
    peak_pressure_pa: float
    ram_at_cutoff_m: float
    band_rms_fraction: float
    band_max_fraction: float
    voltage_v: float              # mean over the press to the cutoff (or the end)
    features: dict                # name -> value (see ``features``)

    @property
    def passed(self):
        return self.verdict == PASS


def first_at_or_above(t, v, level, start=0.0, run=2):
    """Return the first index at t >= start of ``run`` samples in a row >= level, or None."""
    ok = (v >= level) & (t >= start)
    if run > 1 and ok.size >= run:
        both = ok[:-run + 1].copy()
        for k in range(1, run):
            both &= ok[k:ok.size - run + 1 + k]
        ok = np.concatenate([both, np.zeros(run - 1, dtype=bool)])
    idx = np.flatnonzero(ok)
    return None if idx.size == 0 else int(idx[0])


def crossing_time(t, v, level, start=0.0):
    """Return the time ``v`` first rises through ``level`` (linear between samples), or nan."""
    i = first_at_or_above(t, v, level, start)
    if i is None:
        return math.nan
    if i == 0 or v[i - 1] >= level or t[i - 1] < start:
        return float(t[i])
    w = (level - v[i - 1]) / (v[i] - v[i - 1])
    return float(t[i - 1] + w * (t[i] - t[i - 1]))


def release_time(trigger):
    """Return the first falling edge of the trigger after the press (t > 0), nan if none."""
    t, on = trigger
    after = (t > 0.0) & ~on
    idx = np.flatnonzero(after)
    return float(t[idx[0]]) if idx.size else math.nan


def stroke_rate(t, current, t_from, t_to):
    """
    Mean pump stroke rate [Hz] from the current pulses in [t_from, t_to], nan if too few.

    A pulse starts where the current rises through PULSE_ON of its running envelope (the
    maximum over ENVELOPE_S, at least PULSE_MIN_A), after having fallen below PULSE_OFF of
    it; its time is interpolated between samples.  The rate is (pulses - 1) over the time
    from the first to the last.
    """
    if not (math.isfinite(t_from) and math.isfinite(t_to)) or t_to <= t_from:
        return math.nan, 0
    sel = (t >= t_from) & (t <= t_to) & np.isfinite(current)
    ts, cs = t[sel], current[sel]
    if ts.size < 8:
        return math.nan, 0
    dt = float(np.median(np.diff(ts)))
    half = max(1, int(round(0.5 * ENVELOPE_S / dt)))
    # scipy (slow to import) only when it is needed
    from scipy.ndimage import maximum_filter1d
    env = np.maximum(maximum_filter1d(cs, 2 * half + 1, mode='nearest'), PULSE_MIN_A)
    on_lvl, off_lvl = PULSE_ON * env, PULSE_OFF * env
    starts = []
    armed = cs[0] < off_lvl[0]
    for k in range(1, cs.size):
        if not armed:
            armed = cs[k] < off_lvl[k]
            continue
        if cs[k] >= on_lvl[k] and cs[k - 1] < on_lvl[k]:
            w = (on_lvl[k] - cs[k - 1]) / (cs[k] - cs[k - 1])
            starts.append(ts[k - 1] + w * (ts[k] - ts[k - 1]))
            armed = False
    if len(starts) < 3:
        return math.nan, len(starts)
    return (len(starts) - 1) / (starts[-1] - starts[0]), len(starts)


def features(t_p, p, current, cutoff_s):
    """
    Return the wear estimator's features of a crimp that reached the cutoff.

    Returns {'press_s': time from PULSE_FROM_PA to the cutoff [s],
    'stroke_hz': mean pump stroke rate over it [Hz] (nan without a current),
    'strokes': pulses counted, 't100_s': time from the press to PULSE_FROM_PA [s]}.
    """
    t100 = crossing_time(t_p, p, PULSE_FROM_PA)
    out = {'t100_s': t100, 'press_s': cutoff_s - t100, 'stroke_hz': math.nan, 'strokes': 0}
    if current is not None:
        rate, n = stroke_rate(current[0], current[1], t100, cutoff_s)
        out['stroke_hz'], out['strokes'] = rate, n
    return out


@dataclasses.dataclass(frozen=True)
class Expectation:
    """What the twin expects of a healthy crimp: set point, ram window, p(x) band."""

    cutoff_pa: float
    ram_at_cutoff_m: float
    curve_x_m: np.ndarray          # ram positions, increasing
    curve_p_pa: np.ndarray         # the twin's cylinder pressure there [Pa gauge]
    ram_window_m: float = RAM_WINDOW_M
    band_rms_fraction: float = BAND_RMS_FRACTION
    band_max_fraction: float = BAND_MAX_FRACTION


def pressure_curve(t, x, p, until_s):
    """Return the increasing pressure-against-ram curve (x, p) up to ``until_s``."""
    sel = (t <= until_s) & np.isfinite(x) & np.isfinite(p)
    x, p = x[sel], p[sel]
    order = np.argsort(x, kind='stable')
    x, p = x[order], p[order]
    keep = np.concatenate([[True], np.diff(x) > 0])
    return x[keep], p[keep]


def _band(crimp, exp, cutoff_s):
    """Return (RMS, max) of abs(p - p_twin(x)) / set point, BAND_FROM_PA to the cutoff."""
    if crimp.ram is None:
        return math.nan, math.nan
    t_p, p = crimp.pressure
    t_x, x = crimp.ram
    sel = (t_p >= 0.0) & (t_p <= cutoff_s) & (p >= BAND_FROM_PA)
    if not sel.any():
        return math.nan, math.nan
    xs = np.interp(t_p[sel], t_x, x)
    # beyond the twin's travel the curve is held at its ends (the ram window judges that)
    err = np.abs(p[sel] - np.interp(xs, exp.curve_x_m, exp.curve_p_pa)) / exp.cutoff_pa
    return float(np.sqrt(np.mean(err * err))), float(np.max(err))


def mean_voltage(crimp, until_s):
    if crimp.voltage is None:
        return float(crimp.constant_voltage_v)
    t, v = crimp.voltage
    sel = (t >= 0.0) & (t <= until_s) & np.isfinite(v)
    if not sel.any():
        sel = np.isfinite(v)
    return float(np.mean(v[sel]))


def judge(crimp, exp):
    """Return the verdict, reason and features of one crimp (see the module docstring)."""
    t_p, p = crimp.pressure
    held = t_p >= 0.0
    peak = float(np.max(p[held])) if held.any() else math.nan
    release = release_time(crimp.trigger)
    i_cut = first_at_or_above(t_p, p, exp.cutoff_pa - CUTOFF_MARGIN_PA, 0.0)
    cutoff = float(t_p[i_cut]) if i_cut is not None else math.nan
    if math.isfinite(release) and math.isfinite(cutoff) and release < cutoff:
        cutoff = math.nan   # the pressure came after the release: not the tool's cutoff
    end = cutoff if math.isfinite(cutoff) else (release if math.isfinite(release)
                                                else crimp.end_s)
    volts = mean_voltage(crimp, end)
    ram_cut = math.nan
    if crimp.ram is not None and math.isfinite(cutoff):
        ram_cut = float(np.interp(cutoff, crimp.ram[0], crimp.ram[1]))
    rms, mx = _band(crimp, exp, cutoff) if math.isfinite(cutoff) else (math.nan, math.nan)
    feats = features(t_p, p, crimp.current, cutoff) if math.isfinite(cutoff) else {}
    reason, detail = '', 'cutoff at %.2f s, %.1f bar peak' % (cutoff, peak / 1e5)
    if not math.isfinite(cutoff):
        if math.isfinite(release):
            reason = RELEASED
            detail = ('trigger released %.2f s after the press at %.1f bar, below the %.1f '
                      'bar cutoff' % (release, _at(t_p, p, release) / 1e5, exp.cutoff_pa / 1e5))
        elif _stalled(t_p, p, end):
            reason = STALL
            detail = ('the pressure stood at %.1f bar for the last %.1f s with the trigger held'
                      % (p[-1] / 1e5, STALL_WINDOW_S))
        else:
            reason = NO_CUTOFF
            detail = ('the recording ends %.2f s after the press at %.1f bar peak, below the '
                      '%.1f bar cutoff' % (crimp.end_s, peak / 1e5, exp.cutoff_pa / 1e5))
    elif math.isfinite(ram_cut) and abs(ram_cut - exp.ram_at_cutoff_m) > exp.ram_window_m:
        reason = RAM_WINDOW
        detail = ('ram at %.2f mm at the cutoff, the twin expects %.2f +- %.2f mm'
                  % (ram_cut * 1e3, exp.ram_at_cutoff_m * 1e3, exp.ram_window_m * 1e3))
    elif math.isfinite(rms) and (rms > exp.band_rms_fraction or mx > exp.band_max_fraction):
        reason = BAND
        detail = ('pressure against ram position %.1f %% RMS, %.1f %% max from the twin '
                  '(band %.0f %% RMS, %.0f %% max of the set point)'
                  % (100 * rms, 100 * mx, 100 * exp.band_rms_fraction,
                     100 * exp.band_max_fraction))
    return Judgement(verdict=FAIL if reason else PASS, reason=reason, detail=detail,
                     cutoff_s=cutoff, release_s=release, peak_pressure_pa=peak,
                     ram_at_cutoff_m=ram_cut, band_rms_fraction=rms, band_max_fraction=mx,
                     voltage_v=volts, features=feats)


def _at(t, v, when):
    return float(np.interp(when, t, v)) if t.size else math.nan


def _stalled(t, p, end):
    """Tell if the pressure rose under STALL_RISE_PA over the last STALL_WINDOW_S, loaded."""
    if end < STALL_WINDOW_S:
        return False
    sel = (t >= end - STALL_WINDOW_S) & (t <= end)
    if np.count_nonzero(sel) < 3:
        return False
    seg = p[sel]
    return bool(seg[-1] >= STALL_MIN_PA and np.max(seg) - seg[0] < STALL_RISE_PA)


# --- cutting crimps out of a recording -------------------------------------------------

def _finite(series, column):
    v = series.columns[column]
    ok = np.isfinite(v)
    return series.t_ns[ok], v[ok]


def _needed(rec, key, why):
    """Return the Series ``key`` of ``rec``; a BagError naming its topic and ``why`` if none."""
    if key not in rec.series:  # (it was a bare KeyError: "not judged: 'battery_voltage'")
        raise BagError('%s: topic %s: no samples (%s)' % (rec.path, BY_KEY[key].name, why))
    return rec.series[key]


def presses(rec):
    """Return the rising edges of the recorded trigger [ns] (a pressed first sample counts)."""
    t, v = _finite(_needed(rec, 'trigger', 'the monitor finds each crimp by its trigger '
                                           'press'), 'value')
    on = v > 0.5
    edges = np.flatnonzero(on & ~np.concatenate([[False], on[:-1]]))
    return [int(t[i]) for i in edges]


PRESSURE_KEYS = ('cylinder_pressure', 'pressure_sensor')
TEMPERATURE_KEYS = {'winding_c': 'winding_temperature', 'oil_c': 'oil_temperature'}


def crimps_of(rec, atmospheric_pa, *, voltage_v=None, lead_s=0.5):
    """
    Cut the crimps out of a Recording: one per trigger press, to the next press.

    The recording is in the node's units (``validate.open_recording``: absolute Pa, m).
    Each crimp's series start ``lead_s`` before its press; the pressure is the cylinder
    pressure, else the tool's pressure sensor (with both, the sensor's is ``sensor``).
    Returns a list of Crimp.
    """
    key = next((k for k in PRESSURE_KEYS if k in rec.series), None)
    if key is None:
        raise BagError('%s: topic /cylinder_pressure: not in the bag (the monitor needs the '
                       'cylinder pressure or the pressure sensor)' % rec.path)
    edges = presses(rec)
    if not edges:
        trig = rec.series['trigger']
        raise BagError('%s: topic %s: the trigger is never pressed' % (rec.path, trig.topic))
    voltage = None if voltage_v is not None else _needed(
        rec, 'battery_voltage', 'the monitor replays each crimp at the recorded battery '
        'voltage, or at a constant one given with --voltage V')
    out = []
    for k, edge in enumerate(edges):
        lo = edge - int(lead_s * 1e9)
        hi = edges[k + 1] if k + 1 < len(edges) else None

        def cut(series, column, offset=0.0):
            t, v = _finite(series, column)
            sel = (t >= lo) & ((t < hi) if hi is not None else True)
            return ((t[sel] - edge) * 1e-9, v[sel] - offset)

        tt, tv = cut(rec.series['trigger'], 'value')
        pressure = cut(rec.series[key], 'value', atmospheric_pa)
        if pressure[0].size < 2:
            continue   # a press with no pressure samples: nothing to judge
        sensor = None
        if key == 'cylinder_pressure' and 'pressure_sensor' in rec.series:
            sensor = cut(rec.series['pressure_sensor'], 'value', atmospheric_pa)
            sensor = sensor if sensor[0].size >= 2 else None
        out.append(Crimp(
            press_ns=edge, source=rec.path, trigger=(tt, tv > 0.5), pressure=pressure,
            voltage=cut(voltage, 'value') if voltage is not None else None,
            constant_voltage_v=voltage_v,
            ram=cut(rec.series['ram'], 'position') if 'ram' in rec.series else None,
            current=(cut(rec.series['motor_current'], 'value')
                     if 'motor_current' in rec.series else None),
            pressure_topic=rec.series[key].topic,
            sensor=sensor,
            **{f: at_press(rec, k, edge) for f, k in TEMPERATURE_KEYS.items()}))
    return out
