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
First starts by install route (``make bench``; also alone): what a new user waits for.

* after a colcon build (which compiles the kernels, setup.py): the build's time, with
  and without the compile (CRIMP_TWIN_COMPILE=0), the first and second installed
  ``crimp`` process (empty HOME), and the installed ``sim`` from its start to its
  "ready" log line;
* after ``pip install`` of the wheel into a fresh prefix: the first ``crimp-twin crimp``
  (which compiles, saying so) and the second; and in another fresh prefix docs/install.md's
  route, ``crimp-twin compile`` and then the first ``crimp-twin crimp``.

Each figure is one fresh process, timed from outside.  Writes the key ``first_start`` of
bench/results.json (the other keys are left as they are) unless ``--no-write``.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
CRIMP_ARGS = ['crimp', '--quiet']
READY = ']: ready: '


def _clean_env(home, **extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ('PYTHONPATH', 'AMENT_PREFIX_PATH', 'NUMBA_CACHE_DIR',
                        'NUMBA_DISABLE_JIT', 'CRIMP_TWIN_COMPILE')}
    env.update(HOME=home, **extra)
    return env


def _timed(argv, env, cwd, timeout=3600):
    start = time.perf_counter()
    done = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)
    if done.returncode != 0:
        raise SystemExit('%s failed:\n%s' % (' '.join(argv), (done.stdout + done.stderr)[-2000:]))
    return time.perf_counter() - start


def colcon_build(ws, env, compile_kernels=True):
    """Build both packages as `make build` does (the venv's ROS wheels the underlay)."""
    exe = shutil.which('colcon') or os.path.join(os.path.dirname(sys.executable), 'colcon')
    venv = sys.prefix
    env = dict(env, CRIMP_TWIN_COMPILE='1' if compile_kernels else '0',
               PATH=os.path.join(venv, 'bin') + os.pathsep + env.get('PATH', ''),
               AMENT_PREFIX_PATH=venv, CMAKE_PREFIX_PATH=venv)
    return _timed([exe, '--log-base', os.path.join(ws, 'log'), 'build', '--merge-install',
                   '--base-paths', ROOT, os.path.join(ROOT, 'crimp_twin_interfaces'),
                   '--build-base', os.path.join(ws, 'build'),
                   '--install-base', os.path.join(ws, 'install'),
                   '--cmake-args', '-DBUILD_TESTING=OFF',
                   '-DPython3_EXECUTABLE=%s' % sys.executable], env, ws)


def sim_ready_s(install, env, cwd, timeout=600):
    """Start the installed sim; return the seconds to its 'ready' log line."""
    from crimp_twin.rosenv import pin_to_localhost
    env = dict(_clean_env(env['HOME']), PYTHONPATH=env['PYTHONPATH'], AMENT_PREFIX_PATH=install,
               **{k: v for k, v in pin_to_localhost(None).items() if k.startswith('ROS_')})
    log = os.path.join(cwd, 'sim.log')
    start = time.perf_counter()
    with open(log, 'w') as out:
        proc = subprocess.Popen([os.path.join(install, 'lib', 'crimp_twin', 'sim')], env=env,
                                cwd=cwd, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)
    try:
        while True:
            with open(log, 'r', errors='replace') as fh:
                if READY in fh.read():
                    return time.perf_counter() - start
            if proc.poll() is not None or time.perf_counter() - start > timeout:
                with open(log, 'r', errors='replace') as fh:
                    raise SystemExit('sim did not get ready:\n' + fh.read()[-2000:])
            time.sleep(0.02)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 2)  # SIGINT, its own session only
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, 9)
                proc.wait()


def after_build(tmp):
    home = os.path.join(tmp, 'home')
    os.makedirs(home)
    env = _clean_env(home)
    plain = os.path.join(tmp, 'ws_plain')
    os.makedirs(plain)
    build_plain = colcon_build(plain, env, compile_kernels=False)
    ws = os.path.join(tmp, 'ws')
    os.makedirs(ws)
    build = colcon_build(ws, env)
    install = os.path.join(ws, 'install')
    site = os.path.join(install, 'lib', 'python%d.%d' % sys.version_info[:2], 'site-packages')
    run_env = dict(env, PYTHONPATH=site)
    crimp = [os.path.join(install, 'lib', 'crimp_twin', 'crimp')] + CRIMP_ARGS[1:]
    first = _timed(crimp, run_env, tmp)
    second = _timed(crimp, run_env, tmp)
    ready = sim_ready_s(install, run_env, tmp)
    with open(os.path.join(tmp, 'sim.log'), 'r', errors='replace') as fh:
        action = 'crimp_twin_interfaces is not installed' not in fh.read()
    return {'colcon_build_s': build, 'colcon_build_without_compile_s': build_plain,
            'compile_in_build_s': build - build_plain,
            'first_crimp_s': first, 'second_crimp_s': second,
            'first_over_second': first / second, 'sim_ready_s': ready,
            'sim_with_crimp_action': action,
            # the kernels came from the install tree (HOME gets ROS logs, no numba cache)
            'user_numba_cache_made': os.path.exists(os.path.join(home, '.cache', 'crimp_twin'))}


def after_pip(tmp):
    home = os.path.join(tmp, 'home_pip')
    os.makedirs(home)
    env = _clean_env(home)
    src = os.path.join(tmp, 'src')
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        '.venv', '.git', 'build', 'install', 'log', 'out', '__pycache__', 'bench', 'docs',
        '*.egg-info', '.pytest_cache'))
    dist = os.path.join(tmp, 'dist')
    pip = [sys.executable, '-m', 'pip']
    # as `pip install .` does: in an isolated build environment
    _timed(pip + ['wheel', '--no-deps', '-q', '-w', dist, src], env, tmp)
    wheel = [os.path.join(dist, n) for n in os.listdir(dist) if n.endswith('.whl')][0]
    prefix = os.path.join(tmp, 'prefix')
    install = _timed(pip + ['install', '--no-deps', '--no-index', '-q', '--prefix', prefix,
                            wheel], env, tmp)
    site = os.path.join(prefix, 'lib', 'python%d.%d' % sys.version_info[:2], 'site-packages')
    run_env = dict(env, PYTHONPATH=site)
    crimp = [os.path.join(prefix, 'bin', 'crimp-twin')] + CRIMP_ARGS
    first = _timed(crimp, run_env, tmp)
    second = _timed(crimp, run_env, tmp)
    # docs/install.md's pip route: `crimp-twin compile` once, then the tools (a fresh prefix)
    prefix = os.path.join(tmp, 'prefix_compiled')
    _timed(pip + ['install', '--no-deps', '--no-index', '-q', '--prefix', prefix, wheel],
           env, tmp)
    site = os.path.join(prefix, 'lib', 'python%d.%d' % sys.version_info[:2], 'site-packages')
    run_env = dict(env, PYTHONPATH=site)
    exe = os.path.join(prefix, 'bin', 'crimp-twin')
    compile_s = _timed([exe, 'compile'], run_env, tmp)
    after_compile = _timed([exe] + CRIMP_ARGS, run_env, tmp)
    return {'pip_install_s': install, 'first_crimp_s': first, 'second_crimp_s': second,
            'first_over_second': first / second, 'compile_s': compile_s,
            'first_crimp_after_compile_s': after_compile}


def measure():
    with tempfile.TemporaryDirectory(prefix='crimp_first_start_') as tmp:
        res = {'after_build': after_build(tmp)}
        print('after a colcon build: %s' % json.dumps(res['after_build']), flush=True)
        res['after_pip'] = after_pip(tmp)
    res['note'] = ('process times from outside, one run each; cold = the first process of '
                   'an install (empty HOME), warm = the second')
    res['load_average_at_end'] = os.getloadavg()[0]
    return res


def report(res):
    b, p = res['after_build'], res['after_pip']
    print('first start after a colcon build: crimp %.2f s, then %.2f s (ratio %.2f); sim '
          'ready in %.2f s; the build %.1f s, of which the compile %.1f s'
          % (b['first_crimp_s'], b['second_crimp_s'], b['first_over_second'],
             b['sim_ready_s'], b['colcon_build_s'], b['compile_in_build_s']))
    print('first start after pip install: crimp-twin crimp %.2f s (compiling), then %.2f s'
          % (p['first_crimp_s'], p['second_crimp_s']))
    if 'compile_s' in p:
        print('pip install, then crimp-twin compile: %.1f s, then the first crimp %.2f s'
              % (p['compile_s'], p['first_crimp_after_compile_s']))


def write_json(path, doc):
    """Write ``doc`` to ``path`` as indented JSON, atomically (bench/results.json)."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + '.part'
    with open(tmp, 'w') as fh:
        json.dump(doc, fh, indent=2)
        fh.write('\n')
    os.replace(tmp, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--out', default=os.path.join(ROOT, 'bench', 'results.json'))
    ap.add_argument('--no-write', action='store_true')
    args = ap.parse_args(argv)
    res = measure()
    report(res)
    print(json.dumps(res, indent=2))
    if not args.no_write:
        doc = {}
        if os.path.isfile(args.out):
            with open(args.out) as fh:
                doc = json.load(fh)
        doc['first_start'] = res
        write_json(args.out, doc)
        print('written first_start to %s' % args.out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
