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
Tool electronics: the 700 bar pressure sensor and the motor cutoff latch.

The electronics work on a sample clock (period T_SAMPLE).  At each sample the sensor
reads the cylinder pressure (optional Gaussian noise, clipped to its range, quantised
to its resolution); while the advance trigger is held, a reading at or above the
cutoff set point latches the motor off until the trigger is released.  The release
trigger opens the return valve and also keeps the motor off.

With a battery pack in the loop (pack.py) the electronics also watch the cells: while the
motor runs, a lowest cell voltage below the under-voltage cutoff (P.UV_CUT) for the
debounce time (P.UV_DEBOUNCE) latches the drive off until the trigger is released, as
the pressure cutoff does, and notes its time (E.UV_CUTOFF_T): a crimp that ends there
did not reach its pressure.

Faults of the sensor and the trigger switch (faults.py) are values of the F entries of
the packed parameters, zero while healthy.
"""

import math

from ._jit import kernel
from .states import E, F, P

_M = 2147483647  # 2^31 - 1, the Park-Miller modulus


@kernel
def _uniform(seed, k, lane):
    """
    Counter-based uniform in (0, 1) from (seed, sample index, lane).

    A pure function of its arguments, so the noise of sample k is the same however
    the run is split into calls, and identical in the compiled and the Python path.
    """
    v = (int(seed) * 7919 + k * 4 + lane * 2 + 1) % _M
    if v == 0:
        v = 1
    for _ in range(4):
        v = (v * 48271) % _M
    return (v + 0.5) / (_M + 1.0)


@kernel
def sensor_reading(p_cyl, k, prm):
    """
    Return the emulated pressure sensor reading at sample k, gauge [Pa].

    A sensor fault (faults.py) is a value of its parameters: a gain error and an offset
    (zero while healthy), a reading it is stuck at, or no reading at all (NaN, which no
    cutoff test passes).
    """
    reading = p_cyl * (1.0 + prm[F.SENS_GAIN]) + prm[F.SENS_OFFSET]
    sigma = prm[P.SENS_NOISE]
    if sigma > 0.0:
        u1 = _uniform(prm[P.SENS_SEED], k, 0)
        u2 = _uniform(prm[P.SENS_SEED], k, 1)
        reading += sigma * math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
    if prm[F.SENS_STUCK] > 0.5:
        reading = prm[F.SENS_STUCK_PA]
    reading = min(max(reading, 0.0), prm[P.SENS_RANGE])
    step = prm[P.SENS_STEP]
    if step > 0.0:
        reading = math.floor(reading / step + 0.5) * step
    if prm[F.SENS_OFF] > 0.5:
        return math.nan
    return reading


@kernel
def update(est, t, trigger, retract, p_cyl, cell_min_v, prm):
    """
    Advance the electronics state ``est`` (see states.E) at sample time t.

    ``cell_min_v`` is the lowest cell's terminal voltage at the last sample [V] (any
    value when the pack is not in the loop: P.UV_CUT is 0 then).  Returns the motor
    drive decision (1.0 on, 0.0 off).
    """
    k = int(est[E.SAMPLE])
    pressed = trigger > 0.5
    # the switch's contacts: for F.TRIG_BOUNCE after they close (0 while healthy) the
    # electronics read them open or closed at random, a bouncing switch
    if not pressed:
        est[E.RAW_PRESS_T] = -1.0
    elif est[E.RAW_PRESS_T] < 0.0:
        est[E.RAW_PRESS_T] = t
    if pressed and t - est[E.RAW_PRESS_T] < prm[F.TRIG_BOUNCE]:
        pressed = _uniform(prm[P.SENS_SEED], k, 2) < 0.5
    if pressed and est[E.TRIGGER] < 0.5:
        est[E.TRIGGER_T] = t
        est[E.CUTOFF_T] = -1.0
        est[E.UV_CUTOFF_T] = -1.0
    if not pressed:
        est[E.LATCHED] = 0.0
        est[E.UV_LATCHED] = 0.0
    # under-voltage under load: only while the drive ran at the last sample (a resting
    # pack recovers above the cutoff; its reading at rest is no reason to cut)
    if est[E.MOTOR_ON] > 0.5 and cell_min_v < prm[P.UV_CUT]:
        if est[E.UV_SINCE] < 0.0:
            est[E.UV_SINCE] = t
        if t - est[E.UV_SINCE] >= prm[P.UV_DEBOUNCE] - 1e-12 and pressed:
            est[E.UV_LATCHED] = 1.0
            if est[E.UV_CUTOFF_T] < 0.0:
                est[E.UV_CUTOFF_T] = t
    elif est[E.UV_LATCHED] < 0.5:
        est[E.UV_SINCE] = -1.0
    reading = sensor_reading(p_cyl, k, prm)
    est[E.SENSOR] = reading
    if pressed and est[E.LATCHED] < 0.5 and reading >= prm[P.P_CUT]:
        est[E.LATCHED] = 1.0
        if est[E.CUTOFF_T] < 0.0:
            est[E.CUTOFF_T] = t
    on = 1.0 if (pressed and est[E.LATCHED] < 0.5 and est[E.UV_LATCHED] < 0.5
                 and retract < 0.5) else 0.0
    est[E.MOTOR_ON] = on
    est[E.TRIGGER] = 1.0 if pressed else 0.0
    est[E.SAMPLE] = k + 1
    return on
