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
docs/sweeps.md's cluster commands, run as written: nothing of theirs listens beyond 127.0.0.1.

The ``dask scheduler`` and ``dask worker`` lines of the doc run unchanged but for their
ports (free ones here, so that two runs on one host do not collide); the kernel's socket
table then shows every listening socket of those processes and their children on the
loopback address.  (``optimize --scheduler`` on a live cluster takes minutes, most of them
the workers' first model compile: here only its refusal of an unreachable scheduler.)
"""

import os
import re
import shlex
import signal
import socket
import subprocess
import sys
import time

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(REPO, 'docs', 'sweeps.md')
BIN = os.path.dirname(sys.executable)
LOOPBACK = ('127.0.0.1', '::ffff:127.0.0.1', '::1')


def doc_command(start):
    """Return the argv of the doc's indented command line that starts with ``start``."""
    with open(DOC, encoding='utf-8') as fh:
        lines = [line.strip() for line in fh if line.startswith('    ' + start)]
    assert len(lines) == 1, 'docs/sweeps.md: one %r line expected, got %r' % (start, lines)
    return shlex.split(lines[0])


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _address(hex_address):
    """Decode a /proc/net/tcp{,6} local address to (ip text, port)."""
    ip_hex, port_hex = hex_address.split(':')
    raw = bytes.fromhex(ip_hex)
    if len(raw) == 4:
        ip = socket.inet_ntop(socket.AF_INET, raw[::-1])
    else:  # four little-endian 32-bit words
        ip = socket.inet_ntop(socket.AF_INET6, b''.join(raw[i:i + 4][::-1]
                                                        for i in range(0, 16, 4)))
    return ip, int(port_hex, 16)


def listening():
    """Return {socket inode: (ip, port)} of every TCP socket in LISTEN (state 0A)."""
    found = {}
    for table in ('/proc/net/tcp', '/proc/net/tcp6'):
        with open(table) as fh:
            for row in fh.readlines()[1:]:
                cols = row.split()
                if cols[3] == '0A':
                    found[int(cols[9])] = _address(cols[1])
    return found


def family(root_pids):
    """Return the pids of ``root_pids`` and all their descendants."""
    parents = {}
    for entry in os.listdir('/proc'):
        if entry.isdigit():
            try:
                with open('/proc/%s/stat' % entry) as fh:
                    ppid = int(fh.read().rsplit(')', 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            parents.setdefault(ppid, []).append(int(entry))
    pids, todo = set(), list(root_pids)
    while todo:
        pid = todo.pop()
        if pid not in pids:
            pids.add(pid)
            todo.extend(parents.get(pid, []))
    return pids


def socket_inodes(pid):
    inodes = set()
    try:
        for fd in os.listdir('/proc/%d/fd' % pid):
            target = os.readlink('/proc/%d/fd/%s' % (pid, fd))
            match = re.match(r'socket:\[(\d+)\]', target)
            if match:
                inodes.add(int(match.group(1)))
    except OSError:
        pass  # the process ended meanwhile
    return inodes


@pytest.fixture(scope='module')
def cluster(tmp_path_factory):
    if not os.access(os.path.join(BIN, 'dask'), os.X_OK):
        pytest.skip('no dask command beside this interpreter')
    port, dash = free_port(), free_port()
    folder = tmp_path_factory.mktemp('cluster')
    procs = []
    try:
        for start in ('dask scheduler', 'dask worker'):
            argv = [a.replace('8786', str(port)).replace('8787', str(dash))
                    for a in doc_command(start)]
            argv[0] = os.path.join(BIN, 'dask')
            log = open(folder / ('%s.log' % start.split()[1]), 'w')
            # (the workers import this package: here from the checkout, not installed)
            env = dict(os.environ, PYTHONPATH=os.pathsep.join(
                p for p in (REPO, os.environ.get('PYTHONPATH')) if p))
            procs.append((subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                           env=env, start_new_session=True), log))
        address = 'tcp://127.0.0.1:%d' % port
        from distributed import Client
        end = time.monotonic() + 120
        while True:
            try:
                with Client(address, timeout=5) as client:
                    if len(client.nthreads()) >= 2:
                        break
            except OSError:
                pass
            assert time.monotonic() < end, 'the cluster did not come up: %s' % (
                [(folder / n).read_text() for n in ('scheduler.log', 'worker.log')])
            time.sleep(1.0)
        yield address, [p.pid for p, _ in procs]
    finally:
        for proc, log in reversed(procs):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
            log.close()


def test_the_docs_cluster_listens_on_loopback_only(cluster):
    _, roots = cluster
    pids = family(roots)
    assert len(pids) >= 4  # scheduler, nanny process, two workers
    table = listening()
    mine = {inode: table[inode] for pid in pids for inode in socket_inodes(pid)
            if inode in table}
    # the scheduler, its dashboard, the nannies, the workers and their HTTP servers
    assert len(mine) >= 2 + 3 * 2, mine
    elsewhere = {addr for addr in mine.values() if addr[0] not in LOOPBACK}
    assert not elsewhere, 'listening beyond the loopback: %s' % sorted(elsewhere)


def test_optimize_names_a_scheduler_it_cannot_reach():
    port = free_port()  # nothing listens there
    done = subprocess.run([sys.executable, '-m', 'crimp_twin', 'optimize', '--scheduler',
                           'tcp://127.0.0.1:%d' % port, '--points', '2', '--quiet'],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    assert done.returncode == 2, done.stdout + done.stderr
    assert 'dask scheduler tcp://127.0.0.1:%d' % port in done.stderr
    assert 'Traceback' not in done.stderr
