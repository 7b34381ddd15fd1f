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

"""ament_flake8 on the repository: style, imports, 99 columns (ament's linter test)."""

import os
import subprocess
import sys

import pytest

# The package is its own workspace: keep colcon's output and run artefacts out of the check.
EXCLUDES = ['build', 'install', 'log', 'out', '.venv']
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    # ament_flake8 forks its checkers (multiprocessing). Forked from this test process, which
    # by now holds rclpy's DDS threads, a child can deadlock or crash (seen once: a hung run);
    # a fresh interpreter forks from a single-threaded parent.
    code = ('import sys; from ament_flake8.main import main_with_errors; '
            'rc, errors = main_with_errors(argv=sys.argv[1:]); '
            'print("\\n".join(errors)); sys.exit(rc)')
    run = subprocess.run([sys.executable, '-c', code, '--exclude', *EXCLUDES], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, \
        'flake8 found code style errors / warnings:\n' + run.stdout + run.stderr
