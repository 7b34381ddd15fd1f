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

"""The layers of .importlinter: lint-imports passes on the package, fails on a planted import."""

import os
import shutil
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
pytest.importorskip('importlinter', reason='import-linter is not installed '
                                           '(requirements.txt): the layers are not checked')
LINT = ('import sys; from importlinter.cli import lint_imports_command; '
        'sys.exit(lint_imports_command())')


def lint_imports(top):
    """Run lint-imports on the package in the folder ``top``; return (status, output)."""
    env = dict(os.environ, PYTHONPATH=top)
    out = subprocess.run([sys.executable, '-c', LINT, '--no-cache'], cwd=top, env=env,
                         capture_output=True, text=True, timeout=300)
    return out.returncode, ' '.join((out.stdout + out.stderr).split())


def test_the_package_keeps_its_layers():
    status, output = lint_imports(REPO)
    assert status == 0, output
    assert 'Contracts: 2 kept, 0 broken.' in output


@pytest.fixture(scope='module')
def copy(tmp_path_factory):
    """Return a copy of the package and its contract (each test plants in a copy of it)."""
    top = tmp_path_factory.mktemp('layers')
    shutil.copytree(os.path.join(REPO, 'crimp_twin'), top / 'crimp_twin',
                    ignore=shutil.ignore_patterns('__pycache__', '*.nbi', '*.nbc'))
    shutil.copy(os.path.join(REPO, '.importlinter'), top / '.importlinter')
    return top


# (module of the package, the line planted at its end, what lint-imports reports, the
# contracts broken: the model's is broken by any import of the rest of the package or of
# ROS, the layers' by an upward import between the package's rooms)
PLANTS = {
    'model up to cli': ('model/smooth.py', 'from ..cli import common  # noqa',
                        'crimp_twin.model.smooth -> crimp_twin.cli.common', 2),
    'model imports rclpy': ('model/states.py', 'import rclpy  # noqa',
                            'crimp_twin.model.states -> rclpy', 1),
    'monitor up to node': ('monitor/report.py', 'from ..node import settings  # noqa',
                           'crimp_twin.monitor.report -> crimp_twin.node.settings', 1),
    'bag up to cli, in a function': ('bag/compare.py',
                                     'def f():\n    from ..cli import validate  # noqa',
                                     'crimp_twin.bag.compare -> crimp_twin.cli.validate', 1),
    'config up to bag': ('config.py', 'from .bag import topics  # noqa',
                         'crimp_twin.config -> crimp_twin.bag.topics', 1),
    'a cycle of node and cli': ('node/settings.py', 'from ..cli import common  # noqa',
                                'crimp_twin.node.settings -> crimp_twin.cli.common', 1),
    'the Twin up to its shell': ('twin/core.py', 'from ..node import settings  # noqa',
                                 'crimp_twin.twin.core -> crimp_twin.node.settings', 1),
}


@pytest.mark.parametrize('plant', sorted(PLANTS))
def test_an_upward_import_breaks_the_contract(copy, tmp_path, plant):
    module, line, reported, broken = PLANTS[plant]
    top = tmp_path / 'top'
    shutil.copytree(copy, top)
    status, output = lint_imports(str(top))
    assert status == 0, output  # the copy as it is keeps the contract
    with open(top / 'crimp_twin' / module, 'a', encoding='utf-8') as fh:
        fh.write('\n\n%s\n' % line)
    status, output = lint_imports(str(top))
    assert status == 1, output
    assert 'BROKEN' in output and reported in output
    assert 'Contracts: %d kept, %d broken.' % (2 - broken, broken) in output
