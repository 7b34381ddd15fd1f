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
Fit the twin to recorded crimps: the residuals of ``validate``'s comparison, per sample.

Each recording is replayed exactly as ``validate`` does (``compare.compare``: the
recorded trigger, voltage and release trigger drive the model from rest, both time axes
start at their own press, the twin is interpolated onto the recorded sample times).
Every compared signal then contributes one residual row per recorded sample:

    r_i = w * (g(twin)_i - g(recorded)_i) / (1 % of the signal's full scale) / sqrt(N)

so a signal's sum of squares is w^2 times its RMS error squared in percent of full
scale, whatever its sample rate.  A signal recorded faster than the twin's output period
(``row_period_s``, 1 ms) is first averaged, both sides alike, over bins of that period
(``on_twin_grid``): the twin is interpolated linearly between its own samples, so faster
rows carry nothing more of it, and the 50 ms smoother below passes nothing near 1 kHz.
This bounds the rows at one per millisecond of recording (a bag of 10**6 samples over
10 s had a million rows and a smoother of 40,000 taps each, issue 29); a recording at
up to 1 kHz, as every packaged bag (200 Hz) and a node's, is fitted sample by sample.

``g`` is a Gaussian smoother (``smooth_s``, default 50 ms) applied alike to both sides:
the pump-stroke ripple of current and pressure (one stroke per cam revolution, ~30 Hz)
is a pulse train whose phase drifts by whole
strokes over a crimp as soon as the motor speed differs by a fraction of a percent;
compared raw, it makes the least-squares cost multimodal in every parameter that moves
the motor speed.  Smoothed, the comparison keeps the mean current, flow and pressure
build-up, which the fit can follow (docs/calibrate_bag.md).
"""

import dataclasses
import math

import numpy as np

from . import compare
from .errors import BagError
from ..config import apply_overrides
from ..model.params import ToolParams

SMOOTH_S = 0.05  # Gaussian smoother of both sides of the fit's comparison [s]
UNIT_PCT = 1.0   # residual unit: this percentage of the signal's full scale
# The torque constant follows the back-EMF constant (an ideal machine in SI), as in the
# calibration against the paper (scripts/calibrate.py).
TIES = (('motor.torque_constant_n_m_per_a', 'motor.back_emf_v_s_per_rad'),)
# What a crimp recording pins down (docs/calibrate_bag.md, scripts/bag_identifiability.py);
# {connector} is each bag's connector.
# The seal friction is pinned alone but not beside the resistance: from a 200 Hz bag the
# derived energy is too uncertain to tell the two apart.
DEFAULT_FIT = (
    'motor.resistance_ohm',
    'pump.eccentric_m',
    'connectors.{connector}.contact_position_m',
    'connectors.{connector}.exponent',
)
CONNECTOR_LAW = ('contact_position_m', 'travel_to_rated_m', 'exponent')
# The recorded current enters through the energy (its integral with the voltage): its
# pump-stroke pulses (the current falls to the no-load offset between delivery strokes)
# keep a stroke-phase dependence even smoothed, which gives the cost local minima.  The
# pump chamber pressure (a node's bag has it) pulses from the reservoir to the cylinder
# pressure every stroke: the same.
DEFAULT_WEIGHTS = (('motor_current', 0.0), ('pump_pressure', 0.0))
# The fit's replays integrate at this relative (and absolute-scale) tolerance at most.  Its
# Jacobian is a finite difference of JACOBIAN_STEP of each range: the integration error must
# stay well below what such a step moves.  The default crimp tolerance (5e-4, issue 22) is
# chosen for energy and crimp time; at it the residuals' numerical noise widened the seal
# friction's interval past "pinned" on a whole-crimp recording that pins it at 1e-4, the
# tolerance the packaged calibration was fitted at.
FIT_TOLERANCE = 1e-4
# The Jacobian's forward difference, as a fraction of each parameter's range.  A recording
# is compared at equal times, and the pump strokes quantise the crimp: one stroke more or
# less before the cutoff moves the compared energy by a step, so the cost against a
# parameter is a sawtooth on its trend.  On the seal friction of a whole crimp (issue 22,
# test_calibrate) its teeth are about 4.5 % of the range wide; a 1 % difference measured
# a tooth's slope, of either sign, and the fit could stall on the start's tooth.  A 3 %
# difference measures the trend; the fitted value is then within about a tooth of the
# best one.
JACOBIAN_STEP = 0.03


def at_fit_tolerance(doc):
    """``doc`` with the solver's rtol and atol scale at most FIT_TOLERANCE (see there)."""
    solver = doc.get('solver', {})
    tighter = [('solver.' + k, FIT_TOLERANCE) for k in ('rtol', 'atol_scale')
               if isinstance(solver.get(k), dict)
               and float(solver[k].get('value', 0.0)) > FIT_TOLERANCE]
    return apply_overrides(doc, tighter) if tighter else doc


@dataclasses.dataclass(frozen=True)
class Case:
    """One recording and how ``validate`` replays it."""

    rec: object                 # reader.Recording
    connector: str
    voltage_v: float = None     # constant voltage instead of the recorded one [V]
    lead_s: float = compare.LEAD_S
    thresholds: dict = None
    conditions: object = None   # compare.Conditions: the recorded temperatures, whose voltage

    @property
    def label(self):
        return self.rec.path


def smooth(t_s, v, sigma_s):
    """Gaussian smoothing over ``sigma_s`` seconds of a series on (nearly) uniform times."""
    # scipy (slow to import) only when it is needed
    from scipy.ndimage import gaussian_filter1d
    v = np.asarray(v, dtype=float)
    if sigma_s <= 0.0 or v.size < 3:
        return v
    dt = float(np.median(np.diff(t_s)))
    if not dt > 0.0:
        return v
    return gaussian_filter1d(v, sigma_s / dt, mode='nearest')


def on_twin_grid(sig, spread, period_s):
    """
    Return (sig, spread) averaged over bins of ``period_s`` if sampled faster (see above).

    A bin is the samples of one ``floor(t / period_s)``; its row is their mean time,
    recorded and twin value (and systematic spread).  A signal whose median spacing is
    at least ``period_s`` comes back as it is.
    """
    t = sig.t_s
    if t.size < 2 or not period_s > 0.0 or float(np.median(np.diff(t))) >= period_s:
        return sig, spread
    bins = np.floor(t / period_s)
    starts = np.flatnonzero(np.concatenate([[True], bins[1:] != bins[:-1]]))
    counts = np.diff(np.append(starts, t.size))

    def mean(a):
        return np.add.reduceat(np.asarray(a, dtype=float), starts) / counts
    return (dataclasses.replace(sig, t_s=mean(t), recorded=mean(sig.recorded),
                                twin=mean(sig.twin), samples=int(starts.size)),
            mean(spread))


# calibrate refuses a fitted signal sampled faster than this many samples per step of the
# twin's output grid (10 kHz at its 1 ms): the rows are averaged to that grid anyway, and a
# 50 ms smoother already averages 50 or more of them, so faster samples add nothing but
# their cost (a 100 kHz flood of 10**6 samples: 22.6 s and 374 MB, issue 29 item 5).
MAX_SAMPLES_PER_STEP = 10


def fitted_sources(weights, recorded):
    """Return [(signal name, recorded key)] that a fit with ``weights`` reads from a bag."""
    w = dict(weights)
    out = []
    for sig in compare.SIGNALS:
        if w.get(sig.name, 1.0) == 0.0:
            continue
        if sig.key in recorded:
            out.append((sig.name, sig.key))
        elif sig.name == 'energy' and 'motor_current' in recorded:
            out.append((sig.name, 'motor_current'))  # derived from the current samples
    return out


def check_rate(rec, weights, period_s, per_step=MAX_SAMPLES_PER_STEP):
    """
    Refuse (BagError) a fitted signal sampled above ``per_step / period_s`` (see above).

    Its rate is one over its median spacing of log (or header) stamps.
    """
    limit_hz = per_step / period_s
    for name, key in fitted_sources(weights, rec.series):
        s = rec.series[key]
        if s.t_ns.size < 2:
            continue
        dt_s = float(np.median(np.diff(s.t_ns))) * 1e-9
        if dt_s > 0.0 and 1.0 / dt_s <= limit_hz:
            continue
        rate = 'at %.3g kHz' % (1e-3 / dt_s) if dt_s > 0.0 else 'with repeated stamps'
        what = s.topic if key == name else 'from %s %s' % (key, s.topic)
        raise BagError(
            '%s: %s (%s) is sampled %s, above the %.3g kHz calibrate fits (%d samples per '
            "%.3g ms step of the twin's output, solver.output_period_s): resample it to "
            '%.3g kHz or below to calibrate (validate and monitor take it as it is)'
            % (rec.path, name, what, rate, 1e-3 * limit_hz, per_step, 1e3 * period_s,
               1e-3 / period_s))


def signal_rows(sig, weight=1.0, smooth_s=SMOOTH_S):
    """Residual rows of one SignalResult (see the module docstring)."""
    n = sig.t_s.size
    unit = UNIT_PCT / 100.0 * (sig.full_scale if sig.full_scale > 0 else 1.0)
    diff = smooth(sig.t_s, sig.twin, smooth_s) - smooth(sig.t_s, sig.recorded, smooth_s)
    return weight * diff / (unit * math.sqrt(n))


def derived_alike(rec, cmp, energy):
    """
    Return (the derived energy's SignalResult for the fit, its uncertainty [J]).

    A recording without an energy topic has its energy derived from the recorded
    voltage and current samples (trapezoids).  At 200 Hz that misses part of the peaks
    of the pump-stroke current pulses: from the packaged twin's own current it reads
    0.7 % low, from the same current through a 200 Hz clamp about 0.4 % low.  The
    twin's energy is exact; derived alike from its current at the same sample times
    (unfiltered, as the instrument is unknown) it carries the larger bias.  The fit
    compares the recorded energy with the mean of the two, and the half difference is
    the uncertainty of the comparison, propagated into the intervals.
    """
    cur = next((s for s in cmp.signals if s.name == 'motor_current'), None)
    if cur is None or cur.t_s.size != energy.t_s.size:
        return energy, np.zeros(energy.t_s.size)
    vs = rec.series['battery_voltage']
    ok = np.isfinite(vs.columns['value'])
    edge_ns = rec.start_ns + cmp.trigger_edge_s * 1e9
    volts = compare.sample_hold(vs.t_ns[ok], vs.columns['value'][ok], edge_ns + energy.t_s * 1e9)
    p = volts * cur.twin  # V x A, both in SI display units (scale 1)
    e = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(energy.t_s))])
    e = e - compare.held_at_press(energy.t_s, e)
    return (dataclasses.replace(energy, twin=0.5 * (e + energy.twin)),
            0.5 * (energy.twin - e))


@dataclasses.dataclass(frozen=True)
class BagObjective:
    """The residual function of a bag fit: picklable, called with a raw parameter document."""

    cases: tuple
    weights: tuple = DEFAULT_WEIGHTS  # ((signal, weight), ...); unnamed signals weigh 1
    smooth_s: float = SMOOTH_S
    row_period_s: float = 1e-3  # the twin's output period (solver.output_period_s) [s]

    def comparisons(self, doc):
        """Run ``validate``'s comparison of every case with the parameters ``doc``."""
        tool = ToolParams.from_mapping(at_fit_tolerance(doc))
        return [compare.compare(c.rec, tool, c.connector, thresholds=c.thresholds,
                                voltage_v=c.voltage_v, lead_s=c.lead_s,
                                conditions=c.conditions) for c in self.cases]

    def rows(self, comparisons):
        """Return (residual rows, [(bag, signal, n rows)], their systematic uncertainty)."""
        w = dict(self.weights)
        parts, layout, spreads = [], [], []
        for case, cmp in zip(self.cases, comparisons):
            for sig in cmp.signals:
                weight = w.get(sig.name, 1.0)
                if weight == 0.0:
                    continue
                spread = np.zeros(sig.t_s.size)
                if sig.derived:
                    sig, spread = derived_alike(case.rec, cmp, sig)
                sig, spread = on_twin_grid(sig, spread, self.row_period_s)
                parts.append(signal_rows(sig, weight, self.smooth_s))
                unit = UNIT_PCT / 100.0 * (sig.full_scale if sig.full_scale > 0 else 1.0)
                spreads.append(weight * spread / (unit * math.sqrt(spread.size)))
                layout.append((case.label, sig.name, int(sig.t_s.size)))
        if not parts:
            return np.empty(0), layout, np.empty(0)
        return np.concatenate(parts), layout, np.concatenate(spreads)

    def __call__(self, doc):
        r, layout, spread = self.rows(self.comparisons(doc))
        return r, {'layout': layout, 'systematic': spread}


def groups(layout):
    """Row slices of each (bag, signal) of a layout."""
    out, start = [], 0
    for _, _, n in layout:
        out.append(slice(start, start + n))
        start += n
    return out


def signal_costs(residuals, layout):
    """{bag: {signal: RMS of the smoothed error in % of full scale, weighted}}."""
    out = {}
    for (bag, name, n), g in zip(layout, groups(layout)):
        r = residuals[g]
        out.setdefault(bag, {})[name] = float(np.sqrt(np.sum(r * r))) * UNIT_PCT
    return out


def expand_keys(keys, connectors):
    """Expand ``{connector}`` and the ``connector`` shorthand (its force law) for each bag."""
    out = []
    for key in keys:
        if key == 'connector':
            names = ['connectors.{connector}.' + leaf for leaf in CONNECTOR_LAW]
        else:
            names = [key]
        for name in names:
            for c in (connectors if '{connector}' in name else [None]):
                full = name.format(connector=c) if c else name
                if full not in out:
                    out.append(full)
    return out


def ties_for(keys):
    """Return the ties that apply to a fit of ``keys``."""
    return tuple((dst, src) for dst, src in TIES if src in keys and dst not in keys)


def check_usable(objective, doc):
    """Run every comparison once; a BagError is unusable input (exit 2)."""
    try:
        return objective.comparisons(doc)
    except BagError:
        raise
    except ValueError as exc:
        raise BagError(str(exc)) from None
