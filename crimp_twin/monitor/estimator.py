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
The wear state: what a crimp pins, carried from crimp to crimp by a Kalman filter.

State.  The wear parameters (``WEAR``) as log multipliers of their baseline values,
theta_i = ln(value / baseline), each with a drift rate d_i per crimp: a local linear trend
(x = [theta, d], theta_k+1 = theta_k + d_k + w, d_k+1 = d_k + u) whose level noise w is
random-walk wear (sudden small changes) and whose rate noise u lets the drift itself
change.  Both standard deviations per crimp are documented settings of each parameter.
Multipliers, not values, so one filter serves any baseline; logs, so a doubling weighs the
same at every level.

Measurement.  A crimp that reached the cutoff gives two features (``crimps.features``):
the time from 100 bar to the cutoff and the mean pump stroke rate over it.  The reduced
model (``model.reduced``, the pump averaged per revolution, milliseconds a crimp) predicts
their changes with the wear; the full model, run once at the baseline, sets their level:
h(theta, V) = h_reduced(theta, V) - h_reduced(0, V_ref) + h_full(0, V_ref).  The leakage
lengthens the press but barely moves the stroke rate (the motor sees the same torque);
the resistance slows the motor, so both move (docs/monitor.md has the sensitivities).
That is why these two parameters are tracked together: the two features separate them.
The eccentric and the air fraction also move both features (docs/calibrate_bag.md: pinned
alone, not together); a change in them is read as a mixture of the two tracked ones.

Update.  An iterated extended Kalman filter: linearised at the prediction with forward
differences of the reduced model, relinearised at the estimate while that moves (a step
change is not small).  A crimp whose innovation is beyond the GATE (chi-square, 99.9 %) is
not used (one noisy or odd crimp cannot move the state); GATE_RUN such crimps in a row are
a step change, and the filter then restarts the level from its prior around the
prediction and uses the crimp.

Alarm.  A parameter is in alarm when its 95 % interval lies wholly outside its healthy
band (``band``); the crimp at which that first happened is reported, and the alarm holds
until the baseline is reset.  Crimps left: the crimps until the parameter reaches the
value at which the reduced model no longer reaches the cutoff within the tool's time
limit (the rated force is unreachable), at the filtered drift rate, when that rate is
credibly positive (its 95 % interval above zero).
"""

import dataclasses
import math

import numpy as np

from ..model.reduced import run_crimp_reduced
from ..model.thermal import adjusted

Z95 = 1.959964
GATE = {1: 10.83, 2: 13.82}   # chi-square 99.9 % for 1 and 2 features
GATE_RUN = 3
FEATURES = ('press_s', 'stroke_hz')
# Crimp-to-crimp scatter of each feature (relative, 1 sigma).  Through the emulated
# instruments of scripts/make_reference_bag.py an unchanged tool scatters by 0.055 % in
# the press time and 0.002 % in the stroke rate (60 crimps, bench/monitor_bench.py); the
# settings allow four and fifty times that, for what a real tool adds (the connector's
# own scatter, oil temperature, the battery) and for the reduced model's error in the
# changes it predicts.
FEATURE_SIGMA = {'press_s': 2e-3, 'stroke_hz': 1e-3}
FD_STEP = 0.02                # forward-difference step in theta
ITERATIONS = 5                # iterated EKF: at most this many linearisations
ITERATE_BELOW = 0.01          # ... until a step in theta is below this


@dataclasses.dataclass(frozen=True)
class WearParameter:
    """One tracked parameter: its dotted key, healthy band and wear-rate settings."""

    key: str
    label: str
    band: tuple             # healthy multipliers (low or None, high or None)
    level_sigma: float      # random-walk wear per crimp, in ln(multiplier)
    rate_sigma: float       # change of the drift rate per crimp, in ln(multiplier)/crimp
    prior_sigma: float      # the baseline's own uncertainty, in ln(multiplier)
    basis: str


WEAR = (
    WearParameter('pump.leakage_conductance_per_circumference_m2_per_pa_s', 'leakage',
                  (None, 1.5), 0.01, 0.002, 0.05,
                  'worn piston seal or bore: the issue names 1.5 x the calibrated value as '
                  'the service limit; the crimp lengthens about 2 % per 1.5 x'),
    WearParameter('motor.resistance_ohm', 'resistance', (None, 1.3), 0.01, 0.002, 0.05,
                  'field-circuit resistance (winding, brushes, switches, pack): 1.3 x is an '
                  'aged pack or worn brushes; the motor then slows 3 % per 1.2 x'),
)


def with_multipliers(tool, keys, multipliers):
    """Return ``tool`` with each dotted ``keys`` entry scaled by its multiplier."""
    for key, m in zip(keys, multipliers):
        section, field = key.split('.', 1)
        sub = getattr(tool, section)
        tool = dataclasses.replace(tool, **{section: dataclasses.replace(
            sub, **{field: getattr(sub, field) * float(m)})})
    return tool


@dataclasses.dataclass(frozen=True)
class Known:
    """
    What a crimp's model takes as known: the voltage and, where recorded, temperatures.

    ``float(known)`` is the voltage, so a bare voltage serves wherever a Known does.
    """

    voltage_v: float
    winding_c: float = None
    oil_c: float = None
    thermal: object = None        # model.thermal.ThermalParams, None: no temperatures
    share_ohm: float = 0.0        # the part of motor.resistance_ohm that is not copper

    def __float__(self):
        return float(self.voltage_v)


class ReducedFeatures:
    """h_reduced(theta, V): the features of a crimp from the reduced model."""

    def __init__(self, tool, connector, keys, pulse_from_pa):
        self.tool, self.connector, self.keys = tool, connector, tuple(keys)
        self.pulse_from_pa = float(pulse_from_pa)
        self.evaluations = 0

    def at(self, theta, known):
        """
        Return the tool at ln multipliers ``theta`` and the ``known`` temperatures.

        ``known`` is a Known (or a bare voltage: the tool at its calibration
        temperatures).  The multipliers are wear at the calibration's temperatures;
        the recorded winding and oil temperatures then act on that tool by the laws of
        the charge (``thermal.adjusted``: copper on the motor's own resistance, Walther's
        viscosity on the leakage and the piston's damping).
        """
        tool = with_multipliers(self.tool, self.keys, np.exp(theta))
        if isinstance(known, Known) and known.thermal is not None:
            th = known.thermal
            tool = adjusted(tool, th,
                            th.motor.calibration_temperature_c if known.winding_c is None
                            else known.winding_c,
                            th.oil.calibration_temperature_c if known.oil_c is None
                            else known.oil_c, known.share_ohm)
        return tool

    def __call__(self, theta, known):
        tool = self.at(theta, known)
        voltage_v = float(known)
        full = run_crimp_reduced(tool, self.connector, voltage_v=voltage_v)
        early = run_crimp_reduced(tool, self.connector, voltage_v=voltage_v,
                                  cutoff_pressure_pa=self.pulse_from_pa)
        self.evaluations += 2
        if not (full.completed and early.completed):
            return np.full(len(FEATURES), np.nan)
        span = full.crimp_time_s - early.crimp_time_s
        turns = (full.mean_motor_speed_rad_s * full.crimp_time_s
                 - early.mean_motor_speed_rad_s * early.crimp_time_s)
        return np.array([span, turns / span / tool.gear.ratio / (2.0 * math.pi)])

    def completes(self, theta, known):
        """Tell if the reduced model reaches the cutoff within the tool's time limit."""
        tool = self.at(theta, known)
        self.evaluations += 1
        return run_crimp_reduced(tool, self.connector, voltage_v=float(known)).completed


def critical_theta(model, i, voltage_v, hi=math.log(1000.0), iterations=14):
    """Return the ln multiplier of parameter ``i`` that makes the cutoff unreachable (or inf)."""
    n = len(model.keys)
    theta = np.zeros(n)
    theta[i] = hi
    if model.completes(theta, voltage_v):
        return math.inf
    lo = 0.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        theta[i] = mid
        if model.completes(theta, voltage_v):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclasses.dataclass
class Update:
    """What one crimp did to the filter."""

    used: bool
    outlier: bool
    restarted: bool
    mahalanobis2: float
    features_used: tuple
    residual: dict          # feature -> measured - predicted (relative)


class TrendFilter:
    """Local linear trend Kalman filter on ln multipliers (see the module docstring)."""

    def __init__(self, params, feature_sigma=None):
        self.params = tuple(params)
        self.sigma = dict(FEATURE_SIGMA, **(feature_sigma or {}))
        self.reset()

    def reset(self):
        n = len(self.params)
        self.x = np.zeros(2 * n)
        self.P = np.diag([p.prior_sigma ** 2 for p in self.params]
                         + [(10.0 * p.rate_sigma) ** 2 for p in self.params])
        self.rejected_run = 0
        self.crimps = 0

    @property
    def n(self):
        return len(self.params)

    def _transition(self):
        n = self.n
        F = np.eye(2 * n)
        F[:n, n:] = np.eye(n)
        Q = np.diag([p.level_sigma ** 2 for p in self.params]
                    + [p.rate_sigma ** 2 for p in self.params])
        return F, Q

    def predict(self):
        F, Q = self._transition()
        self.x = F @ self.x
        self.P = F @ self.P @ F.T + Q
        self.crimps += 1

    def update(self, z, h, voltage_v):
        """
        Use the measured features ``z`` (dict) with the model ``h(theta, V)``.

        Features that are missing (nan) are left out; with none left the crimp only
        advanced the prediction.
        """
        names = tuple(f for f in FEATURES if math.isfinite(z.get(f, math.nan)))
        if not names:
            return Update(False, False, False, math.nan, (), {})
        idx = [FEATURES.index(f) for f in names]
        zm = np.array([z[f] for f in names])
        R = np.diag([self.sigma[f] ** 2 for f in names])
        n = self.n
        x_prior = self.x.copy()
        lin = self._linearise(h, x_prior, idx, voltage_v)
        if lin is None:
            return Update(False, False, False, math.nan, names, {})
        h0, H, scale = lin
        nu = (zm - h0) / scale
        S = H @ self.P @ H.T + R
        d2 = float(nu @ np.linalg.solve(S, nu))
        residual = {f: float(v) for f, v in zip(names, nu)}
        restarted = False
        if d2 > GATE[len(idx)]:
            self.rejected_run += 1
            if self.rejected_run < GATE_RUN:
                return Update(False, True, False, d2, names, residual)
            # a step change: restart the level from its prior around the prediction and
            # the rate from zero (a step is no drift)
            fresh = TrendFilter(self.params, self.sigma)
            for i in range(n):
                self.P[i, :] = self.P[:, i] = 0.0
                self.P[n + i, :] = self.P[:, n + i] = 0.0
                self.P[i, i] = max(1.0, fresh.P[i, i])
                self.P[n + i, n + i] = fresh.P[n + i, n + i]
                x_prior[n + i] = 0.0
            restarted = True
        self.rejected_run = 0
        # iterated EKF: relinearise at the estimate until the step is small
        x = x_prior.copy()
        for _ in range(ITERATIONS):
            S = H @ self.P @ H.T + R
            K = self.P @ H.T @ np.linalg.inv(S)
            x_new = x_prior + K @ ((zm - h0) / scale - H @ (x_prior - x))
            step = float(np.max(np.abs(x_new[:n] - x[:n])))
            x = x_new
            if step < ITERATE_BELOW:
                break
            lin = self._linearise(h, x, idx, voltage_v)
            if lin is None:
                break
            h0, H, scale = lin
        I_KH = np.eye(2 * n) - K @ H
        self.x = x
        self.P = I_KH @ self.P @ I_KH.T + K @ R @ K.T
        return Update(True, d2 > GATE[len(idx)], restarted, d2, names, residual)

    def _linearise(self, h, x, idx, voltage_v):
        """Return (h, H, scale) at state x in relative units, or None off the model."""
        n = self.n
        theta = x[:n]
        h0 = h(theta, voltage_v)
        if not np.all(np.isfinite(h0[idx])):
            return None
        scale = np.abs(h0[idx])   # relative units: every feature weighs by its scatter
        H = np.zeros((len(idx), 2 * n))
        for j in range(n):
            step = np.zeros(n)
            step[j] = FD_STEP
            hj = h(theta + step, voltage_v)
            if not np.all(np.isfinite(hj[idx])):
                return None
            H[:, j] = (hj[idx] - h0[idx]) / FD_STEP / scale
        return h0[idx], H, scale

    def estimate(self, i):
        """(multiplier, 95 % low, 95 % high, rate [ln/crimp], rate sigma) of parameter i."""
        th, sd = self.x[i], math.sqrt(max(self.P[i, i], 0.0))
        j = self.n + i
        return (math.exp(th), math.exp(th - Z95 * sd), math.exp(th + Z95 * sd),
                float(self.x[j]), math.sqrt(max(self.P[j, j], 0.0)))
