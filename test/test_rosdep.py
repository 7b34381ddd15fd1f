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
``rosdep install --from-paths src --ignore-src`` resolves every key of every package.xml.

Checked against a copy of the ros/rosdistro entries (test/data/rosdep/kilted.yaml, with
the commit it came from; scripts/rosdep_snapshot.py refreshes it): a key is a package of
this repository (--ignore-src), a ROS package released in Kilted, or a rule of
rosdep/base.yaml or python.yaml that installs something on every Ubuntu release of Kilted.
"""

import importlib.util
import itertools
import os
import re
import shutil
import subprocess
import sys

import pytest
import yaml

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SNAPSHOT = os.path.join(REPO, 'test', 'data', 'rosdep', 'kilted.yaml')
REFRESH = ('python scripts/rosdep_snapshot.py ROSDISTRO_CHECKOUT --key KEY refreshes the '
           'snapshot; a key rosdistro lacks needs another route (an optional pip extra)')


def _script():
    spec = importlib.util.spec_from_file_location(
        'rosdep_snapshot', os.path.join(REPO, 'scripts', 'rosdep_snapshot.py'))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


SCRIPT = _script()
PACKAGES = {path: SCRIPT.package_keys(path) for path in SCRIPT.package_files(REPO)}
OWN = {name for name, _ in PACKAGES.values()}


@pytest.fixture(scope='module')
def snapshot():
    with open(SNAPSHOT, 'r', encoding='utf-8') as fh:
        return yaml.safe_load(fh)


def resolution(rule, os_name, release):
    """Return what a rosdep rule installs on ``os_name`` ``release`` (None: nothing)."""
    entry = rule.get(os_name)
    if isinstance(entry, dict) and not {'pip', 'apt', 'source'} & set(entry):
        entry = entry.get(release, entry.get('*'))  # per-release rules
    if isinstance(entry, dict):
        installer = entry.get('pip') or entry.get('apt') or entry.get('source') or {}
        entry = installer.get('packages') if isinstance(installer, dict) else installer
    return entry or None


def test_snapshot_names_its_source(snapshot):
    assert snapshot['source'] == 'ros/rosdistro'
    assert re.fullmatch('[0-9a-f]{40}', snapshot['commit'])
    assert snapshot['distribution'] == 'kilted' and snapshot['platforms']['ubuntu']


@pytest.mark.parametrize('path', sorted(PACKAGES), ids=lambda p: os.path.relpath(p, REPO))
def test_every_key_resolves(snapshot, path):
    name, keys = PACKAGES[path]
    problems = []
    for key in keys:
        if key in OWN or key in snapshot['packages']:
            continue
        if key not in snapshot['rules']:
            problems.append('%s: no rosdep rule and no Kilted package of that name' % key)
            continue
        rule = snapshot['rules'][key]['rule']
        for release in snapshot['platforms']['ubuntu']:
            if resolution(rule, 'ubuntu', release) is None:
                problems.append('%s: its rule installs nothing on ubuntu %s' % (key, release))
    assert not problems, '%s (%s):\n%s\n%s' % (
        name, os.path.relpath(path, REPO), '\n'.join(problems), REFRESH)


def test_resolution_reads_the_rule_shapes_of_rosdistro():
    assert resolution({'ubuntu': ['python3-numba']}, 'ubuntu', 'noble') == ['python3-numba']
    assert resolution({'ubuntu': {'pip': {'packages': ['rosbags']}}}, 'ubuntu',
                      'noble') == ['rosbags']
    assert resolution({'ubuntu': {'noble': ['a'], '*': None}}, 'ubuntu', 'noble') == ['a']
    assert resolution({'ubuntu': {'jammy': ['a'], '*': None}}, 'ubuntu', 'noble') is None
    assert resolution({'debian': ['a']}, 'ubuntu', 'noble') is None


def _readme_command(prefix):
    """Return the words of the README's command lines that start with ``prefix`` (all alike)."""
    with open(os.path.join(REPO, 'README.md'), 'r', encoding='utf-8') as fh:
        lines = {tuple(line.split('#')[0].split()) for line in fh
                 if line.strip().startswith(prefix)}
    assert len(lines) == 1, 'README: one form of %r expected, found %s' % (prefix, lines)
    return list(lines.pop())


def _paths_after(words, option):
    """Return the words after ``option`` up to the next option."""
    rest = words[words.index(option) + 1:]
    return list(itertools.takewhile(lambda w: not w.startswith('-'), rest))


@pytest.fixture
def workspace(tmp_path):
    """Make a ROS workspace as the README's rosdep route has it (this repository in src/)."""
    (tmp_path / 'src').mkdir()
    os.symlink(REPO, tmp_path / 'src' / 'crimp_twin')
    return tmp_path


def test_readme_rosdep_paths_find_every_package_of_the_repository(workspace):
    # rosdep finds the --ignore-src packages with catkin_pkg, which stops descending at a
    # folder's first package.xml: `--from-paths src` alone would leave crimp_twin_interfaces
    # a key with no rule ("Cannot locate rosdep definition")
    packages = pytest.importorskip('catkin_pkg.packages', reason='catkin_pkg (rosdep) absent')
    words = _readme_command('rosdep install')
    assert '--ignore-src' in words
    found = set()
    for path in _paths_after(words, '--from-paths'):
        found |= {pkg.name for pkg in packages.find_packages(str(workspace / path)).values()}
    assert found == OWN, 'the README rosdep line finds %s of %s' % (sorted(found), sorted(OWN))


def test_readme_colcon_line_builds_every_package_of_the_repository(workspace):
    colcon = shutil.which('colcon') or os.path.join(os.path.dirname(sys.executable), 'colcon')
    if not os.access(colcon, os.X_OK):
        pytest.skip('colcon is not installed')
    words = _readme_command('colcon build --base-paths src')
    cmd = [colcon, 'list', '--names-only', '--base-paths'] + _paths_after(words, '--base-paths')
    cmd += ['--packages-up-to'] + _paths_after(words, '--packages-up-to')
    proc = subprocess.run(cmd, cwd=workspace, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert set(proc.stdout.split()) == OWN, proc.stdout + proc.stderr
