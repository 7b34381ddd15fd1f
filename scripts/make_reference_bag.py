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
Write the SYNTHETIC reference recordings in test/data/ (no real recording of the tool exists).

The "tool" is an independent tight-tolerance offline solve (rtol = atol_scale = 1e-8) of the
as-is M18 parameters crimping the 750 MCM copper splice at 18 V, passed through emulated
instruments sampled at 1 kHz:

- cylinder pressure: the 700 bar transducer, noise sigma 0.35 bar, 12-bit quantisation;
- ram position: string potentiometer, noise sigma 0.05 mm;
- motor current: current clamp, first-order low-pass 200 Hz, noise sigma 0.3 A;
- battery voltage: noise sigma 0.02 V, 10 mV resolution, logged at 100 Hz;
- trigger and release trigger: digital inputs, logged on change and at 10 Hz;
- start-up delay: the logger starts 0.5 s before the trigger press.

Outputs are stored decimated to 200 Hz to keep the fixtures small; energy is not recorded
(validate derives it from voltage x current, as the paper's rig would).  Everything is
seeded: running the script twice gives the same messages.

Usage: python scripts/make_reference_bag.py [--out test/data] [--force]
"""

import argparse
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from crimp_twin.bag import convert  # noqa: E402
from crimp_twin.bag.writer import BagRecorder, write_result_bag  # noqa: E402
from crimp_twin.config import load_tool  # noqa: E402
from crimp_twin.model.simulate import InputSchedule, simulate  # noqa: E402
from crimp_twin.model.states import S, Y  # noqa: E402
import numpy as np  # noqa: E402

CONNECTOR = '750mcm_cu_splice'
VOLTAGE_V = 18.0
PRESS_S = 0.5            # trigger press after the logger started [s]
AFTER_CUTOFF_S = 0.5     # logging continues after the cutoff [s]
EPOCH_S = 1767225600.0   # 2026-01-01T00:00:00Z: the bag's stamps are wall-clock-like
SEED = 20260101
STORE_HZ = 200.0
VOLTAGE_HZ = 100.0
TRIGGER_HZ = 10.0
SENSOR_RANGE_PA = 7.0e7
SENSOR_BITS = 12
PRESSURE_NOISE_PA = 0.35e5
POSITION_NOISE_M = 0.05e-3
CLAMP_CUTOFF_HZ = 200.0
CURRENT_NOISE_A = 0.3
VOLTAGE_NOISE_V = 0.02
VOLTAGE_STEP_V = 0.01

DESCRIPTION = ('SYNTHETIC recording, not measured data: a tight-tolerance (rtol 1e-8) offline '
               'solve of the as-is M18 model crimping 750mcm_cu_splice at 18 V, through '
               'emulated instruments (700 bar 12-bit transducer with noise, string pot noise, '
               '200 Hz current clamp with noise), 1 kHz sampling stored at 200 Hz, logger '
               'started 0.5 s before the trigger press; scripts/make_reference_bag.py')


def reference_solve(tool, *, connector=CONNECTOR, voltage_v=VOLTAGE_V, duration_s=None):
    """
    Solve the 'true' tool: trigger pressed at PRESS_S, held to AFTER_CUTOFF_S past cutoff.

    ``duration_s``: stop this long after the press instead (a short recording).
    """
    sched = InputSchedule(np.array([0.0, PRESS_S]), np.array([0.0, 1.0]),
                          np.array([voltage_v, voltage_v]), np.array([0.0, 0.0]))
    end = PRESS_S + (tool.solver.time_limit_s if duration_s is None else duration_s)
    return simulate(tool, connector, sched, end, stop_after_cutoff=AFTER_CUTOFF_S,
                    rtol=1e-8, atol_scale=1e-8)


def instruments(res, tool, rng, noise=1.0):
    """Emulated measurements at the solve's 1 kHz samples: dict of arrays (SI, gauge)."""
    n = res.t.size
    dt = float(np.median(np.diff(res.t)))
    step = SENSOR_RANGE_PA / 2 ** SENSOR_BITS
    p = res.x[:, S.P_CYL] + noise * rng.normal(0.0, PRESSURE_NOISE_PA, n)
    p = np.clip(np.round(p / step), 0, 2 ** SENSOR_BITS - 1) * step
    x = res.x[:, S.X_RAM] + noise * rng.normal(0.0, POSITION_NOISE_M, n)
    alpha = 1.0 - np.exp(-2.0 * np.pi * CLAMP_CUTOFF_HZ * dt)  # exact first-order hold
    cur = np.empty(n)
    acc = 0.0
    for i, c in enumerate(res.y[:, Y.CURRENT]):
        acc += alpha * (c - acc)
        cur[i] = acc
    cur += noise * rng.normal(0.0, CURRENT_NOISE_A, n)
    volt = np.round((res.voltage_v + noise * rng.normal(0.0, VOLTAGE_NOISE_V, n)) / VOLTAGE_STEP_V)
    return {'cylinder_pa': p, 'position_m': x, 'current_a': cur,
            'voltage_v': volt * VOLTAGE_STEP_V, 'pressure_variance': step ** 2 / 12.0
            + (noise * PRESSURE_NOISE_PA) ** 2}


def write_reference(res, tool, meas, path, storage, *, description=DESCRIPTION,
                    connector=CONNECTOR, seed=SEED):
    """Write the emulated recording as a bag."""
    meta = {'synthetic': 'true', 'description': description, 'connector': connector,
            'seed': str(seed), 'generator': 'scripts/make_reference_bag.py'}
    topics = ('trigger', 'retract', 'battery_voltage', 'cylinder_pressure', 'ram',
              'motor_current')
    atm = tool.fluid.atmospheric_pressure_pa
    dt = float(np.median(np.diff(res.t)))
    every = int(round(1.0 / (STORE_HZ * dt)))
    v_every = int(round(1.0 / (VOLTAGE_HZ * dt)))
    t_every = int(round(1.0 / (TRIGGER_HZ * dt)))
    rec = BagRecorder(path, storage=storage, epoch_offset_s=EPOCH_S, metadata=meta,
                      topics=topics, compress=storage == 'mcap')
    f = rec.factory
    last_trigger = None
    with rec:
        for i in range(res.t.size):
            t = float(res.t[i])
            t_ns = convert.to_ns(t) + rec.epoch_ns
            trig = bool(res.trigger[i] > 0.5)
            if trig != last_trigger or i % t_every == 0:
                rec.write_inputs(t, trigger=trig, retract=False)
                last_trigger = trig
            if i % v_every == 0:
                rec.write_inputs(t, voltage_v=meas['voltage_v'][i])
            if i % every:
                continue
            rec.write('cylinder_pressure', t, f.fluid_pressure(
                t_ns, meas['cylinder_pa'][i] + atm, meas['pressure_variance']))
            rec.write('ram', t, f.joint_state(t_ns, 'ram', meas['position_m'][i], np.nan,
                                              np.nan))
            rec.write('motor_current', t, f.float64(meas['current_a'][i]))
        # the operator lets go once the logger has seen the cutoff
        rec.write_inputs(float(res.t[-1]), trigger=False)
    return rec.path


def record(path, overrides=(), *, connector=CONNECTOR, voltage_v=VOLTAGE_V, seed=SEED,
           duration_s=None, noise=1.0, storage='mcap'):
    """
    Record the reference recipe from a tool with ``overrides`` (dotted path, value).

    A twin with known perturbations, for the calibration tests; ``noise`` scales every
    instrument's noise.  Returns the bag path.
    """
    tool = load_tool(overrides=list(overrides))
    res = reference_solve(tool, connector=connector, voltage_v=voltage_v,
                          duration_s=duration_s)
    meas = instruments(res, tool, np.random.default_rng(seed), noise=noise)
    note = ('SYNTHETIC recording of the reference recipe (scripts/make_reference_bag.py) from '
            'a tool with %s, %s at %g V, noise x%g' % (
                ', '.join('%s = %g' % kv for kv in overrides) or 'the packaged parameters',
                connector, voltage_v, noise))
    return write_reference(res, tool, meas, path, storage, description=note,
                           connector=connector, seed=seed)


def write_distro_bags(tool, out, force):
    """Short twin runs (all node topics, 50 Hz) written with each distro's type store."""
    sched = InputSchedule(np.array([0.0, 0.2]), np.array([0.0, 1.0]),
                          np.array([VOLTAGE_V, VOLTAGE_V]), np.array([0.0, 0.0]))
    res = simulate(tool, CONNECTOR, sched, 1.5)
    paths = []
    for distro in sorted(convert.DISTROS):
        path = os.path.join(out, 'twin_%s' % distro)
        _clear(path, force)
        paths.append(write_result_bag(
            res, tool, path, rate_hz=50.0, distro=distro, epoch_offset_s=EPOCH_S,
            metadata={'synthetic': 'true', 'distro': distro,
                      'description': 'twin output (default tolerances), 1.5 s, trigger '
                                     'pressed at 0.2 s; type store ros2_%s' % distro}))
    return paths


def _clear(path, force):
    if os.path.exists(path):
        if not force:
            raise SystemExit('%s exists; use --force to replace it' % path)
        shutil.rmtree(path)


def write_references(out, force=False, storages=('mcap', 'sqlite3')):
    """Solve, emulate and write the reference bags into ``out``; return (result, paths)."""
    tool = load_tool()
    res = reference_solve(tool)
    meas = instruments(res, tool, np.random.default_rng(SEED))
    written = []
    names = {'mcap': 'reference_750mcm', 'sqlite3': 'reference_750mcm_sqlite3'}
    for storage in storages:
        path = os.path.join(out, names[storage])
        _clear(path, force)
        written.append(write_reference(res, tool, meas, path, storage))
    return res, written


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--out', default=os.path.join(os.path.dirname(HERE), 'test', 'data'))
    parser.add_argument('--force', action='store_true', help='replace existing bags')
    args = parser.parse_args(argv)
    res, written = write_references(args.out, args.force)
    written += write_distro_bags(load_tool(), args.out, args.force)
    print('reference solve: press at %.3f s, cutoff at %.3f s, %d samples'
          % (res.trigger_time_s, res.cutoff_time_s, res.t.size))
    for p in written:
        size = sum(os.path.getsize(os.path.join(p, f)) for f in os.listdir(p))
        print('  %-45s %7.1f kB' % (p, size / 1e3))
    return 0


if __name__ == '__main__':
    sys.exit(main())
