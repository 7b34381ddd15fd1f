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
Every third-party import is declared, for rosdep (package.xml) and for pip (setup.py).

ROS packages (rclpy, the message packages, launch) are exec_depends of package.xml only;
Python libraries are exec_depends by their rosdep key and install_requires by their pip
name, but for dask, which has no rosdep key: it is the optional pip extra crimp_twin[dask].
A pip install of the package puts one command on PATH, ``crimp-twin``, and every verb
works from it; ``ros2 run`` keeps the generic names in lib/crimp_twin.
"""

import ast
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import crimp_twin
from crimp_twin.cli import COMMANDS
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# the synthetic reference recording, which setup.py installs into share/crimp_twin/bags
REFERENCE = os.path.join('test', 'data', 'reference_750mcm')
# the install routes (the README links it)
INSTALL_DOC = os.path.join('docs', 'install.md')
# import name: (rosdep key, pip name)
PYTHON_LIBS = {
    'numpy': ('python3-numpy', 'numpy'),
    'numba': ('python3-numba', 'numba'),
    'yaml': ('python3-yaml', 'pyyaml'),
    'matplotlib': ('python3-matplotlib', 'matplotlib'),
    'rosbags': ('python3-rosbags-pip', 'rosbags'),
    # rosdistro has one key of the mcap library: mcap-ros2-support, which pip-installs mcap
    # and with it zstandard and lz4
    'mcap': ('mcap-ros2-support', 'mcap'),
    'mcap_ros2': ('mcap-ros2-support', 'mcap-ros2-support'),
    'zstandard': ('mcap-ros2-support', 'zstandard'),
    'lz4': ('mcap-ros2-support', 'lz4'),
    'scipy': ('python3-scipy', 'scipy'),
    'pytest': ('python3-pytest', 'pytest'),
    'setuptools': ('python3-setuptools', 'setuptools'),
}
# import name: (extra, pip name) of the optional libraries (imported where they are used)
OPTIONAL_LIBS = {'distributed': ('dask', 'distributed'), 'dask': ('dask', 'dask')}
# exec_depends that no module imports, and why they are there
NOT_IMPORTED = {'ros2launch': 'provides the `ros2 launch` verb for launch/sim.launch.py'}


def imports_under(*folders):
    """Return {top-level module: [files]} of the absolute imports in the .py files below."""
    found = {}
    for folder in folders:
        for root, _, files in os.walk(os.path.join(REPO, folder)):
            for name in files:
                if not name.endswith('.py'):
                    continue
                path = os.path.join(root, name)
                with open(path, 'r', encoding='utf-8') as fh:
                    tree = ast.parse(fh.read(), path)
                for node in ast.walk(tree):
                    if isinstance(node, ast.Import):
                        mods = [a.name for a in node.names]
                    elif isinstance(node, ast.ImportFrom) and node.level == 0:
                        mods = [node.module]
                    else:
                        continue
                    for mod in mods:
                        found.setdefault(mod.split('.')[0], []).append(
                            os.path.relpath(path, REPO))
    return {m: f for m, f in found.items()
            if m not in sys.stdlib_module_names and m != 'crimp_twin'}


def package_xml(tag):
    root = ET.parse(os.path.join(REPO, 'package.xml')).getroot()
    return [e.text.strip() for e in root.findall(tag)]


def setup_kwargs(*argv):
    """Run setup.py with ``argv`` and return the keywords it passes to setup()."""
    import setuptools
    captured = {}
    saved, real = sys.argv, setuptools.setup
    sys.argv = ['setup.py'] + list(argv)
    setuptools.setup = captured.update
    cwd = os.getcwd()
    try:
        os.chdir(REPO)
        with open('setup.py', 'r', encoding='utf-8') as fh:
            exec(compile(fh.read(), 'setup.py', 'exec'), {'__name__': '__main__'})
    finally:
        sys.argv, setuptools.setup = saved, real
        os.chdir(cwd)
    return captured


def pip_name(requirement):
    return re.split(r'[<>=!~;\[ ]', requirement, 1)[0].lower()


def test_every_third_party_import_of_the_package_is_declared_for_rosdep_and_pip():
    exec_depends = set(package_xml('exec_depend'))
    kwargs = setup_kwargs('bdist_wheel')
    install_requires = {pip_name(r) for r in kwargs['install_requires']}
    problems = []
    for mod, files in sorted(imports_under('crimp_twin', 'launch').items()):
        if mod in OPTIONAL_LIBS:
            extra, pip = OPTIONAL_LIBS[mod]
            if pip not in {pip_name(r) for r in kwargs['extras_require'][extra]}:
                problems.append('%s (%s): %s not in the extra [%s]' % (mod, files[0], pip, extra))
            if pip in install_requires:
                problems.append('%s: optional, yet in install_requires' % mod)
        elif mod in PYTHON_LIBS:
            key, pip = PYTHON_LIBS[mod]
            if key not in exec_depends:
                problems.append('%s (%s): no <exec_depend>%s' % (mod, files[0], key))
            if pip not in install_requires and not files[0].startswith('launch'):
                problems.append('%s (%s): %s not in install_requires' % (mod, files[0], pip))
        elif mod not in exec_depends:
            problems.append('%s (%s): not an exec_depend of package.xml' % (mod, files[0]))
        elif mod in install_requires:
            problems.append('%s: a ROS package in install_requires' % mod)
    assert not problems, '\n'.join(problems)


def test_exec_depends_are_all_used_and_test_only_modules_are_test_depends():
    used = imports_under('crimp_twin', 'launch')
    keys = {PYTHON_LIBS[m][0] for m in used if m in PYTHON_LIBS} | set(used)
    assert not set(OPTIONAL_LIBS) & set(package_xml('exec_depend'))
    unused = [d for d in package_xml('exec_depend') if d not in keys and d not in NOT_IMPORTED]
    assert not unused, 'exec_depends that nothing under crimp_twin/ imports: %s' % unused
    test_depends = set(package_xml('test_depend'))
    for mod in imports_under('test'):
        own = mod.startswith(('test_', 'conftest', 'helpers'))
        if mod in used or mod in OPTIONAL_LIBS or own:
            continue
        key = PYTHON_LIBS[mod][0] if mod in PYTHON_LIBS else mod
        assert key in test_depends or key in keys, \
            'test import %s: no <test_depend>%s' % (mod, key)


# the libraries the bag layer stands on: bounded alike in setup.py, requirements.txt and
# package.xml (pip name: rosdep key)
# (mcap itself has no rosdep key: its bounds are those of mcap-ros2-support there; nor have
# zstandard and lz4, the MCAP chunk compressions, which come with mcap)
PINNED = {'rosbags': 'python3-rosbags-pip', 'mcap': None,
          'mcap-ros2-support': 'mcap-ros2-support', 'zstandard': None, 'lz4': None}


def test_bag_libraries_have_the_same_lower_and_upper_bounds_everywhere():
    kw = setup_kwargs('bdist_wheel')
    setup_reqs = list(kw['install_requires']) + list(kw['extras_require']['test'])
    with open(os.path.join(REPO, 'requirements.txt'), encoding='utf-8') as fh:
        req_lines = [ln.split('#')[0].strip() for ln in fh]
    root = ET.parse(os.path.join(REPO, 'package.xml')).getroot()
    xml = {e.text.strip(): (e.get('version_gte'), e.get('version_lt'))
           for e in root if e.tag in ('exec_depend', 'test_depend')}

    def bounds(reqs, name):
        (req,) = [r for r in reqs if r and pip_name(r) == name]
        low = re.search(r'>=\s*([\w.]+)', req)
        high = re.search(r'<\s*([\w.]+)', req)
        return (low and low.group(1), high and high.group(1))
    for name, key in PINNED.items():
        got = bounds(setup_reqs, name)
        assert None not in got, '%s: no lower or upper bound in setup.py' % name
        assert bounds(req_lines, name) == got, name
        if key is not None:
            assert xml[key] == got, key


def test_versions_agree():
    assert package_xml('version') == [crimp_twin.__version__]
    assert setup_kwargs('bdist_wheel')['version'] == crimp_twin.__version__


def test_pip_gets_one_command_and_ros2_run_the_generic_names():
    wheel = setup_kwargs('bdist_wheel')['entry_points']['console_scripts']
    assert [s.split('=')[0].strip() for s in wheel] == ['crimp-twin']
    colcon = setup_kwargs('egg_info', 'build', 'install')['entry_points']['console_scripts']
    names = {s.split('=')[0].strip() for s in colcon}
    assert names >= set(COMMANDS) | {'crimp-twin'}


def test_pip_install_puts_crimp_twin_on_path_and_every_verb_works(tmp_path):
    """Build the wheel from a copy of the sources, install it under a prefix, run it."""
    src = tmp_path / 'src'
    shutil.copytree(REPO, src, ignore=shutil.ignore_patterns(
        '.venv', '.git', 'build', 'install', 'log', 'out', '__pycache__', 'test', 'bench',
        'docs', '*.egg-info', '.pytest_cache'))
    # but the reference bag: setup.py's data_files take it from test/data (share/crimp_twin)
    shutil.copytree(os.path.join(REPO, REFERENCE), src / REFERENCE)
    pip = [sys.executable, '-m', 'pip']
    # as `pip install .` does: in an isolated build environment (setuptools from the index)
    done = subprocess.run(pip + ['wheel', '--no-deps', '-q', '-w', str(tmp_path / 'dist'),
                                 str(src)], capture_output=True, text=True, timeout=600)
    if done.returncode != 0 and 'satisfies the requirement' in done.stderr:
        pytest.skip('no package index for the isolated build: %s'
                    % done.stderr.strip().splitlines()[-1])
    assert done.returncode == 0, done.stderr
    wheels = list((tmp_path / 'dist').glob('crimp_twin-*.whl'))
    prefix = tmp_path / 'prefix'
    done = subprocess.run(pip + ['install', '--no-deps', '--no-index', '-q', '--prefix',
                                 str(prefix), str(wheels[0])],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert sorted(os.listdir(prefix / 'bin')) == ['crimp-twin']
    site = prefix / 'lib' / ('python%d.%d' % sys.version_info[:2]) / 'site-packages'
    env = {k: v for k, v in os.environ.items() if k not in ('AMENT_PREFIX_PATH', 'PYTHONPATH')}
    env['PYTHONPATH'] = str(site)
    out = subprocess.run([str(prefix / 'bin' / 'crimp-twin'), '--version'], env=env,
                         cwd=str(tmp_path), capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.split() == ['crimp-twin', crimp_twin.__version__]
    for verb in COMMANDS:
        out = subprocess.run([sys.executable, '-m', 'crimp_twin', verb, '--help'], env=env,
                             cwd=str(tmp_path), capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, (verb, out.stderr)
        assert 'usage' in out.stdout
    # the packaged parameter files and the reference bag are found beside the package
    code = ('import crimp_twin, crimp_twin.config as c; '
            'print(crimp_twin.__file__, c.config_dir(), c.reference_bag())')
    out = subprocess.run([sys.executable, '-c', code], env=env, cwd=str(tmp_path),
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    module, config, bag = out.stdout.split()
    assert module.startswith(str(site)) and config.startswith(str(prefix / 'share'))
    assert bag == str(prefix / 'share' / 'crimp_twin' / 'bags' / 'reference_750mcm')
    assert sorted(os.listdir(bag)) == sorted(os.listdir(os.path.join(REPO, REFERENCE)))


def _without_dask(monkeypatch):
    for mod in [m for m in sys.modules if m.split('.')[0] in OPTIONAL_LIBS]:
        monkeypatch.delitem(sys.modules, mod)
    for mod in OPTIONAL_LIBS:
        monkeypatch.setitem(sys.modules, mod, None)  # import fails, find_spec is None


@pytest.mark.parametrize('argv', [['--jobs', '2'], ['--scheduler', 'tcp://127.0.0.1:9']])
def test_without_dask_parallel_sweeps_name_the_extra_in_one_line(monkeypatch, capsys, argv):
    from crimp_twin.cli import sweep
    _without_dask(monkeypatch)
    assert sweep.main(['--model', 'reduced', '--grid', 'gear.ratio=10,15', '--quiet']
                      + argv) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'needs dask' in err
    assert 'pip install crimp_twin[dask]' in err


def test_without_dask_sweeps_run_in_this_process(monkeypatch, capsys):
    from crimp_twin.cli import sweep
    _without_dask(monkeypatch)
    for jobs in (['--jobs', '1'], []):  # and the default, without the extra
        assert sweep.main(['--model', 'reduced', '--grid', 'gear.ratio=10,15', '--json', '-']
                          + jobs) == 0
        out = capsys.readouterr().out
        assert out.count('"gear.ratio"') >= 2


@pytest.mark.parametrize('verb', ['sim', 'sim_managed', 'operator'])
def test_without_rclpy_the_ros_verbs_print_their_help(monkeypatch, capsys, verb):
    import importlib
    monkeypatch.setitem(sys.modules, 'rclpy', None)
    module = importlib.import_module('crimp_twin.cli.' + verb)
    assert module.main(['--help']) == 0
    out = capsys.readouterr().out
    assert out.startswith('usage: %s' % verb)
    if verb != 'operator':
        assert 'example: %s --ros-args' % verb in out.replace('\n', ' ')
    assert module.main([]) == 2
    assert 'needs ROS 2 (rclpy)' in capsys.readouterr().err


def test_install_doc_lists_the_executables_of_ros2_run():
    colcon = setup_kwargs('egg_info', 'build', 'install')['entry_points']['console_scripts']
    installed = {s.split('=')[0].strip() for s in colcon}
    with open(os.path.join(REPO, INSTALL_DOC), 'r', encoding='utf-8') as fh:
        text = fh.read()
    start = text.index('The executables installed in `lib/crimp_twin`')
    listed = re.findall(r'`([a-z_-]+)`', text[start:text.index('\n* ', start)])
    assert sorted(listed) == sorted(installed)


def test_install_doc_names_what_pip_install_installs():
    with open(os.path.join(REPO, INSTALL_DOC), 'r', encoding='utf-8') as fh:
        text = ' '.join(fh.read().split())
    start = text.index('`pip install .` installs ') + len('`pip install .` installs ')
    named = re.split(r', | and ', text[start:text.index(' (`install_requires`)', start)])
    required = setup_kwargs('bdist_wheel')['install_requires']
    assert [n.lower() for n in named] == [pip_name(r) for r in required]


def test_the_reference_bag_is_installed_for_validate(ros_workspace):
    share = ros_workspace / 'install' / 'share' / 'crimp_twin' / 'bags' / 'reference_750mcm'
    source = os.path.join(REPO, REFERENCE)
    assert sorted(os.listdir(str(share))) == sorted(os.listdir(source))
