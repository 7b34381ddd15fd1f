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
Diagnosis: which part is failing, from what each cause changes in a crimp (issue 32 item 2).

Signature.  Each crimp gives a vector of features (``signature``), each one a physical
reading of one part of the tool:

- ``t100_s``, ``lo_s``, ``hi_s``: the press to 100 bar (free advance, the air in the
  oil dominates it), 100 to 350 bar and 350 bar to the cutoff (leakage, which grows
  with the pressure, and the motor's slowing under load weigh on the last);
- ``stroke_hz``: the pump stroke rate from the current pulses (the motor's speed);
- ``gain``, ``offset_bar``: the recorded pressure against the twin's pressure at the
  recorded ram position, ``p = offset + gain x p_twin(x)`` from 50 bar to the cutoff
  (the sensor's gain and zero; a connector whose dies touch elsewhere shifts the curve);
- ``x_cut_mm``: the ram at the cutoff;
- ``i_slope``, ``i_at_500``: the motor current (averaged over a few strokes) against
  the recorded pressure: the current is the torque, so the force the pump works
  against; a sensor that reads wrong moves the pressure and not the current;
- ``zero_bar``: the recorded pressure at rest before the press (a sensor's zero; left
  out when it is at the converter's floor, where it is censored);
- ``sag_ohm``: with a pack in the loop, minus the slope of the terminal voltage against
  the current (the pack's resistance: a weak cell).

Sensitivity matrix and curves.  The full model, run at the baseline with each cause at
the magnitudes of its grid (a fault of ``model.faults`` on the baseline tool, or the
connector's contact moved), gives each cause's curve: the change of every feature
against its magnitude, piecewise linear and extended linearly (``Diagnoser.curve``);
the secant to its first grid point is the cause's column of the sensitivity matrix
(``Diagnoser.columns``, ``identifiability``).  The recorded conditions are known
inputs, not causes: the crimp's voltage (with an ideal source, runs at 1 V steps over
the pack's range give each feature as a piecewise-linear function of it), the winding
and oil temperatures (they move the motor's resistance and the leakage by the thermal
laws, ``model.thermal.adjusted``, applied along those two columns).

Likelihood.  The residual of a window of the last ``window`` crimps, r = mean(f -
f_expected), weighted by each feature's uncertainty (``NOISE`` / sqrt(n) and
``SYSTEMATIC``, from healthy design crimps, and MODEL_ERROR of the change a curve
predicts), is fitted by each single cause together with the connector (a nuisance,
always fitted, on its own curve): the chi-square profile over the cause's magnitude
gives its estimate, its 95 % interval (widened by the fit's Birge ratio when above 1)
and the fit's chi-square.
The best cause is the one with the lowest chi-square; every cause within
``SEPARABLE_CHI2`` of it fits as well, and the alarm names them together: "leakage or
air: not separable from these crimps".  So two causes whose columns are near-collinear
(``identifiability``: the cosine of the weighted columns) are never told apart by the
noise.  An alarm is raised when the best cause's interval lies wholly outside its
healthy band; when even the best cause fits badly (chi-square beyond the 99.9 %
quantile) the alarm says so and names no part.  A connector whose interval lies
outside +-``CONNECTOR_BAND_MM`` is reported as a different connector, not as wear.
A pressure that stands still while the motor runs loaded is a stuck sensor, named
from the one crimp.

Deterministic: the model runs are the full model at the tool's tolerances; nothing is
random.
"""

import dataclasses
import math

import numpy as np

from . import crimps as cr
from ..config import load_pack, load_thermal
from ..model.faults import parse, sensor_view
from ..model.simulate import InputSchedule, simulate
from ..model.states import S, Y

BAR = 1e5
SPLIT_PA = 350e5           # lo_s / hi_s split
FIT_FROM_PA = 50e5         # the p(x) and current fits start here
CURRENT_AVG_S = 0.1        # the current averaged over this (several strokes)
CROSSING_AVG_S = 0.1       # ... and the pressure, for its crossing times
ZERO_FLOOR_BAR = 0.5       # a zero reading at or below this is censored (converter floor)
WINDOW = 5                 # crimps in the diagnosis window
Z95 = 1.959964
SEPARABLE_CHI2 = 6.63      # chi-square (1 dof, 99 %): causes that fit as well as the best
DETECT_CHI2 = 10.83        # a cause improves on 'healthy' by this much (1 dof, 99.9 %)
CONNECTOR_BAND_MM = 0.3
SCAN = 801                 # magnitudes scanned per cause (the chi-square profile)
CONNECTOR_SCAN_MM = 2.0    # the connector's shift is scanned over +- this
CONNECTOR_POINTS = 81
VOLTAGE_STEPS_V = (-4.0, -3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0)   # about the reference
MODEL_ERROR = 0.1          # the curves' own error, a fraction of the change they predict
FEATURES = ('t100_s', 'lo_s', 'hi_s', 'stroke_hz', 'gain', 'offset_bar', 'x_cut_mm',
            'i_slope', 'i_at_500', 'zero_bar', 'sag_ohm')
# Each feature's uncertainty, in its unit, per source (ideal, pack), from 24 healthy
# design crimps through the emulated instruments of scripts/make_reference_bag.py
# (seeds 7000-7023, with an ideal source at voltages drawn from 17-19 V; `python
# scripts/fault_fleet.py --design`; never the seeds of the confusion matrix): NOISE is
# 1.5 x the standard deviation of the residual (feature less the twin's expectation at
# the crimp's voltage), which a window of n crimps averages down by sqrt(n); SYSTEMATIC,
# which it does not, 1.5 x the residual's mean (the instruments' sampling, the fleet's
# solver tolerance against the twin's), at least a floor of the twin's own resolution.
NOISE = {
    'ideal': {'t100_s': 2.3e-3, 'lo_s': 2.6e-3, 'hi_s': 9.7e-3, 'stroke_hz': 9.5e-3,
              'gain': 2.2e-4, 'offset_bar': 0.14, 'x_cut_mm': 0.055, 'i_slope': 0.045,
              'i_at_500': 0.086, 'zero_bar': 0.1, 'sag_ohm': 1.1e-4},
    'pack': {'t100_s': 1.8e-3, 'lo_s': 2.4e-3, 'hi_s': 1.3e-2, 'stroke_hz': 9.5e-3,
             'gain': 2.3e-4, 'offset_bar': 0.11, 'x_cut_mm': 0.07, 'i_slope': 0.007,
             'i_at_500': 0.011, 'zero_bar': 0.1, 'sag_ohm': 1.6e-4},
}
SYSTEMATIC = {
    'ideal': {'t100_s': 6e-4, 'lo_s': 3.1e-3, 'hi_s': 5e-3, 'stroke_hz': 1e-3,
              'gain': 1e-4, 'offset_bar': 0.05, 'x_cut_mm': 0.028, 'i_slope': 0.005,
              'i_at_500': 0.01, 'zero_bar': 0.1, 'sag_ohm': 1e-4},
    'pack': {'t100_s': 2.5e-3, 'lo_s': 1e-3, 'hi_s': 6.1e-3, 'stroke_hz': 1e-3,
             'gain': 1e-4, 'offset_bar': 0.15, 'x_cut_mm': 0.034, 'i_slope': 0.005,
             'i_at_500': 0.007, 'zero_bar': 0.1, 'sag_ohm': 1e-4},
}


@dataclasses.dataclass(frozen=True)
class Cause:
    """One cause: its fault (or the connector), healthy value, model grid and band."""

    key: str
    label: str
    unit: str
    healthy: float                # None: the tool's own (the air fraction)
    grid: tuple                   # magnitudes the full model is run at (with healthy)
    band: tuple                   # healthy (low or None, high or None)
    fault: str = ''               # model.faults UNIT:MODE, the magnitude appended
    wear: bool = True             # False: not a part failing (the connector)
    pack_only: bool = False       # visible only with a pack in the loop

    @property
    def secant(self):
        """Return the first grid point past healthy: the column is the secant to it."""
        return self.grid[1]


CAUSES = (
    Cause('leakage', 'leakage', 'x', 1.0, (1.0, 1.5, 2.0, 3.0, 5.0, 8.0), (None, 1.5),
          'piston_seal:blowby'),
    Cause('check_valve', 'check valve', 'mm^2', 0.0, (0.0, 0.001, 0.002, 0.004, 0.008),
          (None, 0.001), 'outlet_valve:wear'),
    Cause('air', 'air', 'fraction', None, (0.01, 0.02, 0.03, 0.05, 0.08), (None, 0.02),
          'oil:air'),
    Cause('resistance', 'motor resistance', 'x', 1.0, (1.0, 1.2, 1.5, 2.0, 2.5), (None, 1.3),
          'motor:winding'),
    Cause('sensor_offset', 'pressure-sensor offset', 'bar', 0.0, (0.0, 10.0, 30.0, -20.0),
          (-5.0, 5.0), 'sensor:offset'),
    Cause('sensor_scale', 'pressure-sensor scale', 'x', 1.0, (1.0, 1.04, 1.08, 1.12, 0.95),
          (0.98, 1.02), 'sensor:scale'),
    Cause('weak_cell', 'weak cell', 'x', 1.0, (1.0, 1.3, 1.6, 2.0), (None, 1.4),
          'cell1:resistance', pack_only=True),
    Cause('connector', 'connector', 'mm', 0.0, (0.0, 0.5, 1.0, -0.5, -1.0),
          (-CONNECTOR_BAND_MM, CONNECTOR_BAND_MM), wear=False),
)
BY_KEY = {c.key: c for c in CAUSES}


def _smooth(t, v, width_s):
    """Return the moving average over ``width_s`` of a uniformly sampled series."""
    if t.size < 3:
        return v
    dt = float(np.median(np.diff(t)))
    n = max(1, int(round(width_s / dt)))
    k = np.ones(n) / n
    return np.convolve(v, k, mode='same')


def signature(crimp, curve_x, curve_p, cutoff_pa):
    """
    Return the features of one crimp (dict, FEATURES; nan where it cannot give one).

    ``curve_x``, ``curve_p``: the twin's true pressure against the ram position;
    ``cutoff_pa``: the set point (the cutoff is found at it less CUTOFF_MARGIN_PA).
    """
    out = dict.fromkeys(FEATURES, math.nan)
    t, p = crimp.pressure
    rest = t < -0.05
    if np.any(rest):
        z = float(np.median(p[rest])) / BAR
        out['zero_bar'] = z if z > ZERO_FLOOR_BAR else math.nan
    i_cut = cr.first_at_or_above(t, p, cutoff_pa - cr.CUTOFF_MARGIN_PA, 0.0)
    if i_cut is None:
        return out
    cut = float(t[i_cut])
    # the pressure rises in a staircase, a step per pump stroke: crossing times taken
    # on it jump with the stroke's phase, so they are taken on its average over strokes
    ps = _smooth(t, p, CROSSING_AVG_S)
    t100 = cr.crossing_time(t, ps, cr.PULSE_FROM_PA)
    tsp = cr.crossing_time(t, ps, SPLIT_PA)
    out.update(t100_s=t100, lo_s=tsp - t100, hi_s=cut - tsp)
    if crimp.current is not None and crimp.current[0].size > 8:
        tc, ic = crimp.current
        out['stroke_hz'] = cr.stroke_rate(tc, ic, t100, cut)[0]
        avg = _smooth(tc, ic, CURRENT_AVG_S)
        sel = (tc >= t100 + CURRENT_AVG_S) & (tc <= cut - CURRENT_AVG_S)
        if np.count_nonzero(sel) > 10:
            pa = np.interp(tc[sel], t, p) / BAR
            slope, icpt = np.polyfit(pa, avg[sel], 1)
            out['i_slope'] = float(slope) * 100.0       # A per 100 bar
            out['i_at_500'] = float(icpt + slope * 500.0)
        if crimp.voltage is not None:
            tv, v = crimp.voltage
            sel = (tc >= 0.2) & (tc <= cut)
            if np.count_nonzero(sel) > 10 and tv.size > 2:
                vi = np.interp(tc[sel], tv, v)
                out['sag_ohm'] = -float(np.polyfit(avg[sel], vi, 1)[0])
    if crimp.ram is not None:
        tx, x = crimp.ram
        out['x_cut_mm'] = float(np.interp(cut, tx, x)) * 1e3
        sel = (t >= 0.0) & (t <= cut) & (p >= FIT_FROM_PA)
        if np.count_nonzero(sel) > 10:
            xs = np.interp(t[sel], tx, x)
            pt = np.interp(xs, curve_x, curve_p) / BAR
            gain, off = np.polyfit(pt, p[sel] / BAR, 1)
            out['gain'], out['offset_bar'] = float(gain), float(off)
    return out


def stuck_sensor(crimp, cutoff_pa):
    """
    Return a sentence if the pressure stood still while the motor ran loaded, else ''.

    A crimp that never reached its cutoff, whose recorded pressure over the held
    trigger moved less than 1 bar while the motor current was above PULSE_MIN_A for
    more than a second: the tool worked against something the sensor did not see.
    """
    t, p = crimp.pressure
    held = t >= 0.0
    if np.count_nonzero(held) < 10:
        return ''
    if cr.first_at_or_above(t, p, cutoff_pa - cr.CUTOFF_MARGIN_PA, 0.0) is not None:
        return ''
    if crimp.current is None or not crimp.current[0].size:
        return ''
    tc, ic = crimp.current
    avg = _smooth(tc, ic, CURRENT_AVG_S)
    loaded = (tc >= 0.0) & (avg > cr.PULSE_MIN_A)
    dt = float(np.median(np.diff(tc))) if tc.size > 1 else 0.0
    if np.count_nonzero(loaded) * dt < 1.0 or np.ptp(p[held]) >= 1.0 * BAR:
        return ''
    return ('pressure sensor stuck at %.1f bar: the reading moved %.2f bar while the motor '
            'ran loaded for %.1f s (%.1f A mean)' % (float(np.median(p[held])) / BAR,
                                                     float(np.ptp(p[held])) / BAR,
                                                     np.count_nonzero(loaded) * dt,
                                                     float(np.mean(avg[loaded]))))


@dataclasses.dataclass
class Estimate:
    """One cause fitted to the window (with the connector)."""

    key: str
    label: str
    unit: str
    value: float
    ci95: tuple
    chi2: float
    outside_band: bool


@dataclasses.dataclass
class Diagnosis:
    """What the diagnosis says after one crimp."""

    status: str                   # 'ok', 'alarm', 'notice' (connector) or 'unused'
    message: str
    causes: list                  # labels named (one, several: not separable, none)
    estimates: list               # Estimate per cause
    connector_mm: tuple           # (value, low, high) of the contact shift, or None
    chi2_healthy: float
    crimps_in_window: int
    features: dict

    @property
    def connector_differs(self):
        """Tell if the connector's shift is credibly beyond +-CONNECTOR_BAND_MM."""
        c = self.connector_mm
        return c is not None and (c[1] > CONNECTOR_BAND_MM or c[2] < -CONNECTOR_BAND_MM)

    def as_dict(self):
        return dataclasses.asdict(self)


class Diagnoser:
    """Sensitivity matrix from the full model, per-window least squares: module docstring."""

    def __init__(self, tool, connector, *, voltage_v=None, battery=None, thermal=None,
                 share_ohm=0.0, window=WINDOW, rtol=None):
        self.tool, self.connector, self.battery = tool, connector, battery
        self.window, self.rtol = int(window), rtol
        self.share_ohm = float(share_ohm)
        self._thermal = thermal
        source = 'ideal' if battery is None else 'pack'
        self.noise = np.array([NOISE[source][f] for f in FEATURES])
        self.systematic = np.array([SYSTEMATIC[source][f] for f in FEATURES])
        self.voltage_v = (tool.battery.nominal_voltage_v if voltage_v is None
                          else float(voltage_v))
        self._simulate, self._schedule = simulate, InputSchedule
        self.cutoff_pa = tool.electronics.cutoff_pressure_pa
        res, crimp = self._run(tool, ())
        t = res.t - cr_lead()
        i = cr.first_at_or_above(t, crimp.pressure[1], self.cutoff_pa - cr.CUTOFF_MARGIN_PA)
        if i is None:
            raise ValueError('the baseline twin never reaches its cutoff: nothing to '
                             'diagnose against')
        self.curve_x, self.curve_p = cr.pressure_curve(t, res.x[:, S.X_RAM],
                                                       res.x[:, S.P_CYL], float(t[i]))
        self.f0 = self._features(crimp)
        self.causes = tuple(c for c in CAUSES if battery is not None or not c.pack_only)
        self.columns, self.curves = {}, {}
        for c in self.causes:
            h = self._healthy(c)
            pts = {h: self.f0}
            for m in c.grid[1:]:
                f = self._features(self._run(*self._perturbed(c, m))[1])
                # a magnitude at which the twin does not reach its cutoff gives no
                # signature: the curve ends before it
                if np.all(np.isfinite(f[np.isfinite(self.f0)])):
                    pts[m] = f
            if len(pts) < 2:
                raise ValueError('%s: the twin reaches no cutoff at any magnitude of the '
                                 'grid %s' % (c.label, c.grid))
            ms = np.array(sorted(pts))
            self.curves[c.key] = (ms, np.array([pts[m] for m in ms]))
            first = ms[ms != h][np.argmin(np.abs(ms[ms != h] - h))]
            self.columns[c.key] = (pts[first] - self.f0) / (first - h)
        # the voltage, a known input with an ideal source: f0 on a grid of voltages over
        # the pack's range, piecewise linear between them
        self.v_grid = np.array([self.voltage_v])
        self.f_v = self.f0[None, :]
        if battery is None:
            top = tool.battery.max_voltage_v
            vs = sorted({min(top, self.voltage_v + dv) for dv in VOLTAGE_STEPS_V})
            fs = {v: (self.f0 if v == self.voltage_v
                      else self._features(self._run(tool, (), v)[1])) for v in vs}
            self.v_grid = np.array(vs)
            self.f_v = np.array([fs[v] for v in vs])
        self.used = np.array([math.isfinite(v) for v in self.f0])
        if battery is None:
            self.used &= np.array([f != 'sag_ohm' for f in FEATURES])
        self.scale = np.hypot(self.noise, self.systematic)    # one crimp's
        self.reset()

    def reset(self):
        """Forget the window (the baseline reset)."""
        self.residuals = []
        self.count = 0

    @property
    def thermal(self):
        if self._thermal is None:
            self._thermal = load_thermal()
        return self._thermal

    def _healthy(self, cause):
        return self.tool.fluid.air_fraction if cause.key == 'air' else cause.healthy

    def healthy_value(self, key):
        """Return the healthy value of cause ``key`` in its unit."""
        return self._healthy(BY_KEY[key])

    def _perturbed(self, cause, magnitude):
        """Return (tool, faults) of the baseline with ``cause`` at ``magnitude``."""
        if cause.key == 'connector':
            ld = self.tool.connectors[self.connector]
            moved = dataclasses.replace(ld, contact_position_m=ld.contact_position_m
                                        + magnitude * 1e-3)
            conns = dict(self.tool.connectors, **{self.connector: moved})
            return dataclasses.replace(self.tool, connectors=conns), ()
        return self.tool, (parse('%s:%.10g' % (cause.fault, magnitude)),)

    def curve(self, key, m):
        """
        Return the change of the features with cause ``key`` at magnitudes ``m``.

        Piecewise linear between the full model's grid points, extended linearly
        beyond its ends; shape (len(m), len(FEATURES)).
        """
        ms, fs = self.curves[key]
        m = np.atleast_1d(np.asarray(m, dtype=float))
        out = np.empty((m.size, fs.shape[1]))
        for j in range(fs.shape[1]):
            y = fs[:, j] - self.f0[j]
            v = np.interp(m, ms, y)
            lo, hi = m < ms[0], m > ms[-1]
            v[lo] = y[0] + (m[lo] - ms[0]) * (y[1] - y[0]) / (ms[1] - ms[0])
            v[hi] = y[-1] + (m[hi] - ms[-1]) * (y[-1] - y[-2]) / (ms[-1] - ms[-2])
            out[:, j] = v
        return out

    def _run(self, tool, faults, voltage_v=None):
        """Run the full model (press at the lead, held to the cutoff): (result, Crimp)."""
        v = self.voltage_v if voltage_v is None else voltage_v
        lead = cr_lead()
        sched = self._schedule(np.array([0.0, lead]), np.array([0.0, 1.0]),
                               np.array([v, v]), np.zeros(2))
        kw = {} if self.rtol is None else {'rtol': self.rtol, 'atol_scale': self.rtol}
        res = self._simulate(tool, self.connector, sched, lead + tool.solver.time_limit_s,
                             stop_after_cutoff=cr.SETTLE_S, battery=self.battery,
                             faults=faults, **kw)
        view = sensor_view(res.prm, res.t)
        reading = np.where(view['stuck'] > 0.5, view['stuck_pa'],
                           res.x[:, S.P_CYL] * (1.0 + view['gain']) + view['offset_pa'])
        t = res.t - lead
        crimp = cr.Crimp(press_ns=0, source='twin', trigger=(t, res.trigger > 0.5),
                         pressure=(t, np.maximum(reading, 0.0)), ram=(t, res.x[:, S.X_RAM]),
                         current=(t, res.y[:, Y.CURRENT]),
                         voltage=(t, res.voltage_v) if self.battery is not None else None,
                         constant_voltage_v=v)
        return res, crimp

    def _features(self, crimp):
        """Return the twin's features; its zero is exact (not censored: 0 at rest)."""
        f = signature(crimp, self.curve_x, self.curve_p, self.cutoff_pa)
        if math.isnan(f['zero_bar']):
            t, p = crimp.pressure
            f['zero_bar'] = float(np.median(p[t < -0.05])) / BAR
        return np.array([f[k] for k in FEATURES])

    def identifiability(self):
        """Return {(a, b): cosine} of the weighted columns of every pair of causes."""
        keys = [c.key for c in self.causes]
        cols = {k: np.where(self.used, self.columns[k], 0.0) / self.scale for k in keys}
        cols = {k: np.nan_to_num(v) for k, v in cols.items()}
        out = {}
        for i, a in enumerate(keys):
            for b in keys[i + 1:]:
                na, nb = np.linalg.norm(cols[a]), np.linalg.norm(cols[b])
                out[(a, b)] = float(cols[a] @ cols[b] / (na * nb)) if na and nb else 0.0
        return out

    def expected(self, voltage_v, winding_c=None, oil_c=None):
        """Return the features the twin expects of a healthy tool in these conditions."""
        v = float(voltage_v) if self.battery is None else self.voltage_v
        f = np.array([_interp_linear(v, self.v_grid, self.f_v[:, j])
                      for j in range(len(FEATURES))])
        if winding_c is not None or oil_c is not None:
            from ..model.thermal import adjusted
            th = self.thermal
            w = th.motor.calibration_temperature_c if winding_c is None else winding_c
            o = th.oil.calibration_temperature_c if oil_c is None else oil_c
            hot = adjusted(self.tool, th, w, o, self.share_ohm)
            if self.battery is None:    # the lumped fit: the winding fault scales it all
                rf = hot.motor.resistance_ohm / self.tool.motor.resistance_ohm
            else:                       # the pack replaces the share: copper alone
                m = th.motor
                rf = 1.0 + m.resistance_coefficient_per_k * (w - m.calibration_temperature_c)
            lf = (hot.pump.leakage_conductance_per_circumference_m2_per_pa_s
                  / self.tool.pump.leakage_conductance_per_circumference_m2_per_pa_s)
            f = f + self.columns['resistance'] * (rf - 1.0) + self.columns['leakage'] * (
                lf - 1.0)
        return f

    def process(self, crimp, voltage_v):
        """
        Take one crimp (its mean voltage given); return the Diagnosis after it.

        A sensor fault is in the tool's own reading: where the crimp has it beside the
        cylinder pressure (``Crimp.sensor``: the node publishes both), it is read.
        """
        self.count += 1
        if crimp.sensor is not None:
            crimp = dataclasses.replace(crimp, pressure=crimp.sensor)
        stuck = stuck_sensor(crimp, self.cutoff_pa)
        feats = signature(crimp, self.curve_x, self.curve_p, self.cutoff_pa)
        z = np.array([feats[k] for k in FEATURES])
        if stuck:
            return Diagnosis('alarm', stuck, ['pressure sensor'], [], None, math.nan,
                             len(self.residuals), feats)
        if not math.isfinite(feats['hi_s']):
            return Diagnosis('unused', 'no cutoff: the crimp gives no signature', [], [],
                             None, math.nan, len(self.residuals), feats)
        # a zero censored at the converter's floor is nan: left out of the window
        r = z - self.expected(voltage_v, crimp.winding_c, crimp.oil_c)
        self.residuals.append(r)
        self.residuals = self.residuals[-self.window:]
        return self._decide(feats)

    def _profile(self, key, r, ok, base2):
        """Fit cause ``key`` alone: (estimate, chi-square, (low, high) distances at 95 %)."""
        ms = self.curves[key][0]
        span = ms.max() - ms.min()
        m = np.linspace(ms.min() - 0.5 * span, ms.max() + 0.5 * span, SCAN)
        change = self.curve(key, m)[:, ok]
        w = 1.0 / np.sqrt(base2[None, :] + (MODEL_ERROR * change) ** 2)
        d = (r[ok][None, :] - change) * w
        prof = np.einsum('ij,ij->i', d, d)
        i = int(np.argmin(prof))
        chi2 = float(prof[i])
        birge2 = max(1.0, chi2 / max(int(ok.sum()) - 1, 1))
        inside = np.flatnonzero(prof <= chi2 + Z95 ** 2 * birge2)
        return float(m[i]), chi2, (float(m[i] - m[inside[0]]), float(m[inside[-1]] - m[i]))

    def _decide(self, feats):
        R = np.array(self.residuals)
        n = R.shape[0]
        ok = self.used & np.all(np.isfinite(R), axis=0)
        for k in self.columns:
            ok &= np.isfinite(self.columns[k])
        r = R.mean(axis=0)
        dof = int(ok.sum())
        base2 = self.noise[ok] ** 2 / n + self.systematic[ok] ** 2
        # the connector is not small (a different connector is millimetres): on its own
        # curve, scanned on a grid with a linear correction about each grid point
        dc = np.linspace(-CONNECTOR_SCAN_MM, CONNECTOR_SCAN_MM, CONNECTOR_POINTS)
        cg = self.curve('connector', dc)[:, ok]                    # (G, F)
        slope = np.gradient(cg, dc, axis=0)
        conn0, chi2_0, sd0 = self._profile('connector', r, ok, base2)
        ests, shifts = [], {}
        for c in self.causes:
            if c.key == 'connector':
                continue
            ms = self.curves[c.key][0]
            span = ms[-1] - ms[0]
            m = np.linspace(ms[0] - 0.5 * span, ms[-1] + 0.5 * span, SCAN)
            change = self.curve(c.key, m)[:, ok]                   # (M, F)
            # chi-square over (connector, magnitude); the model's own error grows with
            # the change it predicts
            w = 1.0 / np.sqrt(base2[None, None, :] + (MODEL_ERROR * change[None]) ** 2
                              + (MODEL_ERROR * cg[:, None, :]) ** 2)   # (G, M, F)
            d = (r[ok][None, None, :] - change[None] - cg[:, None, :]) * w
            sc = slope[:, None, :] * w
            ss = np.einsum('gmf,gmf->gm', sc, sc)
            ds = np.einsum('gmf,gmf->gm', d, sc)
            step = dc[1] - dc[0]
            t = np.clip(ds / ss, -step, step)
            prof2 = np.einsum('gmf,gmf->gm', d, d) - 2.0 * t * ds + t * t * ss
            g = np.argmin(prof2, axis=0)
            prof = prof2[g, np.arange(m.size)]
            i = int(np.argmin(prof))
            chi2 = float(prof[i])
            birge2 = max(1.0, chi2 / max(dof - 2, 1))
            inside = np.flatnonzero(prof <= chi2 + Z95 ** 2 * birge2)
            lo, hi = float(m[inside[0]]), float(m[inside[-1]])
            low, high = c.band
            outside = (high is not None and lo > high) or (low is not None and hi < low)
            ests.append(Estimate(c.key, c.label, c.unit, float(m[i]), (lo, hi), chi2,
                                 bool(outside)))
            shift = dc + t[:, i]
            near = np.flatnonzero(prof2[:, i] <= chi2 + Z95 ** 2 * birge2)
            shifts[c.key] = (float(shift[g[i]]), float(shift[near].min()),
                             float(shift[near].max()))
        best = min(ests, key=lambda e: e.chi2)
        from scipy.stats import chi2 as chi2_dist  # (deferred: scipy.stats takes seconds)
        bad_fit = best.chi2 > chi2_dist.ppf(0.999, max(dof - 2, 1))
        detected = chi2_0 - best.chi2 > DETECT_CHI2
        conn = shifts[best.key] if detected else (conn0, conn0 - sd0[0], conn0 + sd0[1])
        same = [e for e in ests if e.chi2 <= best.chi2 + SEPARABLE_CHI2]
        status, causes, message = 'ok', [], 'healthy: no cause credibly outside its band'
        if best.outside_band and detected and bad_fit:
            status = 'alarm'
            message = ('a fault no single cause explains (chi-square %.0f for %d features; '
                       'the nearest, %s, fits no better than that): not named'
                       % (best.chi2, dof, best.label))
        elif best.outside_band and detected:
            status, causes = 'alarm', [e.label for e in same]
            parts = '; '.join('%s %s' % (e.label, _interval(e)) for e in same)
            if len(same) == 1:
                message = '%s: %s' % (best.label, _interval(best))
            else:
                message = '%s: not separable from these crimps (%s)' % (
                    ' or '.join(e.label for e in same), parts)
        out = Diagnosis(status, message, causes, ests, conn, chi2_0, n, feats)
        if out.connector_differs:
            note = ("connector: dies touch %+.2f mm [%+.2f, %+.2f] from %s's: a different "
                    'connector, not wear' % (conn[0], conn[1], conn[2], self.connector))
            if status == 'ok':
                status, message = 'notice', note
            else:
                message += '; ' + note
        return Diagnosis(status, message, causes, ests, conn, chi2_0, n, feats)


def _interp_linear(x, xs, ys):
    """Return ys at x, piecewise linear, extended linearly beyond the ends."""
    if xs.size == 1:
        return float(ys[0])
    if x < xs[0]:
        return float(ys[0] + (x - xs[0]) * (ys[1] - ys[0]) / (xs[1] - xs[0]))
    if x > xs[-1]:
        return float(ys[-1] + (x - xs[-1]) * (ys[-1] - ys[-2]) / (xs[-1] - xs[-2]))
    return float(np.interp(x, xs, ys))


def cr_lead():
    """Return the lead of a twin run before its press [s] (the monitor's)."""
    return 0.5


def _interval(e):
    if e.unit == 'fraction':
        return '%.1f %% [%.1f, %.1f]' % (100 * e.value, 100 * e.ci95[0], 100 * e.ci95[1])
    return '%.3g %s [%.3g, %.3g]' % (e.value, e.unit, e.ci95[0], e.ci95[1])


def diagnoser_for(monitor, pack=None):
    """
    Return a Diagnoser for ``monitor``'s tool, connector and reference voltage.

    ``pack`` (a pack name or file, as ``--pack``): the bags' voltage is that pack's
    terminal voltage, and the weak cell is among the causes.
    """
    battery = None
    if pack:
        battery = load_pack(pack)
    return Diagnoser(monitor.tool, monitor.connector, voltage_v=monitor.reference_voltage_v,
                     battery=battery, thermal=monitor._thermal,
                     share_ohm=monitor.copper_share_ohm)
