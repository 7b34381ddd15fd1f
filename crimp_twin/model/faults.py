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
Faults as inputs: a named, bounded change to one part, with an onset and a ramp.

After PX4's ``failure <unit> <mode>``: a fault names a unit (the part), a mode (how it
fails) and a magnitude in the mode's own unit, bounded to a physical range; from its
onset it grows over its ramp (0: a step) to full size.  ``parse`` reads the one text
form every tool shares, ``UNIT:MODE[:MAGNITUDE[:ONSET_S[:RAMP_S]]]``; ``install``
writes faults into the packed parameters as a table of actions on the parameters of
the part where it is modelled (the sensor's gain, a seat's leak area, a cell's
capacity, ...), and the compiled driver calls ``apply`` at every electronics sample.
Nothing in the model branches on a fault: a healthy tool is a table of no actions, and
a fault is the same equations with other parameter values.

Times are model time, seconds from the start of a run.  The units, modes, ranges and
their basis are in ``UNITS`` and docs/faults.md.
"""

import dataclasses
import math
import re
from typing import Callable, Dict, Tuple

import numpy as np

from ._jit import kernel
from .params import ParamError
from .states import F, FA, FAULT_ACTION_SIZE, K, MAX_FAULT_ACTIONS, P, V

OP_ADD = 0     # target = base + level * value
OP_SCALE = 1   # target = base * (1 + level * (value - 1))
OP_SET = 2     # target = base + level * (value - base)
OP_RATE = 3    # target = base + value * (t - onset) after the onset (a drift)


class FaultError(ParamError):
    """A fault that cannot be injected: unknown unit or mode, or out of its range."""


@kernel
def level(t, onset, ramp):
    """Fraction of a fault in effect at time t: 0 before onset, 1 after its ramp."""
    if t < onset:
        return 0.0
    if ramp <= 0.0:
        return 1.0
    return min(1.0, (t - onset) / ramp)


@kernel
def apply(prm, t):
    """
    Set every fault target of the packed parameters ``prm`` to its value at time t [s].

    Each target is first restored to its healthy value, then the actions apply in table
    order, so that two faults on one parameter (an offset and a drift) add up.
    """
    n = int(prm[F.N_ACT])
    for a in range(n):
        r = F.ACT + a * FAULT_ACTION_SIZE
        prm[int(prm[r + FA.TARGET])] = prm[r + FA.BASE]
    for a in range(n):
        r = F.ACT + a * FAULT_ACTION_SIZE
        i = int(prm[r + FA.TARGET])
        op = int(prm[r + FA.OP])
        value = prm[r + FA.VALUE]
        onset = prm[r + FA.ONSET]
        if op == OP_RATE:
            if t > onset:
                prm[i] += value * (t - onset)
            continue
        lvl = level(t, onset, prm[r + FA.RAMP])
        if op == OP_ADD:
            prm[i] += lvl * value
        elif op == OP_SCALE:
            prm[i] *= 1.0 + lvl * (value - 1.0)
        else:
            prm[i] += lvl * (value - prm[i])


@dataclasses.dataclass(frozen=True)
class Mode:
    """One way a unit fails: its magnitude's unit, range and basis, and its actions."""

    description: str
    unit: str                  # unit of the magnitude as written ('' : no magnitude)
    low: float
    high: float
    basis: str                 # why the range is what it is
    actions: Callable          # (magnitude, cell) -> ((target, op, SI value), ...)
    step_only: bool = False    # a state (stuck, off) that cannot ramp


BAR = 1.0e5
MM2 = 1.0e-6


def _none(m, c):
    return ()


SENSOR = {
    'ok': Mode('healthy (an explicit label)', '', 0.0, 0.0, 'no change', _none),
    'off': Mode('no reading (open circuit): the cutoff never sees the pressure', '',
                0.0, 0.0, 'no magnitude',
                lambda m, c: ((F.SENS_OFF, OP_SET, 1.0),), step_only=True),
    'stuck': Mode('reads a fixed value from its onset', 'bar', 0.0, 700.0,
                  "a frozen reading lies within the sensor's range (the paper's 700 bar "
                  'sensor)',
                  lambda m, c: ((F.SENS_STUCK, OP_SET, 1.0),
                                (F.SENS_STUCK_PA, OP_SET, m * BAR)), step_only=True),
    'offset': Mode('a shifted zero', 'bar', -70.0, 70.0,
                   '+-10 % of the 700 bar range: a zero shifted further reads a tool at '
                   'rest outside any plausible reading, the electronics would flag it',
                   lambda m, c: ((F.SENS_OFFSET, OP_ADD, m * BAR),)),
    'drift': Mode('a zero that moves at a constant rate from its onset', 'bar/s',
                  -10.0, 10.0,
                  '10 bar/s moves the zero by the whole +-10 % offset range within one '
                  'crimp: faster is a failure, not a drift',
                  lambda m, c: ((F.SENS_OFFSET, OP_RATE, m * BAR),)),
    'noise': Mode('added Gaussian noise (standard deviation)', 'bar', 0.0, 35.0,
                  'up to 5 % of the 700 bar range (a loose connector or a failing '
                  'amplifier); more hides the cutoff in the noise',
                  lambda m, c: ((P.SENS_NOISE, OP_ADD, m * BAR),)),
    'scale': Mode('gain error: reads factor x the pressure', 'factor', 0.5, 1.5,
                  'a bridge arm or a reference voltage off by up to 50 %',
                  lambda m, c: ((F.SENS_GAIN, OP_ADD, m - 1.0),)),
}

# a valve stuck at an opening: 0 shut (no relief, no release) ... 1 fully open


def _valve(leak_target, stuck_target, open_target, full_area_mm2, name):
    return {
        'ok': Mode('healthy (an explicit label)', '', 0.0, 0.0, 'no change', _none),
        'leaking': Mode('a worn seat: leak area to the reservoir', 'mm^2', 0.0,
                        full_area_mm2,
                        "at most the %s's own full flow area, %g mm^2 (the seat worn "
                        'away)' % (name, full_area_mm2),
                        lambda m, c: ((leak_target, OP_ADD, m * MM2),)),
        'stuck': Mode('stuck at an opening whatever the pressure or the trigger',
                      'opening', 0.0, 1.0, '0 stuck shut ... 1 stuck fully open',
                      lambda m, c: ((stuck_target, OP_SET, 1.0),
                                    (open_target, OP_SET, m)), step_only=True),
    }


def _check_valve(block):
    return {
        'ok': Mode('healthy (an explicit label)', '', 0.0, 0.0, 'no change', _none),
        'wear': Mode("seat wear: leak area added to the seated ball's", 'mm^2', 0.0, 0.01,
                     '0.01 mm^2 is a 0.1 mm x 0.1 mm groove across the seat (the 2.4 mm '
                     'seat bore is 4.5 mm^2); the healthy seat leaks through 1e-5 mm^2',
                     lambda m, c: ((block + V.A_LEAK, OP_ADD, m * MM2),)),
    }


def _cell_target(off):
    return lambda m, c: ((P.PK + off + c, OP_SCALE, m),)


UNITS: Dict[str, Dict[str, Mode]] = {
    'sensor': SENSOR,
    'relief_valve': _valve(F.REL_LEAK, F.REL_STUCK, F.REL_STUCK_OPEN, 1.0, 'relief valve'),
    'return_valve': _valve(F.RET_LEAK, F.RET_STUCK, F.RET_STUCK_OPEN, 3.0, 'return valve'),
    'inlet_valve': _check_valve(P.VALVE_IN),
    'outlet_valve': _check_valve(P.VALVE_OUT),
    'piston_seal': {
        'ok': Mode('healthy (an explicit label)', '', 0.0, 0.0, 'no change', _none),
        'blowby': Mode('blow-by: the leakage conductance past the piston grows', 'factor',
                       1.0, 20.0,
                       'a worn seal passes up to 20x the fitted leakage: there the tool no '
                       'longer reaches its cutoff (docs/faults.md)',
                       lambda m, c: ((P.G_LEAK, OP_SCALE, m),)),
    },
    'oil': {
        'ok': Mode('healthy (an explicit label)', '', 0.0, 0.0, 'no change', _none),
        'air': Mode('air ingress: the entrained air fraction at atmospheric pressure '
                    'becomes this', 'fraction', 0.0, 0.10,
                    'the paper: 5-10 % entrained air is possible in such oil',
                    lambda m, c: ((P.ALPHA, OP_SET, m),)),
    },
    'motor': {
        'ok': Mode('healthy (an explicit label)', '', 0.0, 0.0, 'no change', _none),
        'winding': Mode("the winding's resistance grows by this factor", 'factor', 1.0, 3.0,
                        "copper's +0.393 %/K makes 1.3x a winding 75 K hotter; 3x is "
                        'beyond any insulation class (shorted or burnt turns)',
                        lambda m, c: ((P.R_F, OP_SCALE, m),)),
        'brush': Mode('brush or contact wear: resistance added in series', 'ohm', 0.0, 0.2,
                      "up to 0.2 ohm, about the fitted motor's own resistance: worn "
                      'brushes at 30 A drop 6 V more',
                      lambda m, c: ((P.R_F, OP_ADD, m),)),
    },
    'cell': {
        'ok': Mode('healthy (an explicit label)', '', 0.0, 0.0, 'no change', _none),
        'capacity': Mode('a weak cell: its capacity falls to this fraction', 'factor',
                         0.05, 1.0,
                         'down to 5 %, a dead cell; 0 is an open cell, which the series '
                         'string cannot carry',
                         _cell_target(K.CAP)),
        'resistance': Mode('a failing cell: its resistance (R0 and R1) grows by this '
                           'factor', 'factor', 1.0, 20.0,
                           'an aged cell has about 2x its new resistance; a failing tab '
                           'weld 10-20x',
                           _cell_target(K.RF)),
    },
    'trigger': {
        'ok': Mode('healthy (an explicit label)', '', 0.0, 0.0, 'no change', _none),
        'bounce': Mode('contact bounce: after each press the switch reads at random for '
                       'this long', 'ms', 0.0, 50.0,
                       'switch contacts bounce for 1-20 ms; 50 ms is a worn switch',
                       lambda m, c: ((F.TRIG_BOUNCE, OP_SET, m * 1.0e-3),),
                       step_only=True),
    },
}

MAX_ONSET_S = 600.0   # the longest run simulate allows (simulate.MAX_T_END_S)
_CELL = re.compile(r'^cell(\d+)$')


@dataclasses.dataclass(frozen=True)
class Fault:
    """One fault: unit, mode, magnitude (in the mode's unit), onset and ramp [s]."""

    unit: str
    mode: str
    magnitude: float = 0.0
    onset_s: float = 0.0
    ramp_s: float = 0.0
    cell: int = -1        # zero-based cell for the 'cell' unit, else -1

    def __post_init__(self):
        """Check the fault against its unit's and mode's ranges (FaultError)."""
        mode = _mode(self.unit, self.mode)
        where = '%s:%s' % (self.name, self.mode)
        for field, value in (('magnitude', self.magnitude), ('onset_s', self.onset_s),
                             ('ramp_s', self.ramp_s)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise FaultError('%s: %s must be a finite number, got %r'
                                 % (where, field, value))
        if not mode.unit and self.magnitude != 0.0:
            raise FaultError('%s: magnitude: this mode takes none, got %r'
                             % (where, self.magnitude))
        if mode.unit and not mode.low <= self.magnitude <= mode.high:
            raise FaultError('%s: magnitude must be in [%g, %g] %s (%s), got %r'
                             % (where, mode.low, mode.high, mode.unit, mode.basis,
                                self.magnitude))
        for field, value in (('onset_s', self.onset_s), ('ramp_s', self.ramp_s)):
            if not 0.0 <= value <= MAX_ONSET_S:
                raise FaultError('%s: %s must be in [0, %g] s, got %r'
                                 % (where, field, MAX_ONSET_S, value))
        if mode.step_only and self.ramp_s != 0.0:
            raise FaultError('%s: ramp_s must be 0: this mode is a step, got %r'
                             % (where, self.ramp_s))
        if (self.unit == 'cell') != (self.cell >= 0):
            raise FaultError('%s: a cell fault names its cell (cell1, cell2, ...)' % where)

    @property
    def name(self):
        """Return the unit as written: 'sensor', or 'cell3' for the third cell."""
        return 'cell%d' % (self.cell + 1) if self.unit == 'cell' else self.unit

    @property
    def magnitude_unit(self):
        return _mode(self.unit, self.mode).unit

    def spec(self):
        """Return the fault in the text form ``parse`` reads."""
        return '%s:%s:%.10g:%.10g:%.10g' % (self.name, self.mode, self.magnitude,
                                            self.onset_s, self.ramp_s)

    def as_dict(self):
        """Ground truth for a record: the fault's fields with the magnitude's unit."""
        return {'unit': self.name, 'mode': self.mode, 'magnitude': self.magnitude,
                'magnitude_unit': self.magnitude_unit, 'onset_s': self.onset_s,
                'ramp_s': self.ramp_s, 'spec': self.spec()}


def _mode(unit, mode) -> Mode:
    if unit not in UNITS:
        raise FaultError('unit: unknown unit %r (valid: %s)'
                         % (unit, ', '.join(sorted(set(UNITS) - {'cell'}) + ['cellN'])))
    modes = UNITS[unit]
    if mode not in modes:
        raise FaultError('%s: mode: unknown mode %r (valid: %s)'
                         % (unit, mode, ', '.join(sorted(modes))))
    return modes[mode]


def _number(text, field, where, default):
    if text == '':
        return default
    try:
        value = float(text)
    except ValueError:
        raise FaultError('%s: %s: expected a number, got %r' % (where, field, text)) from None
    if not math.isfinite(value):
        raise FaultError('%s: %s must be finite, got %r' % (where, field, text))
    return value


def parse(text) -> Fault:
    """
    Read ``UNIT:MODE[:MAGNITUDE[:ONSET_S[:RAMP_S]]]`` into a checked Fault.

    A cell is named by its place, ``cell1`` ... ``cellN`` (series-major, as the pack's
    per-cell factors).  Modes without a magnitude (ok, off) leave the field empty or out
    (``sensor:off::2.5`` is a sensor that fails at 2.5 s).  FaultError names the field.
    """
    if not isinstance(text, str):
        raise FaultError('fault: expected UNIT:MODE[:MAGNITUDE[:ONSET_S[:RAMP_S]]], got %r'
                         % (text,))
    parts = text.strip().split(':')
    if len(parts) < 2 or len(parts) > 5 or not parts[0] or not parts[1]:
        raise FaultError('fault %r: expected UNIT:MODE[:MAGNITUDE[:ONSET_S[:RAMP_S]]]'
                         % text)
    unit, cell = parts[0].lower(), -1
    match = _CELL.match(unit)
    if match:
        cell = int(match.group(1)) - 1
        if cell < 0:
            raise FaultError('%s: unit: cells count from cell1' % unit)
        unit = 'cell'
    mode = parts[1].lower()
    m = _mode(unit, mode)
    where = '%s:%s' % (parts[0], mode)
    fields = parts[2:] + [''] * (5 - len(parts))
    if m.unit and fields[0] == '':
        raise FaultError('%s: magnitude: missing (in %s, range [%g, %g])'
                         % (where, m.unit, m.low, m.high))
    magnitude = _number(fields[0], 'magnitude', where, 0.0)
    onset = _number(fields[1], 'onset_s', where, 0.0)
    ramp = _number(fields[2], 'ramp_s', where, 0.0)
    return Fault(unit, mode, magnitude, onset, ramp, cell)


def check_set(faults) -> Tuple[Fault, ...]:
    """Refuse a set of faults with one part failing twice in one way."""
    seen = set()
    for f in faults:
        key = (f.name, f.mode)
        if key in seen:
            raise FaultError('%s:%s: given twice' % key)
        seen.add(key)
    return tuple(faults)


def install(prm, faults, t0_s=0.0):
    """
    Write ``faults`` into the packed parameters ``prm`` as the table ``apply`` reads.

    Call it on the fully packed vector (the pack in the loop included): each action
    remembers its target's healthy value there.  A cell fault needs the pack in the loop
    and a cell it has.  ``t0_s`` is the time of the faults' schedule at the run's t = 0
    (a fleet's crimp pressed 300 s after the first sees a fault of onset 120 s and ramp
    600 s at 30 % from its start): the table holds onsets in run time.  Applies the
    table at t = 0 so that ``prm`` is ready to run.
    """
    t0_s = float(t0_s)
    if not math.isfinite(t0_s):
        raise FaultError('faults: t0_s must be finite, got %r' % t0_s)
    faults = check_set(faults)
    rows = []
    for f in faults:
        if f.unit == 'cell':
            if prm[P.PACK_ON] < 0.5:
                raise FaultError('%s:%s: a cell fault needs a battery pack in the loop '
                                 '(--battery cp2.0, xc5.0 or a pack file)' % (f.name, f.mode))
            n_cells = int(prm[P.PK + K.N_SER] * prm[P.PK + K.N_PAR])
            if f.cell >= n_cells:
                raise FaultError('%s:%s: unit: the pack has cells cell1 ... cell%d'
                                 % (f.name, f.mode, n_cells))
        for target, op, value in _mode(f.unit, f.mode).actions(f.magnitude, f.cell):
            rows.append((int(target), op, float(value), f.onset_s - t0_s, f.ramp_s))
    if len(rows) > MAX_FAULT_ACTIONS:
        raise FaultError('faults: at most %d parameter changes at once, these need %d'
                         % (MAX_FAULT_ACTIONS, len(rows)))
    n_old = int(prm[F.N_ACT])
    for a in range(n_old):     # a table installed before: its targets healthy again
        r = F.ACT + a * FAULT_ACTION_SIZE
        prm[int(prm[r + FA.TARGET])] = prm[r + FA.BASE]
    prm[F.ACT:F.ACT + MAX_FAULT_ACTIONS * FAULT_ACTION_SIZE] = 0.0
    for a, (target, op, value, onset, ramp) in enumerate(rows):
        r = F.ACT + a * FAULT_ACTION_SIZE
        prm[r + FA.TARGET] = target
        prm[r + FA.OP] = op
        prm[r + FA.VALUE] = value
        prm[r + FA.ONSET] = onset
        prm[r + FA.RAMP] = ramp
        prm[r + FA.BASE] = prm[target]
    prm[F.N_ACT] = len(rows)
    apply(prm, 0.0)
    return faults


def sensor_view(prm, t):
    """
    Return the sensor's fault parameters over times ``t`` [s] of a run with ``prm``.

    For an instrument emulated outside the compiled loop (the fleet writer's logger reads
    the tool's sensor): a dict of arrays gain (reading = (1 + gain) p), offset_pa,
    stuck (1 while stuck), stuck_pa, off (1 while there is no reading) and noise_pa (the
    sensor's own noise parameter).  ``prm`` is not changed.
    """
    work = prm.copy()
    keys = (('gain', F.SENS_GAIN), ('offset_pa', F.SENS_OFFSET), ('stuck', F.SENS_STUCK),
            ('stuck_pa', F.SENS_STUCK_PA), ('off', F.SENS_OFF), ('noise_pa', P.SENS_NOISE))
    out = {name: [] for name, _ in keys}
    for tk in t:
        apply(work, float(tk))
        for name, idx in keys:
            out[name].append(work[idx])
    return {name: np.asarray(v, dtype=float) for name, v in out.items()}


def truth(faults, t_s):
    """
    Ground truth of ``faults`` at time ``t_s`` of their schedule, for a record (JSON).

    ``{'schedule_t_s': t_s, 'faults': [...]}`` (an empty list: a healthy tool), each fault's
    fields (Fault.as_dict) with ``level``, the fraction of it in effect (0
    before its onset, 1 after its ramp; a drift is 1 once it started) and, for a drift,
    ``drift_so_far`` in the magnitude's unit times seconds (bar for a sensor drift).
    """
    out = []
    for f in faults:
        row = f.as_dict()
        drift = f.mode == 'drift'
        row['level'] = (1.0 if t_s > f.onset_s else 0.0) if drift else \
            float(level(float(t_s), f.onset_s, f.ramp_s))
        if drift:
            row['drift_so_far'] = f.magnitude * max(0.0, t_s - f.onset_s)
        out.append(row)
    return {'schedule_t_s': float(t_s), 'faults': out}


def describe():
    """Rows (unit, mode, magnitude unit, low, high, description, basis) of every mode."""
    out = []
    for unit, modes in UNITS.items():
        for mode, m in modes.items():
            out.append(('cellN' if unit == 'cell' else unit, mode, m.unit, m.low, m.high,
                        m.description, m.basis))
    return out
