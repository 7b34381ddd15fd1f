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

"""The model core imports neither rclpy nor rosbags: proved by making both unimportable."""

import os
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

PROBE = """
import sys

class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('rclpy', 'rosbags', 'std_msgs', 'sensor_msgs'):
            raise ImportError('blocked: ' + name)
        return None

sys.meta_path.insert(0, Block())
import crimp_twin.model
import crimp_twin.model.crimp, crimp_twin.model.stepper, crimp_twin.config
from crimp_twin.model.crimp import run_crimp
from crimp_twin.config import DEFAULT_CONNECTOR, load_tool
s, _ = run_crimp(load_tool(), DEFAULT_CONNECTOR, cutoff_pressure_pa=20e5)
assert s.completed
print('ok', sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosbags')))
"""


def test_model_runs_with_rclpy_and_rosbags_unimportable():
    env = dict(os.environ, PYTHONPATH=REPO)
    out = subprocess.run([sys.executable, '-c', PROBE], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == 'ok []'


# the whole model compiled in memory is long (make bench); the suite compiles one kernel
IN_MEMORY = {
    'crimp': ('from crimp_twin.model.crimp import run_crimp\n'
              's, _ = run_crimp(load_tool(), "no_load", cutoff_pressure_pa=5e5)\n'
              'print(s.completed)\n'),
    'kernel': ('from crimp_twin.model.fluid import bulk_modulus\n'
               'from crimp_twin.model.params import pack\n'
               'beta, _ = bulk_modulus(1e5, pack(load_tool(), "no_load"))\n'
               'assert j.compile_counts()[0] == 0 and j.compile_counts()[1] > 0\n'
               'print(beta > 0)\n')}


@pytest.mark.parametrize('what', [pytest.param('crimp', marks=pytest.mark.slow), 'kernel'])
def test_unwritable_cache_is_not_an_error(tmp_path, what):
    """With no writable cache folder the kernels compile in memory and the model runs."""
    blocked = tmp_path / 'ro'
    blocked.write_text('a file, so no cache folder can be made below it')
    env = dict(os.environ, PYTHONPATH=REPO, NUMBA_CACHE_DIR=str(blocked / 'cache'))
    code = ('import crimp_twin.model._jit as j; assert not j._CACHE, j._FOLDER\n'
            'from crimp_twin.config import load_tool\n' + IN_MEMORY[what])
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == 'True'


def test_cache_pruner_removes_only_its_own_marked_folders(tmp_path):
    """Stale folders this module made go; a user's crimp_twin-* folders stay (issue 11)."""
    from crimp_twin.model._jit import MARKER
    cache = tmp_path / 'cache'
    stale = cache / 'crimp_twin-0123456789abcdef'
    users = [cache / 'crimp_twin-data', cache / 'crimp_twin-fedcba9876543210']
    for folder in [stale] + users:
        folder.mkdir(parents=True)
        (folder / 'keep.txt').write_text('x')
    (stale / MARKER).write_text('')
    env = dict(os.environ, PYTHONPATH=REPO, NUMBA_CACHE_DIR=str(cache))
    code = 'import crimp_twin.model._jit as j; print(j._FOLDER)\n'
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    made = out.stdout.strip()
    assert os.path.isfile(os.path.join(made, MARKER))
    assert not stale.exists()
    assert all((folder / 'keep.txt').is_file() for folder in users)
