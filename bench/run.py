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
Benchmark of the compiled hot path (``make bench``): prints and writes JSON.

Measures, on one core unless stated:

* the as-is 750 MCM crimp, cold (fresh numba cache: compile included) and warm;
* start-up: ``crimp`` command start to its first integration step, cache warm;
* the Table 2 sweep with 2 jobs;
* peak resident memory of a full crimp recorded at 1 kHz;
* the same model through ``scipy.integrate.solve_ivp(method='LSODA')`` with the
  plain-Python right-hand side (NUMBA_DISABLE_JIT=1), over a segment of the crimp,
  and the speed-up of the compiled path as a ratio of real-time factors;
* the design-exploration figures of bench/design_bench.py (reduced model, 1000-design
  grids, dask overhead), unless ``--no-design``;
* the first starts by install route of bench/install_bench.py (cold after a colcon build,
  cold after pip install, warm; sim ready time), unless ``--no-first-start``;
* bench/solver_bench.py: the integrator's profile (steps per pump revolution, rejected
  steps, cost of the right-hand side, the Jacobian and the LU, output sampling), the
  crimp's accuracy against the tight-tolerance reference, and the twin beside LSODA and
  SUNDIALS CVODE on the compiled kernels (1 s and full-crimp segments), unless
  ``--no-solvers``.

Each measurement runs in a fresh subprocess so caches and memory are honest.
"""

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CRIMP = r"""
import json, resource, sys, time
t0 = time.perf_counter()
from crimp_twin.config import DEFAULT_CONNECTOR, load_tool
from crimp_twin.model.crimp import run_crimp
tool = load_tool()
s, r = run_crimp(tool, DEFAULT_CONNECTOR)
print(json.dumps({'wall_s': s.wall_time_s, 'sim_s': s.simulated_time_s,
                  'crimp_time_s': s.crimp_time_s, 'energy_j': s.energy_j,
                  'steps': s.steps, 'rows': int(r.t.size),
                  'process_s': time.perf_counter() - t0,
                  'maxrss_mb': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""

STARTUP = r"""
import json, sys, time
t0 = float(sys.argv[1])
import crimp_twin.model.driver as drv
orig = drv.run
first = []
def wrapped(*a, **k):
    if not first:
        first.append(time.time())
    return orig(*a, **k)
drv.run = wrapped
from crimp_twin.cli import crimp
crimp.main(['--quiet', '--time-limit', '0.01'])
print(json.dumps({'startup_s': first[0] - t0}))
"""

LSODA = r"""
import json, sys, time
import numpy as np
from scipy.integrate import solve_ivp
from crimp_twin.config import DEFAULT_CONNECTOR, load_tool
from crimp_twin.model import rhs
from crimp_twin.model.params import pack
from crimp_twin.model.simulate import initial_state, tolerances
seg = float(sys.argv[1])
tool = load_tool()
prm = pack(tool, DEFAULT_CONNECTOR)
rtol, atol = tolerances(tool)
u = np.array([1.0, tool.battery.nominal_voltage_v, 0.0])
calls = [0]
def f(t, x):
    calls[0] += 1
    return rhs.rhs(t, x, u, prm)
t0 = time.perf_counter()
sol = solve_ivp(f, (0.0, seg), initial_state(tool), method='LSODA', rtol=rtol, atol=atol)
wall = time.perf_counter() - t0
print(json.dumps({'segment_s': seg, 'wall_s': wall, 'success': bool(sol.success),
                  'rhs_calls': calls[0], 'steps': int(sol.t.size),
                  'energy_j': float(sol.y[11, -1])}))
"""

SEGMENT = r"""
import json, sys
from crimp_twin.config import DEFAULT_CONNECTOR, load_tool
from crimp_twin.model.simulate import InputSchedule, simulate
seg = float(sys.argv[1])
tool = load_tool()
simulate(tool, DEFAULT_CONNECTOR, InputSchedule.constant(), 0.01)
r = simulate(tool, DEFAULT_CONNECTOR, InputSchedule.constant(), seg)
print(json.dumps({'segment_s': seg, 'wall_s': r.wall_time_s, 'energy_j': float(r.x[-1, 11])}))
"""


def _py(code, *args, env_extra=None, timeout=3600, root=ROOT):
    env = dict(os.environ)
    env['PYTHONPATH'] = root + os.pathsep + env.get('PYTHONPATH', '')
    env.update(env_extra or {})
    # in ``root``: ``python -c`` puts its working folder first on sys.path, so a process
    # started in this checkout imported its crimp_twin (and its warm cache) whatever
    # PYTHONPATH said
    out = subprocess.run([sys.executable, '-c', code, *args], env=env, capture_output=True,
                         text=True, timeout=timeout, cwd=root)
    if out.returncode != 0:
        raise SystemExit('benchmark step failed:\n' + out.stderr[-2000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def _cold_crimp():
    """
    Run the crimp in a process that compiles every kernel (sources copied, no cache).

    An empty NUMBA_CACHE_DIR is not enough: crimp_twin seeds it from the sources' own
    cache when that holds kernels for this machine (a read-only install's route), and a
    checkout that ran the tests has one.
    """
    with tempfile.TemporaryDirectory() as tree:
        skip = shutil.ignore_patterns('__pycache__', '*.pyc')
        for name in ('crimp_twin', 'config'):
            shutil.copytree(os.path.join(ROOT, name), os.path.join(tree, name), ignore=skip)
        env_extra = {'NUMBA_CACHE_DIR': '', 'HOME': tree}
        return _py(CRIMP, env_extra=env_extra, root=tree)


def merge_into_file(path, new):
    """Merge ``new`` into the results file ``path`` (``merge_results``), written atomically."""
    import install_bench
    merged = {}
    if os.path.isfile(path):
        with open(path, encoding='utf-8') as fh:
            merged = json.load(fh)
    install_bench.write_json(path, merge_results(merged, new))


def merge_results(old, new):
    """
    Return the results file ``old`` with this run's ``new`` figures in it.

    A key this run measured replaces its figures one level down: the subkeys it wrote
    replace theirs, and the others (a before figure kept for comparison, a case another
    bench adds, such as node_bench's node_tick) stay as they were.
    """
    merged = dict(old)
    for key, value in new.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = dict(merged[key], **value)
        else:
            merged[key] = value
    return merged


def machine():
    info = {'python': platform.python_version(), 'platform': platform.platform(),
            'processor': platform.processor() or platform.machine(), 'cores': os.cpu_count()}
    try:
        with open('/proc/cpuinfo') as fh:
            for line in fh:
                if line.startswith('model name'):
                    info['cpu'] = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        import numba
        import numpy
        import scipy
        info.update(numba=numba.__version__, numpy=numpy.__version__, scipy=scipy.__version__)
    except ImportError:
        pass
    return info


def _bench_script(name):
    """Run bench/NAME in a subprocess; return its standard output."""
    out = subprocess.run([sys.executable, os.path.join(ROOT, 'bench', name)],
                         env=dict(os.environ, PYTHONPATH=ROOT), capture_output=True,
                         text=True, timeout=7200)
    if out.returncode != 0:
        raise SystemExit('%s failed:\n%s' % (name, out.stderr[-2000:]))
    return out.stdout


def solver_lines(res):
    """Summary lines of bench/solver_bench.py's figures."""
    lines = []
    p = res.get('integrator_profile')
    if p:
        lines.append('integrator: %d steps, %d rejected (%.0f %% of attempts), %.0f steps and '
                     '%.0f attempts per pump revolution; per attempt %.0f %% right-hand sides, '
                     '%.0f %% LU and solves; output at 1 kHz %.0f %% of the run'
                     % (p['steps'], p['rejected'], 100 * p['rejected_share'],
                        p['steps_per_revolution'], p['attempts_per_revolution'],
                        100 * p['share_of_attempt']['rhs_and_jacobian'],
                        100 * p['share_of_attempt']['factor_and_solves'],
                        100 * p['output_sampling_share']))
    a = res.get('crimp_accuracy')
    if a:
        lines.append('accuracy against rtol %g: crimp time %.1e, energy %.1e (target 1e-3)'
                     % (a['reference_rtol'], a['crimp_time_rel_error'], a['energy_rel_error']))
    s = res.get('solvers')
    if s:
        if 'cvode_skipped' in s:
            lines.append(s['cvode_skipped'])
        for seg in ('segment_1s', 'full_crimp'):
            row = s[seg]
            for label in ('twin_rodas4', 'lsoda_compiled_rhs', 'cvode_bdf_compiled_rhs'):
                if label in row:
                    r = row[label]
                    lines.append('%-10s %-24s real-time factor (CPU) %7.1f, %7d steps, %8d rhs, '
                                 'energy error %.1e' % (seg, label, r['real_time_factor_cpu'],
                                                        r['steps'], r['rhs_evaluations'],
                                                        r['energy_rel_error']))
    return '\n'.join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description='crimp_twin benchmark')
    ap.add_argument('--out', default=os.path.join(ROOT, 'bench', 'results.json'))
    ap.add_argument('--lsoda-segment', type=float, default=1.0,
                    help='simulated seconds of the crimp run through LSODA (default 1.0)')
    ap.add_argument('--repeat', type=int, default=3, help='warm crimp repetitions')
    ap.add_argument('--no-design', action='store_true',
                    help='skip the design-exploration benchmarks (bench/design_bench.py)')
    ap.add_argument('--no-first-start', action='store_true',
                    help='skip the first starts by install route (bench/install_bench.py)')
    ap.add_argument('--no-solvers', action='store_true',
                    help='skip the integrator profile and the LSODA/CVODE comparison '
                    '(bench/solver_bench.py)')
    args = ap.parse_args(argv)
    res = {'machine': machine(), 'date': time.strftime('%Y-%m-%d %H:%M:%S')}
    print('machine: %s' % json.dumps(res['machine']))

    with tempfile.TemporaryDirectory() as cache:
        cold = _cold_crimp()
        warm = [_py(CRIMP, env_extra={'NUMBA_CACHE_DIR': cache}) for _ in range(args.repeat)]
        startup = [_py(STARTUP, repr(time.time()), env_extra={'NUMBA_CACHE_DIR': cache})
                   for _ in range(3)]
        seg = _py(SEGMENT, str(args.lsoda_segment), env_extra={'NUMBA_CACHE_DIR': cache})
        start = time.perf_counter()
        env = dict(os.environ, PYTHONPATH=ROOT, NUMBA_CACHE_DIR=cache)
        out = subprocess.run([sys.executable, '-m', 'crimp_twin', 'sweep', '--jobs', '2',
                              '--json', '-', '--quiet'], env=env, capture_output=True,
                             text=True, timeout=3600)
        sweep_process = time.perf_counter() - start
        sweep = json.loads(out.stdout)
    best = min(warm, key=lambda w: w['wall_s'])
    res['crimp_cold'] = dict(cold, real_time_factor=cold['sim_s'] / cold['process_s'])
    res['crimp_warm'] = dict(best, real_time_factor=best['sim_s'] / best['wall_s'],
                             all_wall_s=[w['wall_s'] for w in warm])
    res['startup_s'] = min(s['startup_s'] for s in startup)
    res['sweep'] = {'wall_s': sweep['wall_time_s'], 'process_s': sweep_process, 'jobs': 2,
                    'designs': len(sweep['designs']), 'energy_decreasing':
                    sweep['energy_decreasing'], 'time_decreasing': sweep['time_decreasing']}
    # a crimp with the compiled code cached (every run after the first); the first run
    # of a fresh install also holds LLVM while it compiles, reported separately
    res['memory_peak_mb'] = max(w['maxrss_mb'] for w in warm)
    res['memory_first_run_compiling_mb'] = cold['maxrss_mb']
    lsoda = _py(LSODA, str(args.lsoda_segment), env_extra={'NUMBA_DISABLE_JIT': '1'})
    lsoda['real_time_factor'] = lsoda['segment_s'] / lsoda['wall_s']
    res['lsoda_plain_python'] = lsoda
    res['compiled_segment'] = dict(seg, real_time_factor=seg['segment_s'] / seg['wall_s'])
    res['speedup_vs_lsoda'] = (res['compiled_segment']['real_time_factor']
                               / lsoda['real_time_factor'])

    print('as-is 750 MCM crimp (%.2f s simulated, %d steps, %d rows at 1 kHz):'
          % (best['sim_s'], best['steps'], best['rows']))
    print('  warm: %.3f s wall, real-time factor %.1f (target >= 20)'
          % (best['wall_s'], res['crimp_warm']['real_time_factor']))
    print('  cold: %.2f s for the whole process incl. compile, real-time factor %.1f'
          % (cold['process_s'], res['crimp_cold']['real_time_factor']))
    print('  start-up to the first integration step (cache warm): %.2f s (target < 3)'
          % res['startup_s'])
    print('  peak resident memory: %.0f MB (target < 200); first run, compiling: %.0f MB'
          % (res['memory_peak_mb'], res['memory_first_run_compiling_mb']))
    print('Table 2 sweep, 11 designs, 2 jobs: %.2f s (target < 10); monotonic energy %s, '
          'time %s' % (sweep['wall_time_s'], sweep['energy_decreasing'],
                       sweep['time_decreasing']))
    print('LSODA, plain-Python RHS, first %.2f s of the crimp: %.1f s wall, real-time factor '
          '%.4f; compiled Rodas4 same segment: real-time factor %.1f; speed-up %.0f x'
          % (lsoda['segment_s'], lsoda['wall_s'], lsoda['real_time_factor'],
             res['compiled_segment']['real_time_factor'], res['speedup_vs_lsoda']))
    if not args.no_design:
        # reduced model, 1000-design grids, dask overhead: in a subprocess, as the rest
        text = _bench_script('design_bench.py')
        print(text[:text.index('{')].rstrip())
        res['design_exploration'] = json.loads(text[text.index('{'):])
    if not args.no_solvers:
        solver = json.loads(_bench_script('solver_bench.py'))
        basis = solver.pop('basis', None)  # what its figures are: said in each of them
        for value in solver.values():
            if basis and isinstance(value, dict):
                value.setdefault('basis', basis)
        res.update(solver)
        print(solver_lines(solver))
    import install_bench  # bench/, beside this script
    if not args.no_first_start:
        res['first_start'] = install_bench.measure()
        install_bench.report(res['first_start'])
    merged = {}
    if os.path.isfile(args.out):
        try:
            with open(args.out, encoding='utf-8') as fh:
                merged = json.load(fh)
        except ValueError:
            merged = {}
    install_bench.write_json(args.out, merge_results(merged, res))
    print('written %s' % args.out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
