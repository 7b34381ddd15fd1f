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
Compiled sample-clock driver: inputs, electronics, integration and recording.

One loop serves the offline tools and the node: for each electronics sample it looks
up the piecewise-constant inputs, updates the sensor and cutoff latch, records a row
of outputs, and integrates the model to the next sample with ``integrator.advance``.
"""

import numpy as np

from . import electronics, faults, pack
from ._jit import kernel
from .integrator import advance, OK
from .rhs import outputs_into
from .states import E, F, N_OUTPUTS, N_STATES, P, PS, S, U

# Columns of a recorded row.
COL_T = 0
COL_X = 1
COL_Y = COL_X + N_STATES
COL_SENSOR = COL_Y + N_OUTPUTS
COL_LATCHED = COL_SENSOR + 1
COL_TRIGGER = COL_SENSOR + 2
COL_MOTOR_ON = COL_SENSOR + 3
COL_RETURN = COL_SENSOR + 4
COL_VOLTAGE = COL_SENSOR + 5
N_COLS = COL_VOLTAGE + 1

# Return codes beyond integrator.OK.
STOPPED = 100   # the stop condition (time after cutoff) was met


@kernel
def run(x, est, pst, n_samples, sched_t, sched_trig, sched_volt, sched_ret, prm, rtol, atol,
        hmax, h, stats, work, out, out_every, row0, stop_after_cutoff, u):
    """
    Run up to ``n_samples`` electronics samples from the sample index in ``est``.

    Parameters
    ----------
    x : ndarray (14,)
        State, advanced in place.
    est : ndarray
        Electronics state (states.E), advanced in place; its SAMPLE field is the clock.
    pst : ndarray
        Pack state (states.PS), advanced in place when P.PACK_ON: the pack's EMF and
        resistance then replace the schedule's voltage, and ``pack.sample`` moves the
        cells after each sample.
    n_samples : int
        Samples to run.
    sched_t, sched_trig, sched_volt, sched_ret : ndarray
        Input schedule: from time sched_t[j] on, trigger, voltage [V] and retract are
        the j-th values (piecewise constant; sched_t increasing, sched_t[0] <= start).
    prm : ndarray
        Packed parameters.
    rtol : float
        Relative tolerance.
    atol : ndarray
        Absolute tolerance per state.
    hmax : float
        Largest step [s].
    h : float
        First step proposal [s].
    stats : ndarray of int64
        Integrator counters.
    work : tuple
        Integrator scratch arrays.
    out : ndarray (rows, N_COLS)
        Recording buffer.
    out_every : int
        A row every ``out_every`` samples, while rows remain (<= 0: no recording).
    row0 : int
        First row of ``out`` to write.
    stop_after_cutoff : float
        Stop this long after the cutoff latched [s]; negative: never stop early.
    u : ndarray (3,)
        Receives the inputs applied during the last sample.

    Returns
    -------
    status, h, samples_done, rows_written

    """
    ts = prm[P.T_SAMPLE]
    y = np.empty(N_OUTPUTS)
    j = 0
    m = sched_t.shape[0]
    row = row0
    done = 0
    status = OK
    pack_on = prm[P.PACK_ON] > 0.5
    for _ in range(n_samples):
        k = int(est[E.SAMPLE])
        t = k * ts
        while j + 1 < m and sched_t[j + 1] <= t + 1e-12:
            j += 1
        trig = sched_trig[j]
        volt = sched_volt[j]
        ret = sched_ret[j]
        if prm[F.N_ACT] > 0.0:
            faults.apply(prm, t)    # the faults' parameters at this sample (faults.py)
        on = electronics.update(est, t, trig, ret, x[S.P_CYL], pst[PS.V_MIN], prm)
        if pack_on:
            volt = pst[PS.EMF]
            prm[P.R_SRC] = pst[PS.R_EFF]
        u[U.MOTOR_ON] = on
        u[U.VOLTAGE] = volt
        u[U.RETURN] = ret
        if out_every > 0 and k % out_every == 0 and row < out.shape[0]:
            outputs_into(x, u, prm, y)
            out[row, COL_T] = t
            for i in range(N_STATES):
                out[row, COL_X + i] = x[i]
            for i in range(N_OUTPUTS):
                out[row, COL_Y + i] = y[i]
            out[row, COL_SENSOR] = est[E.SENSOR]
            out[row, COL_LATCHED] = est[E.LATCHED]
            out[row, COL_TRIGGER] = trig
            out[row, COL_MOTOR_ON] = on
            out[row, COL_RETURN] = ret
            out[row, COL_VOLTAGE] = volt
            row += 1
        status, h = advance(x, t, (k + 1) * ts, u, prm, rtol, atol, h, hmax, stats, work)
        done += 1
        if status != OK:
            break
        if pack_on:
            pack.sample(pst, x, ts, x[S.I_F] + prm[P.I_DRIVE] if on > 0.5 else 0.0, prm)
        cut = est[E.CUTOFF_T] if est[E.CUTOFF_T] >= 0.0 else est[E.UV_CUTOFF_T]
        if (stop_after_cutoff >= 0.0 and cut >= 0.0
                and (k + 1) * ts >= cut + stop_after_cutoff - 1e-12):
            status = STOPPED
            break
    return status, h, done, row - row0
