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

"""Test-session setup: keep ROS on this host and import the package from the source tree."""

import os
import sys

# Before any test module can import rclpy: every node a test starts talks only to this
# host (always), on a domain of its process's own. A single pytest process keeps the
# caller's ROS_DOMAIN_ID when one is set, else takes a domain no participant on this host
# uses (crimp_twin.rosenv.free_domain_id). Each pytest-xdist worker takes its own one, even
# when the caller set one: the caller's id (else one from the controller's pid) plus the
# worker's index, or the next free id of its residue class modulo the number of workers
# (crimp_twin.rosenv.worker_domain_id), so two workers never take the same domain.
REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if REPO_ROOT not in sys.path:
    sys.path.insert(0, REPO_ROOT)

from crimp_twin.rosenv import pin_to_localhost, pin_worker_to_localhost  # noqa: E402

_worker = os.environ.get('PYTEST_XDIST_WORKER', '')
if _worker[2:].isdigit():
    pin_worker_to_localhost(int(_worker[2:]), os.environ.get('PYTEST_XDIST_WORKER_COUNT', 1))
else:
    pin_to_localhost(start=os.getpid())

import pytest  # noqa: E402  (after the environment is pinned)

SCRIPT = os.path.join(REPO_ROOT, 'scripts', 'make_reference_bag.py')


# The modules whose tests start DDS participants (rclpy in this process, or a node or the
# ros2 client in a subprocess), in two groups of about equal run time. `make test` runs the
# suite in two pytest-xdist workers (--dist loadgroup); a worker runs one test at a time, on
# its own domain (above), so no two tests' nodes, topics or services meet. The groups are
# for the schedule: the DDS tests are about half of the suite's time (waits on live nodes,
# in real time), and in one group they were its critical path (issue 28). xdist hands out
# the groups with the most tests first: these two start at once, one in each worker, and
# the other modules (each a group of its own: its module fixtures run once) fill in
# around them. A module added here goes to the group whose modules' time (pytest
# --durations 0 in a make test) is the smaller; the ros2 client's tests weigh more on an
# idle host, the model's (calibrate, monitor) on a busy one.
DDS_GROUPS = {
    'dds0': ('test_action', 'test_live', 'test_node', 'test_node_locks', 'test_node_pack',
             'test_ros2_cli', 'test_ros2_pack', 'test_venv_setup'),
    'dds1': ('test_calibrate', 'test_dependencies', 'test_monitor_node',
             'test_monitor_node_diagnosis', 'test_node_faults', 'test_node_heat',
             'test_node_hostile', 'test_node_loading', 'test_node_subprocess', 'test_recover',
             'test_ros2_faults', 'test_warmup')}
DDS_GROUP = {module: group for group, modules in DDS_GROUPS.items() for module in modules}
DDS_MODULES = frozenset(DDS_GROUP)


def pytest_collection_modifyitems(config, items):
    """Group the tests for pytest-xdist's loadgroup: the DDS modules in theirs (above)."""
    for item in items:
        module = item.module.__name__.rpartition('.')[2]
        item.add_marker(pytest.mark.xdist_group(DDS_GROUP.get(module, module)))


def pytest_terminal_summary(terminalreporter, config):
    """Name the random order's seed (pytest-randomly) at the end too: a failure replays."""
    seed = getattr(config.option, 'randomly_seed', None)
    if config.pluginmanager.hasplugin('randomly') and isinstance(seed, int) \
            and config.getoption('randomly_reorganize', True):
        terminalreporter.write_line(
            'the test order: --randomly-seed=%d (replay: pytest -p randomly '
            '--randomly-seed=%d with the same files, or make test RANDOMLY_SEED=%d)'
            % (seed, seed, seed))


_WARM = []


@pytest.fixture(autouse=True)
def compiled_kernels(request):
    """
    Fill the sources' numba cache before the first test that runs the model.

    What a build does for an install (crimp_twin.warmup): no test's output then holds the
    one-off warm-up lines a tool prints when it finds no compiled kernels.  The linter
    tests do not need it.  The cache folder is locked meanwhile: of two workers that find
    it empty, one compiles and the other then loads (not both compile the same kernels).
    """
    if not _WARM and request.node.get_closest_marker('linter') is None:
        import fcntl
        from crimp_twin import warmup
        from crimp_twin.model import _jit
        try:
            fd = os.open(_jit.cache_folder(), os.O_RDONLY)
        except (OSError, TypeError):  # (no cache folder: the kernels compile in memory)
            fd = None
        try:
            if fd is not None:
                fcntl.flock(fd, fcntl.LOCK_EX)
            warmup.ensure_compiled('test session')
        finally:
            if fd is not None:
                os.close(fd)  # (releases the lock)
        _WARM.append(True)


@pytest.fixture(scope='session')
def references(tmp_path_factory):
    """
    Regenerate the synthetic reference recordings (MCAP, sqlite3) with the current model.

    The bags in test/data are a snapshot for docs and readers; a recalibration of the
    model would leave them behind, so the checks use a fresh bag of the same recipe.
    """
    import importlib.util
    spec = importlib.util.spec_from_file_location('make_reference_bag', SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    _, paths = mod.write_references(str(tmp_path_factory.mktemp('reference')))
    return paths


@pytest.fixture(scope='session')
def tool():
    """Return the packaged M18 parameters, for the bag tests."""
    from crimp_twin.config import load_tool
    return load_tool()


@pytest.fixture(scope='session')
def short_run(tool):
    """Run one second of the as-is tool, trigger pressed at 0.1 s."""
    import numpy as np
    from crimp_twin.config import DEFAULT_CONNECTOR
    from crimp_twin.model.simulate import InputSchedule, simulate
    sched = InputSchedule(np.array([0.0, 0.1]), np.array([0.0, 1.0]), np.array([18.0, 18.0]),
                          np.array([0.0, 0.0]))
    return simulate(tool, DEFAULT_CONNECTOR, sched, 1.0)


@pytest.fixture(scope='module')
def context():
    """Return an rclpy context of the test module's own (shut down after it)."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


INTERFACES = os.path.join(REPO_ROOT, 'crimp_twin_interfaces')


def _site(prefix):
    return os.path.join(prefix, 'lib', 'python%d.%d' % sys.version_info[:2], 'site-packages')


def _interfaces_install():
    """
    Return the checkout's install/ if it holds crimp_twin_interfaces as in the sources.

    That is, as ``make build`` left it (the same .action and .msg files); else None: the
    session then builds the interfaces too.
    """
    import filecmp
    install = os.path.join(REPO_ROOT, 'install')
    share = os.path.join(install, 'share', 'crimp_twin_interfaces')
    for kind in ('action', 'msg', 'srv'):
        names = sorted(os.listdir(os.path.join(INTERFACES, kind)))
        if not all(os.path.isfile(os.path.join(share, kind, n))
                   and filecmp.cmp(os.path.join(INTERFACES, kind, n),
                                   os.path.join(share, kind, n), shallow=False)
                   for n in names):
            return None
    return install if os.path.isdir(os.path.join(_site(install), 'crimp_twin_interfaces')) \
        else None


# what setup.py installs into share/crimp_twin (its data_files): source folder, folder
# under share/crimp_twin, the names' endings
SHARED = (('', '', ('package.xml',)), ('config', 'config', ('.yaml',)),
          ('launch', 'launch', ('.launch.py',)), ('urdf', 'urdf', ('.urdf',)),
          ('layouts', 'layouts', ('',)),
          (os.path.join('test', 'data', 'reference_750mcm'),
           os.path.join('bags', 'reference_750mcm'), ('',)))


def _same_tree(source, target, suffixes):
    import filecmp
    names = sorted(n for n in os.listdir(source) if n.endswith(suffixes)
                   and os.path.isfile(os.path.join(source, n)))
    return os.path.isdir(target) and all(
        os.path.isfile(os.path.join(target, n))
        and filecmp.cmp(os.path.join(source, n), os.path.join(target, n), shallow=False)
        for n in names)


def _checkout_install():
    """
    Return the checkout's install/ if ``make build`` left crimp_twin there as in the sources.

    That is, every module of the package and every shared file (package.xml, config,
    launch, urdf, layouts) the same, no module the sources lack, and the kernels the build
    compiled in place; else None: the session then builds its own workspace.
    """
    install = os.path.join(REPO_ROOT, 'install')
    site = os.path.join(_site(install), 'crimp_twin')
    if _interfaces_install() != install or not os.path.isdir(site):
        return None
    source = os.path.join(REPO_ROOT, 'crimp_twin')
    for folder, _, _ in os.walk(source):
        if '__pycache__' in folder:
            continue
        rel = os.path.relpath(folder, source)
        if not _same_tree(folder, os.path.normpath(os.path.join(site, rel)), ('.py',)):
            return None
    for folder, _, files in os.walk(site):  # no module the sources lack
        rel = os.path.relpath(folder, site)
        if '__pycache__' not in folder and any(
                n.endswith('.py') and not os.path.isfile(os.path.join(source, rel, n))
                for n in files):
            return None
    share = os.path.join(install, 'share', 'crimp_twin')
    for folder, target, suffixes in SHARED:
        if not _same_tree(os.path.join(REPO_ROOT, folder), os.path.join(share, target),
                          suffixes):
            return None
    model = os.path.join(site, 'model', '__pycache__')
    compiled = os.path.isdir(model) and any(
        os.path.isfile(os.path.join(model, n, 'compiled.json')) for n in os.listdir(model))
    return install if compiled else None


def _prepend(env, name, *paths):
    env[name] = os.pathsep.join(p for p in (*paths, env.get(name)) if p)


@pytest.fixture(scope='session')
def ros_workspace(tmp_path_factory):
    """
    Build this package with colcon into a temporary workspace (once per session).

    When the checkout's install/ holds this package as in the sources (``make test`` has
    just built it), the workspace is that install, linked: the build, with its compile of
    the kernels, is not done twice.
    crimp_twin_interfaces (an ament_cmake package, a minute or two to build) comes from the
    checkout's install/ when ``make build`` left it there up to date (the workspace's
    ``underlay``), else it is built here too, against the ROS 2 wheels of this venv.
    """
    import shutil
    import subprocess
    ws = tmp_path_factory.mktemp('ws')
    checkout = _checkout_install()
    if checkout:  # what `make test` just built: used as it is (the tests only read it)
        (ws / 'install').symlink_to(checkout)
        (ws / 'underlay').write_text('')
        return ws
    exe = shutil.which('colcon') or os.path.join(os.path.dirname(sys.executable), 'colcon')
    if not os.access(exe, os.X_OK):
        pytest.skip('colcon is not installed')
    underlay = _interfaces_install()
    paths = [REPO_ROOT] if underlay else [REPO_ROOT, INTERFACES]
    env = dict(os.environ)
    _prepend(env, 'PATH', os.path.dirname(sys.executable))
    venv = sys.prefix if os.path.isdir(os.path.join(sys.prefix, 'share', 'ament_index')) \
        else None
    for name in ('AMENT_PREFIX_PATH', 'CMAKE_PREFIX_PATH'):
        _prepend(env, name, underlay, venv)
    done = subprocess.run(
        [exe, '--log-base', str(ws / 'log'), 'build', '--merge-install',
         '--base-paths', *paths, '--build-base', str(ws / 'build'),
         '--install-base', str(ws / 'install'),
         '--cmake-args', '-DBUILD_TESTING=OFF', '-DPython3_EXECUTABLE=%s' % sys.executable],
        cwd=str(ws), env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout + done.stderr
    (ws / 'underlay').write_text(underlay or '')
    return ws


@pytest.fixture(scope='session')
def interfaces(request):
    """
    Return (Crimp action, Float64Stamped) of the built crimp_twin_interfaces.

    The checkout's own folder of it is only a namespace package: the built one comes from
    the session's workspace (the checkout's install/ after ``make build``, else built).
    """
    import importlib.util
    from crimp_twin.node import action
    spec = importlib.util.find_spec('crimp_twin_interfaces')
    if spec is None or spec.origin is None:  # (the source folder: a namespace package)
        ws = request.getfixturevalue('ros_workspace')
        underlay = (ws / 'underlay').read_text()
        for prefix in (str(ws / 'install'), underlay):
            site = _site(prefix) if prefix else ''
            if prefix and os.path.isdir(os.path.join(site, 'crimp_twin_interfaces')):
                sys.path.append(site)  # (a regular package wins over a namespace one)
                break
    types = action.load_interfaces()
    assert types is not None, 'crimp_twin_interfaces built but not importable'
    return types


@pytest.fixture(scope='session')
def ros_env(ros_workspace):
    """Return the environment ``source install/setup.bash`` would give, on top of this one."""
    # by its real path (a linked checkout install/): numba finds its kernels by the path
    # of the module it compiled them for
    prefixes = [os.path.realpath(ros_workspace / 'install'),
                (ros_workspace / 'underlay').read_text()]
    env = dict(os.environ)
    _prepend(env, 'AMENT_PREFIX_PATH', *prefixes)
    _prepend(env, 'PYTHONPATH', *(_site(p) for p in prefixes if p))
    _prepend(env, 'LD_LIBRARY_PATH', *(os.path.join(p, 'lib') for p in prefixes if p))
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST' and env['ROS_DOMAIN_ID']
    return env


ROS2_VERBS = ('ros2launch', 'ros2lifecycle', 'ros2param', 'ros2topic', 'ros2run')


@pytest.fixture(scope='session')
def ros2():
    """
    Return the path of the real ``ros2`` command, or skip.

    It is the one of this interpreter's environment (the wheels of ../shared/ros-tools,
    which `make venv` installs where they exist) or that of a sourced ROS 2 install.
    """
    import importlib.util
    import shutil
    local = os.path.join(os.path.dirname(sys.executable), 'ros2')
    if os.access(local, os.X_OK):
        missing = [m for m in ROS2_VERBS if importlib.util.find_spec(m) is None]
        if missing:
            pytest.skip('the ros2 command here lacks %s' % ', '.join(missing))
        return local
    found = shutil.which('ros2')
    if found is None or not os.environ.get('ROS_DISTRO'):
        pytest.skip('no ros2 command: neither the ros-tools wheels (make venv beside '
                    '../shared/ros-tools) nor a sourced ROS 2 install')
    return found
