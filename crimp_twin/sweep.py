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

"""Design sweeps: the paper's Table 2 or a cartesian grid, run on a dask cluster."""

import importlib.util
import itertools
import logging
import math
import os
import time

import numpy as np

from .cluster import connect_scheduler
from .config import apply_overrides, bounded_parameters, config_dir, read_yaml
from .model.crimp import run_crimp
from .model.params import ParamError, ToolParams
from .model.reading import Slip
from .model.reduced import reduced_crimp, run_crimp_reduced

TABLE2_FILE = 'table2_sweep.yaml'
# The most designs one sweep (and one optimisation's screening grid) runs.  10^4 reduced
# designs take about a minute per core, full ones some hours (docs/sweeps.md: a 10^4 grid
# peaked at 181 MB of RSS in one process).  More is refused before any design is built,
# with the number asked for.
MAX_DESIGNS = 10000


def check_design_count(count, what):
    """Refuse ``count`` designs (``what`` names where they come from) above MAX_DESIGNS."""
    if count > MAX_DESIGNS:
        raise ParamError('%s: %s designs, more than the %d a sweep allows '
                         '(crimp_twin.sweep.MAX_DESIGNS); split the study'
                         % (what, '%d' % count if count < 1e15 else '%.3g' % count,
                            MAX_DESIGNS))
    return count


# How the losses follow the piston in a design study: the three readings of the paper's
# Table 2 (docs/calibration.md, "design study"; docs/validation.md, "Where the paper's 30 %
# comes from"):
# 'physical': seal friction, leakage and viscous damping scale with the seal circumference
# (per-circumference parameters kept), piston mass and pump dead volume with its area;
# 'paper': the paper's procedure, only gear ratio, efficiency and piston diameter change
# (every loss, the piston mass and the dead volume keep their as-is absolute values);
# 'as-computed': 'paper' plus the slip that reproduces the paper's numbers: the cam
# torque keeps the as-is piston area (crimp_twin.model.reading, no parameter moved).
READINGS = ('physical', 'paper', 'as-computed')
# the two readings the reduced model's accuracy check covers (accuracy_designs)
SCALINGS = ('paper', 'physical')
PER_CIRCUMFERENCE = ('pump.piston_damping_per_circumference_n_s_per_m2',
                     'pump.seal_coulomb_friction_per_circumference_n_per_m',
                     'pump.seal_pressure_friction_per_circumference_m',
                     'pump.leakage_conductance_per_circumference_m2_per_pa_s')
PER_AREA = ('pump.piston_mass_kg', 'pump.dead_volume_m3')


def check_reading(reading):
    """Return ``reading`` if it is one of READINGS, else a ParamError naming them."""
    if reading not in READINGS:
        raise ParamError('reading must be one of %s, got %r' % ('/'.join(READINGS), reading))
    return reading


def reading_slip(doc, reading):
    """Return the model flag of ``reading`` for designs of the tool ``doc`` (Slip or None)."""
    if reading != 'as-computed':
        return None
    return Slip.as_computed(doc_value(doc, 'pump.piston_diameter_m'))


def doc_value(doc, key):
    node = doc
    for part in key.split('.'):
        node = node[part]
    return float(node['value'])


def design_overrides(doc, design, reading):
    """
    Return the overrides that turn the tool of ``doc`` into ``design`` ({key: value}).

    With a new ``pump.piston_diameter_m`` the losses follow ``reading`` (see READINGS;
    'as-computed' changes the parameters as 'paper' does, its slip is ``reading_slip``).
    """
    check_reading(reading)
    over = [(k, float(v)) for k, v in design.items()]
    if 'pump.piston_diameter_m' not in design:
        return over
    ratio = float(design['pump.piston_diameter_m']) / doc_value(doc, 'pump.piston_diameter_m')
    if reading in ('paper', 'as-computed'):
        over += [(k, doc_value(doc, k) / ratio) for k in PER_CIRCUMFERENCE]
    else:
        over += [(k, doc_value(doc, k) * ratio * ratio) for k in PER_AREA]
    return over


def table2(path=None, *, doc=None, reading='physical'):
    """
    Return (connector, designs, paper_points) of the Table 2 sweep file.

    Without ``doc`` the designs change only gear ratio, efficiency and piston diameter
    (the per-circumference losses scale with the piston, as 'physical' but for mass and
    dead volume); with ``doc`` the losses follow ``reading``.  Each design carries its
    ``reading`` (``run_design`` adds the as-computed slip from it).
    """
    check_reading(reading)
    path = path or os.path.join(config_dir(), TABLE2_FILE)
    table = read_yaml(path)
    try:
        check_design_count(len(table['designs']), path)
        designs = []
        for row in table['designs']:
            design = {'gear.ratio': float(row['gear_ratio']),
                      'gear.efficiency': float(row['efficiency']),
                      'pump.piston_diameter_m': float(row['piston_diameter_mm']) * 1e-3}
            over = (list(design.items()) if doc is None
                    else design_overrides(doc, design, reading))
            designs.append({'name': str(row['name']), 'overrides': over,
                            'reading': reading})
        points = [(k, dict(v)) for k, v in table.get('paper_points', {}).items()]
        return str(table['connector']), designs, points
    except ParamError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise ParamError('%s: malformed sweep file (%s)' % (path, exc)) from None


def grid(specs, reading='physical'):
    """
    Designs of the cartesian product of ``['KEY=V1,V2,...', ...]``.

    The overrides are the given values alone under every reading; 'as-computed' adds
    its slip (the cam torque keeps the piston area of the base file).
    """
    check_reading(reading)
    axes = []
    for spec in specs:
        if '=' not in spec:
            raise ParamError('--grid %r: expected KEY=V1,V2,...' % spec)
        key, values = spec.split('=', 1)
        key = key.strip()
        try:
            vals = [float(v) for v in values.split(',') if v.strip()]
        except ValueError:
            raise ParamError('--grid %r: values must be numbers' % spec) from None
        if not key or not vals:
            raise ParamError('--grid %r: needs a key and at least one value' % spec)
        axes.append([(key, v) for v in vals])
    check_design_count(math.prod(len(a) for a in axes),
                       '--grid %s' % ' x '.join(str(len(a)) for a in axes))
    designs = []
    for combo in itertools.product(*axes):
        name = ', '.join('%s=%g' % kv for kv in combo)
        designs.append({'name': name, 'overrides': list(combo), 'reading': reading})
    return designs


MODELS = ('full', 'reduced')


def run_design(doc, connector, design, model='full'):
    """
    Run one design (``{'name', 'overrides'}``) and return its row; never raises.

    A design that fails (bad value, integrator error) is a row with its ``error`` set,
    so one failing design does not stop the others.  ``model`` is 'full' (the
    integrated model of Eq. 17) or 'reduced' (the per-revolution averaged model,
    crimp_twin.model.reduced, and the full model for a design outside its validity:
    ``model_summary``); the row has the same keys either way, ``model`` the one that
    ran and ``fallback`` why, or None.  ``nonphysical`` marks a row whose electrical
    energy is below its connector work (``nonphysical``).
    """
    start = time.perf_counter()
    reading = design.get('reading', 'physical')
    row = {'name': design['name'], 'overrides': dict(design['overrides']), 'reading': reading}
    try:
        tool = ToolParams.from_mapping(apply_overrides(doc, design['overrides']))
        summary, ran, fallback = model_summary(tool, connector, model,
                                               reading_slip(doc, reading))
        budget = summary.energy_budget or None
        row.update({
            'model': ran, 'fallback': fallback,
            'gear_ratio': tool.gear.ratio, 'efficiency': tool.gear.efficiency,
            'piston_diameter_m': tool.pump.piston_diameter_m,
            'completed': summary.completed, 'reason': summary.reason,
            'energy_j': summary.energy_j, 'crimp_time_s': summary.crimp_time_s,
            'mean_motor_torque_nm': summary.mean_motor_torque_nm,
            'crimps_per_charge': summary.crimps_per_charge,
            'ram_force_at_cutoff_n': summary.ram_force_at_cutoff_n,
            'piston_damping_loss_j': summary.losses_j['piston_damping_j'],
            'seal_friction_loss_j': summary.losses_j['seal_friction_j'],
            'leakage_loss_j': summary.losses_j['leakage_j'],
            'gear_loss_j': summary.losses_j['gear_j'],
            'application_work_j': summary.losses_j['application_work_j'],
            'mean_motor_speed_rad_s': summary.mean_motor_speed_rad_s,
            'energy_budget': budget,
            'lower_bound_j': budget['lower_bound_j'] if budget else None,
            'nonphysical': nonphysical(summary.energy_j,
                                       summary.losses_j['application_work_j']),
            'error': None,
        })
    except Exception as exc:  # noqa: B902  (one failing design must not stop the rest)
        row.update({'completed': False, 'error': '%s: %s' % (type(exc).__name__, exc)})
    row['wall_time_s'] = time.perf_counter() - start
    return row


def nonphysical(energy_j, connector_work_j):
    """
    Tell if a crimp drew less electrical energy than the work it did on the connector.

    No motor, gear or pump delivers more work than it draws: such a row is non-physical
    (the as-computed reading's slip creates hydraulic work the cam torque does not
    carry; docs/validation.md).
    """
    return bool(energy_j < connector_work_j)


def model_summary(tool, connector, model='full', slip=None):
    """
    Return (CrimpSummary, the model that ran, why it is not the one asked, or None).

    'reduced' runs the reduced model and, where the design is outside its validity
    (``model.reduced.Validity``), the full model instead: the reason says why.
    """
    if model != 'reduced':
        return crimp_summary(tool, connector, model, slip), model, None
    summary, check = reduced_crimp(tool, connector, slip=slip)
    if check.valid:
        return summary, 'reduced', None
    return (crimp_summary(tool, connector, 'full', slip), 'full',
            "outside the reduced model's validity (%s)" % check.reason)


def crimp_summary(tool, connector, model='full', slip=None):
    """
    Return the CrimpSummary of one crimp of ``tool`` with the chosen model.

    ``slip`` (crimp_twin.model.reading.Slip) runs the as-computed reading.  The energy
    budget is the full model's (the reduced model's summary has none).
    """
    if model == 'reduced':
        return run_crimp_reduced(tool, connector, slip=slip)
    if model != 'full':
        raise ParamError('model must be one of %s, got %r' % ('/'.join(MODELS), model))
    return run_crimp(tool, connector, slip=slip)[0]


def _failed_row(design, error):
    return {'name': design['name'], 'overrides': dict(design['overrides']),
            'completed': False, 'error': error, 'wall_time_s': float('nan')}


def _progress(done, total, stream):
    width = 30
    filled = int(width * done / total) if total else width
    stream.write('\r[%s%s] %d/%d designs' % ('#' * filled, '.' * (width - filled), done, total))
    stream.flush()


def local_cluster(jobs):
    """
    Start a dask LocalCluster of ``jobs`` single-threaded worker processes.

    Everything binds to 127.0.0.1: the scheduler, the nannies, the workers and the
    scheduler's HTTP server (health and metrics routes; the dashboard itself is off),
    that one on a free port so that two sweeps on one host do not collide.  Returns the
    cluster (a context manager).
    """
    # dask only for a parallel run (the optional extra crimp_twin[dask])
    from distributed import LocalCluster
    return LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                        host='127.0.0.1', dashboard_address=None,
                        scheduler_kwargs={'dashboard_address': '127.0.0.1:0'},
                        worker_dashboard_address=None, silence_logs=logging.ERROR)


# What a local dask cluster costs before it returns its first result [s]: starting the
# scheduler and workers (about 2.6 s on the 2-core bench machine, bench/design_bench.py)
# and each worker loading the compiled kernels.  A sweep whose remaining designs would
# take less than this (and their share on the workers) stays in this process.
LOCAL_CLUSTER_COST_S = 5.0
# Designs run in this process to time one before choosing.
PROBE_DESIGNS = 5
PATHS = ('auto', 'dask', 'process')


def idle_cores():
    """Return the cores not busy with other work: cores - (1-minute load - this process)."""
    cores = os.cpu_count() or 1
    try:
        load = os.getloadavg()[0]
    except OSError:
        return float(cores)
    return min(float(cores), max(1.0, cores - max(load - 1.0, 0.0)))


def choose_path(per_design_s, remaining, jobs, idle=None):
    """
    Return 'process' or 'dask' for ``remaining`` designs of ``per_design_s`` each.

    The designs take remaining x per_design_s in this process, and about
    LOCAL_CLUSTER_COST_S + that / w on a local cluster, where w is ``jobs`` workers but
    at most the ``idle`` cores (default ``idle_cores()``): on a busy machine extra worker
    processes only share the same cores.
    """
    serial = per_design_s * remaining
    workers = min(float(jobs), idle_cores() if idle is None else float(idle))
    return 'dask' if LOCAL_CLUSTER_COST_S + serial / workers < serial else 'process'


def run_sweep(doc, connector, designs, *, jobs=None, progress=None, scheduler=None,
              model='full', path='auto', note=None):
    """
    Run every design (a list of {'name', 'overrides'}) on ``connector``.

    Parameters
    ----------
    doc : dict
        The raw parameter document (overrides are applied to it per design).
    connector : str
        Application load.
    designs : list of dict
        Designs to run.
    jobs : int, optional
        Worker processes of the local dask cluster (default: the number of cores, or 1
        without dask, the optional extra ``crimp_twin[dask]``); 1 runs the designs in
        this process.
    progress : file, optional
        Stream for a progress bar (e.g. sys.stderr on a terminal).
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://host:8786``): run on that
        cluster instead of a local one; ``jobs`` is then ignored.  The connection
        (``crimp_twin.cluster.connect_scheduler``) fails within 10 s, and trusts the
        scheduler with pickles: it can run code on this machine.
    model : str
        'full' or 'reduced' (see ``run_design``).
    path : str
        Where the designs of a local sweep (``jobs`` > 1, no ``scheduler``) run:
        'auto' times the first designs here and starts a local cluster only when the
        rest would finish sooner on it (``choose_path``: a 1000-design reduced-model
        grid, ~5 ms a design, stays in this process); 'dask' or 'process' force one.
    note : callable, optional
        Receives one line saying where the designs ran and why.

    Returns
    -------
    list of dict
        One row per design, in the given order.  The figures do not depend on where a
        design ran: every design is one deterministic, single-threaded computation.

    """
    if model not in MODELS:
        raise ParamError('model must be one of %s, got %r' % ('/'.join(MODELS), model))
    if not jobs and scheduler is None and not have_dask():
        jobs = 1  # the default without the optional dask extra: run here
    if path not in PATHS:
        raise ParamError('path must be one of %s, got %r' % ('/'.join(PATHS), path))
    jobs = jobs or os.cpu_count() or 1
    rows = [None] * len(designs)
    note = note or (lambda line: None)
    first = 0
    if scheduler is None and (jobs == 1 or len(designs) <= 1 or path == 'process'):
        where = 'process'
        note('%d designs in this process (%s)' % (
            len(designs), 'path process' if path == 'process' else 'one job'))
    elif scheduler is None and path == 'auto':
        if not have_dask():  # asked for workers: say at once that there are none
            raise _no_dask(scheduler, jobs)
        first = min(PROBE_DESIGNS, len(designs))
        times = []
        for i in range(first):
            start = time.perf_counter()
            rows[i] = run_design(doc, connector, designs[i], model)
            times.append(time.perf_counter() - start)
            if progress:
                _progress(i + 1, len(designs), progress)
        per = sorted(times)[len(times) // 2]  # the median: the first also loads kernels
        idle = idle_cores()
        workers = min(float(jobs), idle)
        where = choose_path(per, len(designs) - first, jobs, idle)
        note('%d designs %s: %.1f ms a design, %d left: %.1f s in this process against '
             'about %.0f s + %.1f s on %d local dask workers (%.1f idle cores)'
             % (len(designs), 'in this process' if where == 'process' else 'on dask',
                1e3 * per, len(designs) - first, per * (len(designs) - first),
                LOCAL_CLUSTER_COST_S, per * (len(designs) - first) / workers, jobs, idle))
    else:
        where = 'dask'
        note('%d designs on dask (%s)' % (len(designs), 'scheduler %s' % scheduler
                                          if scheduler else 'path dask'))
    if where == 'process':
        for i in range(first, len(designs)):
            rows[i] = run_design(doc, connector, designs[i], model)
            if progress:
                _progress(i + 1, len(designs), progress)
    elif first < len(designs):
        rest = designs[first:]
        rest_rows = [None] * len(rest)
        _run_dask(doc, connector, rest, rest_rows, jobs=jobs, progress=progress,
                  scheduler=scheduler, model=model, done_before=first,
                  total=len(designs))
        rows[first:] = rest_rows
    if progress:
        progress.write('\n')
    fell = [r for r in rows if r.get('fallback')]
    if fell:
        note("%d of %d designs outside the reduced model's validity ran on the full model "
             '(first: %s: %s)' % (len(fell), len(rows), fell[0]['name'], fell[0]['fallback']))
    return rows


def run_designs(doc, connector, designs, model='full'):
    """Run several designs in one task (``run_design`` each); return their rows."""
    return [run_design(doc, connector, d, model) for d in designs]


def batch_size(model, n_designs, slots):
    """
    Return the number of designs per dask task.

    One for the full model (a crimp is ~0.3 s); for the reduced model (~5 ms) enough to
    hide the per-task overhead, while leaving at least four tasks per worker slot to
    balance the load.
    """
    if model != 'reduced':
        return 1
    return max(1, min(50, n_designs // (4 * slots)))


def _no_dask(scheduler, jobs):
    return ParamError('%s needs dask, which is not installed: pip install crimp_twin[dask] '
                      '(or run in this process with --jobs 1)'
                      % ('--scheduler' if scheduler else '--jobs %d' % jobs))


def have_dask():
    """Return True if dask's distributed scheduler (the extra crimp_twin[dask]) imports."""
    return importlib.util.find_spec('distributed') is not None


def _run_dask(doc, connector, designs, rows, *, jobs, progress, scheduler, model,
              done_before=0, total=None):
    """Fill ``rows`` by running the designs as dask futures (local or remote cluster)."""
    try:
        from distributed import as_completed, Client
    except ImportError:
        raise _no_dask(scheduler, jobs) from None
    if scheduler is None:
        cluster = local_cluster(min(jobs, len(designs)))
        client = Client(cluster)
    else:
        cluster = None
        client = connect_scheduler(scheduler)  # deadline, greeting and worker check
    try:
        shared = client.scatter(doc, broadcast=True)
        slots = max(1, sum(client.nthreads().values()))
        size = batch_size(model, len(designs), slots)
        futures = {}
        for lo in range(0, len(designs), size):
            idx = list(range(lo, min(lo + size, len(designs))))
            fut = client.submit(run_designs, shared, connector, [designs[i] for i in idx],
                                model, pure=False)
            futures[fut] = idx
        done = done_before
        total = len(designs) + done_before if total is None else total
        for fut in as_completed(futures):
            idx = futures[fut]
            try:
                for i, row in zip(idx, fut.result()):
                    rows[i] = row
            except Exception as exc:  # noqa: B902  (a lost worker fails its designs only)
                for i in idx:
                    rows[i] = _failed_row(designs[i], '%s: %s' % (type(exc).__name__, exc))
            done += len(idx)
            if progress:
                _progress(done, total, progress)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def monotonic_decrease(rows, key):
    """
    Return True when ``key`` falls strictly from row to row, in the given order.

    A design that reached no cutoff within the time limit reports its figures at the
    limit, lower bounds of the true ones; the check holds for them when they already
    exceed the next design's value.  A design that failed with an error fails it.
    """
    vals = [r.get(key, math.nan) for r in rows]
    if any(r.get('error') or not math.isfinite(v) for r, v in zip(rows, vals)):
        return False
    for prev, a, b, nxt in zip(rows, vals, vals[1:], rows[1:]):
        if not nxt.get('completed'):
            return False  # an upper design point that is only a lower bound proves nothing
        if not b < a:
            return False
    return True


# The main parameters of the reduced model's accuracy check, perturbed by +-20 % (only
# +20 % where -20 % is refused: c_is K_b >= 1), with the keys that move together.
PERTURBED = (
    (('gear.ratio',), (-0.2, 0.2)),
    (('pump.piston_diameter_m',), (-0.2, 0.2)),
    (('pump.eccentric_m',), (-0.2, 0.2)),
    (('pump.dead_volume_m3',), (-0.2, 0.2)),
    (('pump.piston_mass_kg',), (-0.2, 0.2)),
    (('pump.piston_damping_per_circumference_n_s_per_m2',), (-0.2, 0.2)),
    (('pump.seal_coulomb_friction_per_circumference_n_per_m',), (-0.2, 0.2)),
    (('pump.seal_pressure_friction_per_circumference_m',), (-0.2, 0.2)),
    (('pump.leakage_conductance_per_circumference_m2_per_pa_s',), (-0.2, 0.2)),
    (('motor.resistance_ohm',), (-0.2, 0.2)),
    (('motor.back_emf_v_s_per_rad', 'motor.torque_constant_n_m_per_a'), (0.2,)),
    (('motor.current_slope_a_per_n_m',), (0.2,)),
    (('motor.current_offset_a',), (-0.2, 0.2)),
    (('fluid.air_fraction',), (-0.2, 0.2)),
    (('cylinder.dead_volume_m3',), (-0.2, 0.2)),
    (('battery.nominal_voltage_v',), (-0.2, 0.2)),
)


def accuracy_designs(doc):
    """
    Designs on which the reduced model is held against the full one.

    The Table 2 designs with both design-study scalings, then each PERTURBED parameter
    of the as-is tool at +-20 %.  Returns a list of {'name', 'overrides', 'group'}.
    """
    designs = []
    for scaling in SCALINGS:
        for d in table2(doc=doc, reading=scaling)[1]:
            designs.append(dict(d, name='%s (%s)' % (d['name'], scaling),
                                group='table2-%s' % scaling))
    for keys, steps in PERTURBED:
        for step in steps:
            over = [(k, doc_value(doc, k) * (1.0 + step)) for k in keys]
            designs.append({'name': '%s %+d %%' % (keys[0], round(100 * step)),
                            'overrides': over, 'group': 'perturbed'})
    return designs


# The design variables of the reduced model's validity study beside the parameter bounds
# of the file: the optimiser's default ranges and the battery from a nearly flat
# five-cell pack (3.0 V a cell) to a full one (4.2 V).
STUDY_RANGES = (('gear.ratio', 7.5, 30.0), ('pump.piston_diameter_m', 5.6e-3, 11.3e-3),
                ('battery.nominal_voltage_v', 15.0, 21.0))


def efficiency_of_ratio(ratio, table=None):
    """Gear-train efficiency at ``ratio``, interpolated in Table 2 (clamped at its ends)."""
    table = table or table2()[1]
    pts = sorted({(dict(d['overrides'])['gear.ratio'], dict(d['overrides'])['gear.efficiency'])
                  for d in table})
    return float(np.interp(ratio, [p[0] for p in pts], [p[1] for p in pts]))


def random_designs(doc, count, seed):
    """
    Return ``count`` designs drawn uniformly inside the parameter bounds (seeded).

    Every entry of ``doc`` that declares bounds (``config.bounded_parameters``) and the
    STUDY_RANGES are drawn independently; the torque constant follows the back-emf
    constant (SI), the gear efficiency the gear ratio as Table 2 has it.  A draw the
    parameter checks refuse (c_is K_b < 1) is drawn again.
    """
    rng = np.random.default_rng(seed)
    bounds = [(k, lo, hi) for k, (_, lo, hi, _) in bounded_parameters(doc).items()]
    designs = []
    while len(designs) < count:
        over = {k: float(rng.uniform(lo, hi)) for k, lo, hi in bounds + list(STUDY_RANGES)}
        over['motor.torque_constant_n_m_per_a'] = over['motor.back_emf_v_s_per_rad']
        over['gear.efficiency'] = efficiency_of_ratio(over['gear.ratio'])
        try:
            ToolParams.from_mapping(apply_overrides(doc, list(over.items())))
        except ParamError:
            continue
        designs.append({'name': 'random %d' % (len(designs) + 1),
                        'overrides': list(over.items())})
    return designs
