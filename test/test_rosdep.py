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
The real rosdep then runs docs/install.md's command against the same snapshot (its rules as
rosdep sources, its packages as a rosdistro index), since no ROS archive is reachable here.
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


def _install_doc_command(prefix):
    """Return the words of docs/install.md's command lines starting with ``prefix`` (all alike)."""
    with open(os.path.join(REPO, 'docs', 'install.md'), 'r', encoding='utf-8') as fh:
        lines = {tuple(line.split('#')[0].split()) for line in fh
                 if line.strip().startswith(prefix)}
    assert len(lines) == 1, 'docs/install.md: one form of %r expected, found %s' % (prefix, lines)
    return list(lines.pop())


def _paths_after(words, option):
    """Return the words after ``option`` up to the next option."""
    rest = words[words.index(option) + 1:]
    return list(itertools.takewhile(lambda w: not w.startswith('-'), rest))


@pytest.fixture
def workspace(tmp_path):
    """Make a ROS workspace as docs/install.md's rosdep route has it (this repository in src/)."""
    (tmp_path / 'src').mkdir()
    os.symlink(REPO, tmp_path / 'src' / 'crimp_twin')
    return tmp_path


def test_install_doc_rosdep_paths_find_every_package_of_the_repository(workspace):
    # rosdep finds the --ignore-src packages with catkin_pkg, which stops descending at a
    # folder's first package.xml: `--from-paths src` alone would leave crimp_twin_interfaces
    # a key with no rule ("Cannot locate rosdep definition")
    packages = pytest.importorskip('catkin_pkg.packages', reason='catkin_pkg (rosdep) absent')
    words = _install_doc_command('rosdep install')
    assert '--ignore-src' in words
    found = set()
    for path in _paths_after(words, '--from-paths'):
        found |= {pkg.name for pkg in packages.find_packages(str(workspace / path)).values()}
    assert found == OWN, 'the docs/install.md rosdep line finds %s of %s' % (sorted(found),
                                                                             sorted(OWN))


def test_install_doc_colcon_line_builds_every_package_of_the_repository(workspace):
    colcon = shutil.which('colcon') or os.path.join(os.path.dirname(sys.executable), 'colcon')
    if not os.access(colcon, os.X_OK):
        pytest.skip('colcon is not installed')
    words = _install_doc_command('colcon build --base-paths src')
    cmd = [colcon, 'list', '--names-only', '--base-paths'] + _paths_after(words, '--base-paths')
    cmd += ['--packages-up-to'] + _paths_after(words, '--packages-up-to')
    proc = subprocess.run(cmd, cwd=workspace, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert set(proc.stdout.split()) == OWN, proc.stdout + proc.stderr


# any http(s) request of rosdep or rosdistro fails at once: every source is a file:// URL
DEAD_PROXY = 'http://127.0.0.1:9'


def _write_yaml(path, doc):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, 'w', encoding='utf-8') as fh:
        yaml.safe_dump(doc, fh, default_flow_style=False)


def _release_repositories(snapshot, url_root):
    """Return the snapshot's packages as the repositories of a distribution file (v2)."""
    repos = {}
    for pkg, entry in sorted(snapshot['packages'].items()):
        release = repos.setdefault(entry['repository'], {'release': {
            'packages': [],
            'tags': {'release': 'release/%s/{package}/{version}' % snapshot['distribution']},
            # never fetched: rosdep reads the package names and the release platforms only
            'url': (url_root / (entry['repository'] + '-release.git')).as_uri(),
            'version': entry['version']}})['release']
        assert release['version'] == entry['version'], entry['repository']
        release['packages'].append(pkg)
    return repos


@pytest.fixture(scope='module')
def rosdep(snapshot, tmp_path_factory):
    """
    Return (command, environment) of a real rosdep that knows the snapshot, nothing else.

    The snapshot's rules become rosdep sources (a sources.list.d naming rosdep/base.yaml and
    python.yaml, as the default list does), its packages the released packages of a
    distribution file in a rosdistro index; `rosdep update` caches both in ROS_HOME.
    """
    pytest.importorskip('rosdep2', reason='rosdep is not installed (requirements.txt)')
    tmp = tmp_path_factory.mktemp('rosdep')
    root = tmp / 'rosdistro'
    files = {}
    for key, entry in snapshot['rules'].items():
        files.setdefault(entry['file'], {})[key] = entry['rule']
    for name, rules in files.items():
        _write_yaml(root / name, rules)
    sources = tmp / 'sources.list.d'
    sources.mkdir()
    (sources / '20-default.list').write_text(
        ''.join('yaml %s\n' % (root / name).as_uri() for name in sorted(files)))
    distro = snapshot['distribution']
    _write_yaml(root / distro / 'distribution.yaml', {
        'type': 'distribution', 'version': 2, 'release_platforms': snapshot['platforms'],
        'repositories': _release_repositories(snapshot, tmp / 'release')})
    _write_yaml(root / 'index-v4.yaml', {'type': 'index', 'version': 4, 'distributions': {
        distro: {'distribution': ['%s/distribution.yaml' % distro],
                 'distribution_status': 'active', 'distribution_type': 'ros2',
                 'python_version': 3}}})
    env = {k: v for k, v in os.environ.items()
           # a sourced ROS would count its packages as installed, as --ignore-src does ours
           if k not in ('AMENT_PREFIX_PATH', 'ROS_PACKAGE_PATH', 'ROS_PYTHON_VERSION')}
    env.update(ROSDEP_SOURCE_PATH=str(sources),
               ROSDISTRO_INDEX_URL=(root / 'index-v4.yaml').as_uri(),
               ROS_HOME=str(tmp / 'ros_home'), ROS_DISTRO=distro,
               http_proxy=DEAD_PROXY, https_proxy=DEAD_PROXY,
               HTTP_PROXY=DEAD_PROXY, HTTPS_PROXY=DEAD_PROXY, no_proxy='', NO_PROXY='')
    cmd = [sys.executable, '-m', 'rosdep2']
    proc = subprocess.run(cmd + ['update', '--rosdistro', distro], env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'Add distro "%s"' % distro in proc.stdout, proc.stdout
    return cmd, env


def _simulate(snapshot, rosdep, words, workspace):
    """Run docs/install.md's ``rosdep install`` line as a dry run for the snapshot's Ubuntu."""
    cmd, env = rosdep
    assert words[:2] == ['rosdep', 'install'], words
    # --os: this machine need not be Ubuntu; --reinstall: name every package, not only
    # those this machine lacks
    cmd = cmd + words[1:] + ['--simulate', '--reinstall',
                             '--os=ubuntu:%s' % snapshot['platforms']['ubuntu'][0],
                             '--rosdistro', snapshot['distribution']]
    return subprocess.run(cmd, cwd=workspace, env=env, capture_output=True, text=True,
                          timeout=120)


def _installs(stdout):
    """Return {installer: {package}} of the commands in rosdep's --simulate output."""
    found, installer = {}, None
    for line in stdout.splitlines():
        header = re.fullmatch(r'#\[(\w+)\] Installation commands:', line.strip())
        if header:
            installer = header.group(1)
        elif line.strip() and installer:
            found.setdefault(installer, set()).add(line.split()[-1])
    return found


def test_install_doc_rosdep_line_resolves_every_key_with_the_real_rosdep(
        snapshot, rosdep, workspace):
    proc = _simulate(snapshot, rosdep, _install_doc_command('rosdep install'), workspace)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert 'Cannot locate rosdep definition' not in out, out
    installs = _installs(proc.stdout)
    release = snapshot['platforms']['ubuntu'][0]
    want = set()
    for key in {k for _, keys in PACKAGES.values() for k in keys} - OWN:
        if key in snapshot['packages']:  # rosdep names a released package's Debian package so
            want.add(('ros-%s-%s' % (snapshot['distribution'], key)).replace('_', '-'))
        else:
            want.update(resolution(snapshot['rules'][key]['rule'], 'ubuntu', release))
    assert set().union(*installs.values()) == want, out
    assert 'python3-numba' in installs['apt'] and 'ros-kilted-rclpy' in installs['apt'], out
    assert installs['pip'] == {'rosbags', 'mcap-ros2-support'}, out


def test_install_doc_rosdep_line_without_the_interfaces_path_fails_with_the_real_rosdep(
        snapshot, rosdep, workspace):
    # the form the install route had before: crimp_twin_interfaces is then a key with no rule
    words = _install_doc_command('rosdep install')
    paths = _paths_after(words, '--from-paths')
    start = words.index('--from-paths') + 1
    old = words[:start] + ['src'] + words[start + len(paths):]
    assert old != words
    proc = _simulate(snapshot, rosdep, old, workspace)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0, out
    assert 'Cannot locate rosdep definition for [crimp_twin_interfaces]' in out, out
