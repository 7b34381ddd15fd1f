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
The build-time compile: after a colcon build no tool compiles, and a misfit says why.

The colcon workspace is the session's (conftest.ros_workspace), whose build ran the
warm-up (setup.py).  Each check is a fresh process on the installed package, with an
empty HOME, counting the kernel signatures numba loaded and compiled.
"""

import json
import os
import shutil
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# crimp, sim (the stepper), rig and sweep/optimize --model reduced, each a few samples
FIRST_RUN = r"""
import json, sys
from crimp_twin.config import DEFAULT_CONNECTOR, load_tool
from crimp_twin.model import _jit, rigs
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.reduced import run_crimp_reduced
from crimp_twin.model.stepper import Stepper
tool = load_tool()
counts = {}
run_crimp(tool, DEFAULT_CONNECTOR, time_limit_s=0.05)
counts['crimp'] = _jit.compile_counts()
stepper = Stepper(tool, DEFAULT_CONNECTOR)
stepper.set_input(trigger=True)
stepper.step_until(0.05)
stepper.outputs()
counts['sim'] = _jit.compile_counts()
rigs.motor_dynamic(tool, run_s=0.05, stop_s=0.05)
counts['rig'] = _jit.compile_counts()
run_crimp_reduced(tool, DEFAULT_CONNECTOR, time_limit_s=0.05)
counts['sweep --model reduced'] = _jit.compile_counts()
print(json.dumps({'counts': counts, 'folder': _jit.cache_folder(),
                  'module': _jit.__file__}))
"""


def _site(ros_workspace):
    return os.path.join(os.path.realpath(ros_workspace / 'install'), 'lib',
                        'python%d.%d' % sys.version_info[:2], 'site-packages')


def _installed_env(ros_env, home, **extra):
    env = dict(ros_env)
    env.pop('NUMBA_CACHE_DIR', None)
    env.pop('NUMBA_DISABLE_JIT', None)
    env.update(HOME=str(home), **extra)
    return env


def _cache_entries(folder):
    """Return {path: mtime in ns} of numba's index and data files under ``folder``."""
    return {os.path.join(root, name): os.stat(os.path.join(root, name)).st_mtime_ns
            for root, _, names in os.walk(folder) for name in names
            if name.endswith(('.nbi', '.nbc'))}


def test_first_run_after_a_build_compiles_nothing(ros_workspace, ros_env, tmp_path):
    home = tmp_path / 'home'
    home.mkdir()
    done = subprocess.run([sys.executable, '-c', FIRST_RUN], cwd=str(tmp_path),
                          env=_installed_env(ros_env, home), capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads(done.stdout.strip().splitlines()[-1])
    site = _site(ros_workspace)
    assert report['module'].startswith(site)  # the installed package, not the sources
    assert report['folder'].startswith(os.path.join(site, 'crimp_twin'))
    for tool, (loaded, compiled) in report['counts'].items():
        assert compiled == 0, (tool, report, done.stderr)
    assert report['counts']['sweep --model reduced'][0] > report['counts']['crimp'][0] > 0
    assert os.listdir(str(home)) == []  # nothing written to the user's cache
    # `make test` links the checkout's install/ (conftest.ros_workspace), where other tests'
    # runs may have compiled first: every kernel in the cache must be the build's, written
    # before its compile stamped the folder (_jit.mark_compiled, the last step)
    stamp = os.stat(os.path.join(report['folder'], 'compiled.json')).st_mtime_ns
    entries = _cache_entries(report['folder'])
    assert entries, 'no numba cache files in %s' % report['folder']
    newer = sorted(os.path.relpath(path, report['folder'])
                   for path, mtime in entries.items() if mtime > stamp)
    assert newer == [], ('written after the build stamped %s/compiled.json: %s'
                         % (report['folder'], ', '.join(newer)))


def test_compile_check_of_the_installed_package(ros_workspace, ros_env, tmp_path):
    exe = str(ros_workspace / 'install' / 'lib' / 'crimp_twin' / 'compile')
    done = subprocess.run([exe, '--check'], cwd=str(tmp_path),
                          env=_installed_env(ros_env, tmp_path), capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.startswith('compile: compiled kernels in ' + _site(ros_workspace))


def test_a_cache_for_another_machine_is_refilled_once_with_one_line(
        ros_workspace, ros_env, tmp_path):
    # the installed cache as a user cache (NUMBA_CACHE_DIR), stamped for another CPU
    model = os.path.join(_site(ros_workspace), 'crimp_twin', 'model', '__pycache__')
    tag = [n for n in os.listdir(model) if n.startswith('crimp_twin-')]
    assert len(tag) == 1, tag
    cache = tmp_path / 'numba'
    shutil.copytree(os.path.join(model, tag[0]), str(cache / tag[0]))
    stamp = cache / tag[0] / 'compiled.json'
    machines = json.loads(stamp.read_text())['machines']
    machines[-1]['cpu'] = 'some-other-cpu'
    stamp.write_text(json.dumps({'machines': machines[-1:]}))
    env = _installed_env(ros_env, tmp_path, NUMBA_CACHE_DIR=str(cache))
    exe = str(ros_workspace / 'install' / 'lib' / 'crimp_twin' / 'crimp')
    runs = [subprocess.run([exe, '--quiet', '--time-limit', '0.05'], cwd=str(tmp_path),
                           env=env, capture_output=True, text=True, timeout=600)
            for _ in range(2)]
    for done in runs:
        assert done.returncode == 0, done.stdout + done.stderr
    first = runs[0].stderr.splitlines()
    assert 'were compiled for CPU some-other-cpu, this is' in first[0]
    assert 'compiling the model once for this machine' in first[0]
    assert [line for line in first[1:] if not line.startswith('  [')] == []  # progress
    assert runs[1].stderr == ''  # stamped: the second run is silent


def test_seed_copies_a_read_only_build_cache_once(tmp_path):
    from crimp_twin.model import _jit
    source, target = tmp_path / 'install', tmp_path / 'user'
    (source / 'model_x').mkdir(parents=True)
    (source / 'model_x' / 'a.nbi').write_bytes(b'index')
    target.mkdir()
    _jit._seed(str(target), str(source))
    assert not (target / 'model_x').exists()  # no stamp: not a finished build cache
    (source / _jit.STAMP).write_text('{"machines": []}')
    _jit._seed(str(target), str(source))
    assert (target / 'model_x' / 'a.nbi').read_bytes() == b'index'
    (source / 'model_x' / 'a.nbi').write_bytes(b'newer')
    _jit._seed(str(target), str(source))  # the target has its own stamp now: left alone
    assert (target / 'model_x' / 'a.nbi').read_bytes() == b'index'


@pytest.mark.parametrize('field, word', [('numba', 'numba'), ('cpu', 'CPU'),
                                         ('python', 'Python')])
def test_cache_status_names_what_differs(monkeypatch, tmp_path, field, word):
    from crimp_twin.model import _jit
    monkeypatch.setattr(_jit, '_FOLDER', str(tmp_path))
    assert _jit.cache_status() == (False, 'no compiled kernels in %s yet' % tmp_path)
    assert _jit.mark_compiled()
    assert _jit.cache_status()[0]
    other = dict(_jit.fingerprint(), **{field: 'other'})
    (tmp_path / _jit.STAMP).write_text(json.dumps({'machines': [other]}))
    fits, why = _jit.cache_status()
    assert not fits and why.endswith('compiled for %s other, this is %s'
                                     % (word, _jit.fingerprint()[field]))
    assert _jit.mark_compiled()  # both machines kept
    assert len(json.loads((tmp_path / _jit.STAMP).read_text())['machines']) == 2
    assert _jit.cache_status()[0]


PRELOAD = r"""
import json
from crimp_twin import warmup
from crimp_twin.model import _jit
fits, why = _jit.cache_status()
warmup.preload_stepper().join(300)
print(json.dumps({'fits': fits, 'why': why, 'counts': _jit.compile_counts()}))
"""


def test_the_preload_loads_the_stepper_kernels_and_compiles_none(tmp_path):
    # sim starts it before rclpy: the sources' cache (filled by the session, conftest)
    env = {k: v for k, v in os.environ.items() if k not in ('NUMBA_CACHE_DIR',
                                                            'NUMBA_DISABLE_JIT')}
    env['PYTHONPATH'] = REPO
    done = subprocess.run([sys.executable, '-c', PRELOAD], cwd=str(tmp_path), env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report['fits'], report['why']
    loaded, compiled = report['counts']
    assert loaded > 0 and compiled == 0, report


@pytest.mark.parametrize('fits', [True, False])
def test_the_preload_runs_the_stepper_only_on_a_cache_that_fits(monkeypatch, fits):
    from crimp_twin import warmup
    from crimp_twin.model import _jit
    calls = []
    monkeypatch.setattr(_jit, 'cache_status', lambda: (fits, 'test'))
    monkeypatch.setattr(warmup, '_stepper', calls.append)
    warmup.preload_stepper().join(60)
    assert len(calls) == (1 if fits else 0)  # never a compile out of sight of LOADING
