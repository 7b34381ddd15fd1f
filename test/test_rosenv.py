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

"""The ROS domain of a session: the caller's when set, else one no participant here uses."""

import os
import re
import socket
import subprocess
import sys

from crimp_twin import rosenv
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFTEST = os.path.join(REPO, 'test', 'conftest.py')
# import the test session's conftest in a fresh interpreter and print what it chose
PROBE = ('import importlib.util, os, sys; sys.path.insert(0, %r); '
         "spec = importlib.util.spec_from_file_location('conftest', %r); "
         'spec.loader.exec_module(importlib.util.module_from_spec(spec)); '
         "print(os.environ['ROS_DOMAIN_ID'], os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'])"
         % (REPO, CONFTEST))


def _probe(**env):
    # (a single pytest process unless `env` names a worker: not this session's worker)
    base = {k: v for k, v in os.environ.items()
            if k != 'ROS_DOMAIN_ID' and not k.startswith('PYTEST_XDIST_')}
    done = subprocess.run([sys.executable, '-c', PROBE], env=dict(base, **env),
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


@pytest.mark.parametrize('given', ['77', '0', '150'])
def test_the_session_keeps_a_domain_the_caller_set(given):
    assert _probe(ROS_DOMAIN_ID=given) == [given, 'LOCALHOST']


@pytest.mark.parametrize('env', [{}, {'ROS_DOMAIN_ID': ''}])
def test_without_one_the_session_picks_a_free_domain(env):
    domain, rng = _probe(**env)
    assert int(domain) in rosenv.DOMAIN_IDS and rng == 'LOCALHOST'


def _free_pair(ports, step=1):
    """Return an id d of DOMAIN_IDS with d and d + step free on this host."""
    return next(d for d in rosenv.DOMAIN_IDS[:-step]
                if not rosenv.domain_in_use(d, ports)
                and not rosenv.domain_in_use(d + step, ports))


def _workers(count, **env):
    return [_probe(PYTEST_XDIST_WORKER='gw%d' % i, PYTEST_XDIST_WORKER_COUNT=str(count),
                   **env) for i in range(count)]


def test_each_worker_takes_the_callers_domain_plus_its_index():
    given = _free_pair(rosenv.bound_udp_ports())
    assert _workers(2, ROS_DOMAIN_ID=str(given)) == [
        [str(given), 'LOCALHOST'], [str(given + 1), 'LOCALHOST']]


@pytest.mark.parametrize('env', [{}, {'ROS_DOMAIN_ID': ''}])
def test_without_one_each_worker_picks_a_free_domain_of_its_own(env):
    chosen = _workers(3, **env)
    assert all(rng == 'LOCALHOST' and int(d) in rosenv.DOMAIN_IDS for d, rng in chosen)
    assert len({d for d, _ in chosen}) == 3


def test_worker_domains_differ_when_the_callers_ones_are_taken():
    ports = rosenv.bound_udp_ports()
    start = next(d for d in rosenv.DOMAIN_IDS[:-3]
                 if not any(rosenv.domain_in_use(d + i, ports) for i in range(4)))
    low = rosenv.PORT_BASE + rosenv.DOMAIN_GAIN * start
    # domains `start` and `start + 1` taken, before any worker has started a participant:
    # worker 0 goes on to start + 2, worker 1 to start + 3 (not both to start + 2)
    with _bind(low + 12), _bind(low + rosenv.DOMAIN_GAIN + 12):
        assert [rosenv.worker_domain_id(i, 2, start) for i in (0, 1)] == [start + 2, start + 3]
    assert [rosenv.worker_domain_id(i, 2, start) for i in (0, 1)] == [start, start + 1]
    # a caller's id outside the range is worker 0's own; the others stay in the range
    taken = rosenv.domain_in_use(150)  # (its ports are in the ephemeral range)
    assert rosenv.worker_domain_id(0, 2, 150) == 150 or taken
    assert rosenv.worker_domain_id(1, 2, 150) in rosenv.DOMAIN_IDS


def _bind(port):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(('127.0.0.1', port))
    return sock


def test_a_domain_with_a_bound_participant_port_is_skipped():
    ports = rosenv.bound_udp_ports()
    start = next(d for d in rosenv.DOMAIN_IDS[:-1]
                 if not rosenv.domain_in_use(d, ports)
                 and not rosenv.domain_in_use(d + 1, ports))
    low = rosenv.PORT_BASE + rosenv.DOMAIN_GAIN * start
    with _bind(low + 12) as sock:  # a unicast participant port of domain `start`
        assert sock.getsockname()[1] in rosenv.bound_udp_ports()
        assert rosenv.domain_in_use(start)
        assert rosenv.free_domain_id(start) == start + 1
    assert rosenv.free_domain_id(start) == start
    assert rosenv.free_domain_id(start + len(rosenv.DOMAIN_IDS)) == start  # wraps around


def test_pin_to_localhost_respects_an_explicit_or_given_id(monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', '33')
    assert rosenv.pin_to_localhost()['ROS_DOMAIN_ID'] == '33'
    assert rosenv.pin_to_localhost(12)['ROS_DOMAIN_ID'] == '12'
    monkeypatch.delenv('ROS_DOMAIN_ID')
    assert int(rosenv.pin_to_localhost(start=5)['ROS_DOMAIN_ID']) in rosenv.DOMAIN_IDS


# what starts a DDS participant in a test module: rclpy initialised or a node made here, a
# fixture that gives a context or the ros2 client's environment, a node process started
DDS_SIGNS = re.compile(r'rclpy\.(init|create_node)\(|SimNode\(|MonitorNode\(|\bros_env\b'
                       r'|\brunning\(|--live\b'
                       r'|\bStarted\(|def test_\w+\([^)]*\b(context|ros2|cell)\b'
                       r"|'(sim|sim_managed|operator|monitor)', '--ros-args'")


def test_every_module_that_starts_dds_is_in_the_dds_group():
    """Each DDS module is in a DDS group of conftest: those start first, one per worker."""
    import conftest
    folder = os.path.dirname(os.path.abspath(__file__))
    found = set()
    for name in sorted(os.listdir(folder)):
        if name.startswith('test_') and name.endswith('.py') and name != 'test_rosenv.py':
            with open(os.path.join(folder, name), encoding='utf-8') as fh:
                if DDS_SIGNS.search(fh.read()):
                    found.add(name[:-3])
    assert found - conftest.DDS_MODULES == set()
    assert sum(map(len, conftest.DDS_GROUPS.values())) == len(conftest.DDS_MODULES)  # one each
    assert 'test_node' in found and 'test_ros2_cli' in found  # the scan sees them
