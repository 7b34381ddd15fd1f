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

A fleet (``--fleet DIR``): a sequence of such crimp bags, one every ``--interval`` seconds,
from a tool whose parameters drift from crimp to crimp (``--drift KEY=linear:START:END`` or
``KEY=step:CRIMP:BEFORE:AFTER``, multipliers of the packaged value), each crimp with its own
instrument noise; DIR/fleet.json lists each crimp's true multipliers (for the monitor's
tests and benchmark, docs/monitor.md).  ``--fault UNIT:MODE:MAGNITUDE[:ONSET_S[:RAMP_S]]``
(repeatable, docs/faults.md) injects faults on the fleet's clock (seconds from the first
press); each bag carries the truth on ``/fault_truth`` (std_msgs/String, JSON) and
fleet.json lists it per crimp.

Usage: python scripts/make_reference_bag.py [--out test/data] [--force]
       python scripts/make_reference_bag.py --fleet DIR --crimps 60 \
           --drift pump.leakage_conductance_per_circumference_m2_per_pa_s=linear:1:3
"""

import argparse
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from crimp_twin.bag import convert  # noqa: E402
from crimp_twin.bag.writer import BagRecorder, write_result_bag  # noqa: E402
from crimp_twin.cli.common import add_fault_argument  # noqa: E402
from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR, load_tool  # noqa: E402
from crimp_twin.model.faults import (check_set, FaultError, install,  # noqa: E402
                                     sensor_view, truth)
from crimp_twin.model.params import pack  # noqa: E402
from crimp_twin.model.simulate import InputSchedule, simulate  # noqa: E402
from crimp_twin.model.states import S, Y  # noqa: E402
import numpy as np  # noqa: E402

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
               'solve of the as-is M18 model crimping %s at 18 V, through '
               'emulated instruments (700 bar 12-bit transducer with noise, string pot noise, '
               '200 Hz current clamp with noise), 1 kHz sampling stored at 200 Hz, logger '
               'started 0.5 s before the trigger press; scripts/make_reference_bag.py') % CONNECTOR


def reference_solve(tool, *, connector=CONNECTOR, voltage_v=VOLTAGE_V, duration_s=None,
                    release_s=None, rtol=1e-8, faults=(), fault_t0_s=0.0):
    """
    Solve the 'true' tool: trigger pressed at PRESS_S, held to AFTER_CUTOFF_S past cutoff.

    ``duration_s``: stop this long after the press instead (a short recording);
    ``release_s``: the operator lets go this long after the press (and the recording
    ends AFTER_CUTOFF_S later); ``faults`` (model.faults.Fault) are injected, their
    schedule at ``fault_t0_s`` when the logger starts.
    """
    inject = {'faults': tuple(faults), 'fault_t0_s': fault_t0_s}
    if release_s is not None:
        rel = PRESS_S + float(release_s)
        sched = InputSchedule(np.array([0.0, PRESS_S, rel]), np.array([0.0, 1.0, 0.0]),
                              np.full(3, voltage_v), np.zeros(3))
        return simulate(tool, connector, sched, rel + AFTER_CUTOFF_S, rtol=rtol,
                        atol_scale=rtol, **inject)
    sched = InputSchedule(np.array([0.0, PRESS_S]), np.array([0.0, 1.0]),
                          np.array([voltage_v, voltage_v]), np.array([0.0, 0.0]))
    end = PRESS_S + (tool.solver.time_limit_s if duration_s is None else duration_s)
    return simulate(tool, connector, sched, end, stop_after_cutoff=AFTER_CUTOFF_S,
                    rtol=rtol, atol_scale=rtol, **inject)


def instruments(res, tool, rng, noise=1.0):
    """
    Emulated measurements at the solve's 1 kHz samples: dict of arrays (SI, gauge).

    The pressure is the tool's transducer: a fault of it injected into the solve
    (model/faults.py: gain, offset, drift, extra noise, stuck, off) is in the recording
    too; with the sensor off its samples are NaN (and not written).
    """
    n = res.t.size
    dt = float(np.median(np.diff(res.t)))
    step = SENSOR_RANGE_PA / 2 ** SENSOR_BITS
    view = sensor_view(res.prm, res.t)
    p = (res.x[:, S.P_CYL] * (1.0 + view['gain']) + view['offset_pa']
         + noise * rng.normal(0.0, PRESSURE_NOISE_PA, n))
    if np.any(view['noise_pa'] > 0.0):   # drawn only then: a healthy fleet is unchanged
        p += view['noise_pa'] * rng.normal(size=n)
    p = np.where(view['stuck'] > 0.5, view['stuck_pa'], p)
    p = np.clip(np.round(p / step), 0, 2 ** SENSOR_BITS - 1) * step
    p = np.where(view['off'] > 0.5, np.nan, p)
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
                    connector=CONNECTOR, seed=SEED, epoch_s=EPOCH_S, extra=None,
                    fault_truth=None):
    """Write the emulated recording as a bag (with ``fault_truth`` on its topic)."""
    meta = {'synthetic': 'true', 'description': description, 'connector': connector,
            'seed': str(seed), 'generator': 'scripts/make_reference_bag.py'}
    meta.update(extra or {})
    topics = ('trigger', 'retract', 'battery_voltage', 'cylinder_pressure', 'ram',
              'motor_current') + (() if fault_truth is None else ('fault_truth',))
    atm = tool.fluid.atmospheric_pressure_pa
    trig_on, volt_on, out_on = _stored(res)
    rec = BagRecorder(path, storage=storage, epoch_offset_s=epoch_s, metadata=meta,
                      topics=topics, compress=storage == 'mcap')
    f = rec.factory
    with rec:
        if fault_truth is not None:
            rec.write_fault_truth(float(res.t[0]), fault_truth)
        for i in range(res.t.size):
            t = float(res.t[i])
            t_ns = convert.to_ns(t) + rec.epoch_ns
            if trig_on[i]:
                rec.write_inputs(t, trigger=bool(res.trigger[i] > 0.5), retract=False)
            if volt_on[i]:
                rec.write_inputs(t, voltage_v=meas['voltage_v'][i])
            if not out_on[i]:
                continue
            if np.isfinite(meas['cylinder_pa'][i]):     # a sensor that is off: no message
                rec.write('cylinder_pressure', t, f.fluid_pressure(
                    t_ns, meas['cylinder_pa'][i] + atm, meas['pressure_variance']))
            rec.write('ram', t, f.joint_state(t_ns, 'ram', meas['position_m'][i], np.nan,
                                              np.nan))
            rec.write('motor_current', t, f.float64(meas['current_a'][i]))
        # the operator lets go once the logger has seen the cutoff
        rec.write_inputs(float(res.t[-1]), trigger=False)
    return rec.path


def _stored(res):
    """Masks of the solve's samples that are stored: trigger, voltage, outputs."""
    dt = float(np.median(np.diff(res.t)))
    every = int(round(1.0 / (STORE_HZ * dt)))
    v_every = int(round(1.0 / (VOLTAGE_HZ * dt)))
    t_every = int(round(1.0 / (TRIGGER_HZ * dt)))
    idx = np.arange(res.t.size)
    trig = res.trigger > 0.5
    changed = np.concatenate([[True], trig[1:] != trig[:-1]])
    return changed | (idx % t_every == 0), idx % v_every == 0, idx % every == 0


def recording(res, tool, meas, *, epoch_s=EPOCH_S, path='memory'):
    """
    Return the bag ``write_reference`` writes as the Recording its reader gives, in memory.

    The same samples at the same stamps (nanoseconds, as the bag stores them), for tests
    and benchmarks that would otherwise spend most of their time writing and reading
    bags; test_monitor checks that both give the same crimp.
    """
    from crimp_twin.bag.reader import Recording, Series
    epoch_ns = int(round(epoch_s * 1e9))
    ns = np.array([convert.to_ns(float(t)) for t in res.t], dtype=np.int64) + epoch_ns
    trig_on, volt_on, out_on = _stored(res)
    trig = np.concatenate([(res.trigger[trig_on] > 0.5).astype(float), [0.0]])
    t_trig = np.concatenate([ns[trig_on], [ns[-1]]])
    atm = tool.fluid.atmospheric_pressure_pa
    nan = np.full(int(out_on.sum()), np.nan)
    p_on = out_on & np.isfinite(meas['cylinder_pa'])
    series = {
        'trigger': Series('/trigger', 'std_msgs/msg/Bool', t_trig, {'value': trig}),
        'retract': Series('/retract', 'std_msgs/msg/Bool', ns[trig_on],
                          {'value': np.zeros(int(trig_on.sum()))}),
        'battery_voltage': Series('/battery_voltage', 'std_msgs/msg/Float64', ns[volt_on],
                                  {'value': meas['voltage_v'][volt_on]}),
        'cylinder_pressure': Series('/cylinder_pressure', 'sensor_msgs/msg/FluidPressure',
                                    ns[p_on], {'value': meas['cylinder_pa'][p_on] + atm}),
        'ram': Series('/ram', 'sensor_msgs/msg/JointState', ns[out_on],
                      {'position': meas['position_m'][out_on], 'velocity': nan,
                       'effort': nan}),
        'motor_current': Series('/motor_current', 'std_msgs/msg/Float64', ns[out_on],
                                {'value': meas['current_a'][out_on]}),
    }
    return Recording(path=path, storage='memory', topics={}, series=series, custom_data={},
                     start_ns=int(ns[0]))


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


def drift_spec(text):
    """``--drift`` validator: KEY=linear:START:END or KEY=step:CRIMP:BEFORE:AFTER."""
    key, sep, law = text.partition('=')
    parts = law.split(':')
    try:
        if not sep or not key.strip():
            raise ValueError
        if parts[0] == 'linear' and len(parts) == 3:
            spec = ('linear', float(parts[1]), float(parts[2]))
        elif parts[0] == 'step' and len(parts) == 4:
            spec = ('step', int(parts[1]), float(parts[2]), float(parts[3]))
        else:
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(
            'expected KEY=linear:START:END or KEY=step:CRIMP:BEFORE:AFTER (multipliers), '
            'got %r' % text) from None
    if any(not np.isfinite(v) or v <= 0.0 for v in spec[-2:]):
        raise argparse.ArgumentTypeError('%s: multipliers must be finite and > 0' % text)
    return key.strip(), spec


def drift_multiplier(spec, k, n):
    """Return the multiplier of crimp ``k`` (0-based) of ``n`` under a drift spec."""
    if spec[0] == 'linear':
        return spec[1] + (spec[2] - spec[1]) * (k / (n - 1) if n > 1 else 0.0)
    return spec[2] if k < spec[1] else spec[3]


def fleet_crimps(n, drifts=(), *, seed=SEED, connector=CONNECTOR, voltage_v=VOLTAGE_V,
                 noise=1.0, rtol=1e-8, indices=None, released=None, faults=(),
                 interval_s=15.0):
    """
    Yield crimps ``indices`` (default all) of an ``n``-crimp fleet, in order.

    Crimp k is the reference recipe from the packaged tool with each ``drifts`` parameter
    (KEY, spec) scaled by ``drift_multiplier(spec, k, n)``, with instrument noise seeded
    ``seed + k``; ``released``: {k: seconds after the press at which that crimp's trigger
    is let go}.  ``faults`` (model.faults.Fault) are injected on the fleet's clock:
    seconds from the first press, crimp k pressed ``k * interval_s`` after it, so a
    fault of onset 120 s and ramp 240 s grows over crimps 8 to 24 at 15 s.  Identical
    tools are solved once.  Yields dicts with index, multipliers, released_s, seed,
    truth (model.faults.truth at the press), tool, res and meas.
    """
    base = load_tool()
    released = dict(released or {})
    solves = {}
    for k in (range(n) if indices is None else indices):
        mult = {key: drift_multiplier(spec, k, n) for key, spec in drifts}
        overrides = []
        for key, m in mult.items():
            section, field = key.split('.', 1)
            overrides.append((key, getattr(getattr(base, section), field) * m))
        rel = released.get(k)
        press_s = k * interval_s              # this crimp's press on the fleet's clock
        t0 = press_s - PRESS_S                # its logger's start
        cache_key = (tuple(overrides), rel, t0 if faults else None)
        if cache_key not in solves:
            tool = load_tool(overrides=overrides)
            solves[cache_key] = (tool, reference_solve(tool, connector=connector,
                                                       voltage_v=voltage_v, release_s=rel,
                                                       rtol=rtol, faults=faults,
                                                       fault_t0_s=t0))
        tool, res = solves[cache_key]
        meas = instruments(res, tool, np.random.default_rng(seed + k), noise=noise)
        yield {'index': k, 'multipliers': mult, 'released_s': rel, 'seed': seed + k,
               'truth': truth(faults, press_s), 'tool': tool, 'res': res, 'meas': meas}


def write_fleet(out, n, drifts=(), *, seed=SEED, interval_s=15.0, connector=CONNECTOR,
                voltage_v=VOLTAGE_V, noise=1.0, rtol=1e-8, indices=None, released=None,
                storage='mcap', force=False, faults=()):
    """
    Write crimps of an ``n``-crimp fleet (``fleet_crimps``) as bags ``out/crimp_KKK``.

    Crimp k is pressed ``k * interval_s`` after the first.  Writes ``out/fleet.json``
    (atomically) with each crimp's true multipliers and faults (each bag has its faults
    on ``fault_truth`` too, an empty list for a healthy tool); returns the bag paths.
    """
    import json
    from crimp_twin.files import atomic_write
    os.makedirs(out, exist_ok=True)
    paths, crimps = [], []
    for c in fleet_crimps(n, drifts, seed=seed, connector=connector, voltage_v=voltage_v,
                          noise=noise, rtol=rtol, indices=indices, released=released,
                          faults=faults, interval_s=interval_s):
        k, mult = c['index'], c['multipliers']
        path = os.path.join(out, 'crimp_%03d' % k)
        _clear(path, force)
        note = ('SYNTHETIC crimp %d of %d of a drifting tool (scripts/make_reference_bag.py '
                '--fleet): %s, %s at %g V, noise x%g' % (
                    k, n, ', '.join('%s x %.4g' % kv for kv in mult.items())
                    or 'the packaged parameters', connector, voltage_v, noise))
        paths.append(write_reference(c['res'], c['tool'], c['meas'], path, storage,
                                     description=note, connector=connector, seed=c['seed'],
                                     epoch_s=EPOCH_S + k * interval_s,
                                     extra={'fleet_crimp': str(k)},
                                     fault_truth=c['truth']))
        crimps.append({'index': k, 'bag': os.path.basename(path), 'multipliers': mult,
                       'released_s': c['released_s'], 'seed': c['seed'],
                       'faults': c['truth']['faults']})
    with atomic_write(os.path.join(out, 'fleet.json')) as fh:
        json.dump({'crimps': crimps, 'n': n, 'interval_s': interval_s, 'noise': noise,
                   'rtol': rtol, 'connector': connector, 'voltage_v': voltage_v,
                   'drifts': [{'key': key, 'law': list(spec)} for key, spec in drifts],
                   'faults': [f.spec() for f in faults]},
                  fh, indent=1)
        fh.write('\n')
    return paths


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
    parser.add_argument('--fleet', metavar='DIR',
                        help='write a fleet of crimp bags of a drifting tool into DIR instead')
    parser.add_argument('--crimps', type=int, default=60, help='--fleet: crimps (default 60)')
    parser.add_argument('--drift', action='append', type=drift_spec, default=[],
                        metavar='KEY=LAW', help='--fleet: KEY=linear:START:END or '
                        'KEY=step:CRIMP:BEFORE:AFTER, multipliers of the packaged value')
    parser.add_argument('--interval', type=float, default=15.0, metavar='S',
                        help='--fleet: seconds between presses (default 15)')
    parser.add_argument('--seed', type=int, default=SEED, help='--fleet: first noise seed')
    parser.add_argument('--noise', type=float, default=1.0,
                        help='--fleet: instrument noise scale (default 1)')
    parser.add_argument('--rtol', type=float, default=1e-8,
                        help='--fleet: solver tolerance of the true tool (default 1e-8)')
    parser.add_argument('--release', action='append', default=[], metavar='K=S',
                        help='--fleet: crimp K has its trigger let go S s after the press')
    add_fault_argument(parser, "the fleet's tool (onsets and ramps in seconds from the "
                               'first press; --fleet only)')
    args = parser.parse_args(argv)
    if args.fault and not args.fleet:
        parser.error('--fault: only with --fleet (the reference bags are of the healthy tool)')
    if args.fleet:
        if args.crimps < 1:
            parser.error('--crimps: expected at least 1')
        try:
            released = {int(k): float(v) for k, v in (r.split('=', 1) for r in args.release)}
        except ValueError:
            parser.error('--release: expected K=SECONDS')
        try:    # refused before any bag is written (a cell fault: the fleet's source is ideal)
            faults = check_set(args.fault)
            install(pack(load_tool(), CONNECTOR), faults)
        except FaultError as exc:
            parser.error(str(exc))
        paths = write_fleet(args.fleet, args.crimps, args.drift, seed=args.seed,
                            interval_s=args.interval, noise=args.noise, rtol=args.rtol,
                            released=released, force=args.force, faults=faults)
        print('wrote %d crimp bags and fleet.json into %s' % (len(paths), args.fleet))
        return 0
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
