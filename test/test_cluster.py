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

"""``--scheduler``: hostile or silent listeners, missing packages on workers, one line each."""

import contextlib
import os
import socket
import struct
import subprocess
import sys
import threading
import time

from crimp_twin import __version__, cluster
from crimp_twin.cli import sweep as sweep_cli
import pytest

# short crimps: the run itself is not what these tests are about
ARGV = ['--grid', 'gear.ratio=9,12', '--set', 'solver.time_limit_s=0.1']


@contextlib.contextmanager
def listener(behaviour):
    """Run a loopback TCP server that accepts, then stays silent or sends ``behaviour``."""
    server = socket.socket()
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(('127.0.0.1', 0))
    server.listen(8)
    stop = threading.Event()
    conns = []

    def serve():
        server.settimeout(0.1)
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except OSError:
                continue
            conns.append(conn)
            try:
                while behaviour is not None and not stop.is_set():
                    conn.sendall(behaviour)
                    time.sleep(0.01)
            except OSError:
                pass

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield 'tcp://127.0.0.1:%d' % server.getsockname()[1]
    finally:
        stop.set()
        thread.join(5)
        for conn in conns:
            conn.close()
        server.close()


def _one_line_exit_2(capsys, argv):
    rc = sweep_cli.main(ARGV + ['--quiet'] + argv)
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert len(err.splitlines()) == 1 and 'Traceback' not in err, err
    return err


def test_a_listener_that_never_answers_fails_at_the_deadline(capsys, monkeypatch):
    monkeypatch.setattr(cluster, 'CONNECT_TIMEOUT_S', 1.5)  # the mechanism, not the 10 s
    with listener(None) as address:
        start = time.monotonic()
        err = _one_line_exit_2(capsys, ['--scheduler', address])
        waited = time.monotonic() - start
    assert 'sweep: error: dask scheduler %s: no answer from the scheduler within 1.5 s' \
        % address in err
    assert waited < 60.0  # a deadline, not a hang (generous: a loaded machine)


@pytest.mark.parametrize('garbage,match', [
    (b'\xff' * 4096, 'the greeting declares 18446744073709551615 bytes, more than a dask '
     'handshake'),
    # a plausible frame size, then bytes that are no dask message
    (struct.pack('Q', 64) + b'HTTP/1.1 200 OK\r\n' * 8, 'the greeting is not a dask handshake'),
])
def test_a_listener_sending_garbage_is_refused_in_one_line(capsys, garbage, match):
    with listener(garbage) as address:
        err = _one_line_exit_2(capsys, ['--scheduler', address])
    assert ('dask scheduler %s: ' % address) in err and match in err


def test_a_refused_connection_is_one_line(capsys):
    err = _one_line_exit_2(capsys, ['--scheduler', 'tcp://127.0.0.1:9'])
    assert 'dask scheduler tcp://127.0.0.1:9: cannot connect' in err


def test_worker_reports_are_compared_with_this_version():
    assert cluster.environment_problem({'tcp://a:1': (__version__, None)}) is None
    line = cluster.environment_problem({
        'tcp://a:1': (__version__, None), 'tcp://b:2': ('0.0.1', None),
        'tcp://c:3': (None, "ModuleNotFoundError: No module named 'crimp_twin'")})
    assert line.startswith('2 of 3 workers lack crimp_twin %s' % __version__)
    assert 'tcp://b:2 has 0.0.1 (and 1 more)' in line and '\n' not in line


def test_a_worker_without_the_package_is_refused_at_connect_time(capsys, tmp_path):
    from distributed import LocalCluster
    env = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}
    with LocalCluster(n_workers=0, host='127.0.0.1', dashboard_address=None,
                      scheduler_kwargs={'dashboard_address': '127.0.0.1:0'}) as local:
        # a worker in a folder where crimp_twin does not import, as on a foreign machine
        worker = subprocess.Popen(
            [sys.executable, '-m', 'distributed.cli.dask_worker', local.scheduler_address,
             '--nthreads', '1', '--no-nanny', '--host', '127.0.0.1', '--no-dashboard'],
            cwd=str(tmp_path), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            local.wait_for_workers(1, timeout=120)
            err = _one_line_exit_2(capsys, ['--scheduler', local.scheduler_address])
        finally:
            worker.terminate()
            worker.wait(30)
    assert '1 of 1 workers lack crimp_twin %s' % __version__ in err
    assert "cannot import it (ModuleNotFoundError: No module named 'crimp_twin')" in err


def test_failed_designs_say_so_under_quiet(capsys):
    rc = sweep_cli.main(['--grid', 'gear.ratio=9', '--grid', 'gear.efficiency=1.5',
                         '--set', 'solver.time_limit_s=0.1', '--jobs', '1', '--quiet'])
    out, err = capsys.readouterr()
    assert rc == 1 and out == ''
    assert err.startswith('sweep: 1 of 1 designs failed (first: gear.ratio=9, '
                          'gear.efficiency=1.5: ParamError: gear.efficiency: must be in (0, 1]')
    assert len(err.strip().splitlines()) == 1
