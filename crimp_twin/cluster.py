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
Connecting to a running dask scheduler: a real deadline and a worker environment check.

``connect_scheduler`` is what ``sweep --scheduler`` (and any other tool that runs on a
remote cluster) calls.  Within one deadline (CONNECT_TIMEOUT_S) it

1. for a ``tcp://`` address, reads the scheduler's greeting on a plain socket: dask's
   handshake frame, at most HANDSHAKE_MAX_BYTES, which must decode to dask's handshake.
   An address that accepts and never speaks, or a listener that sends something else,
   fails here, in one line, before dask's own reader (which waits for the greeting
   without a timeout, and allocates whatever frame size the peer declares);
2. opens the dask Client, waits for at least one worker, and
3. asks every worker for the crimp_twin it would import (a function sent by value, so a
   worker without the package can answer), and refuses, in one line, workers whose
   package is missing or of another version: their tasks would fail to deserialize.

Trust: connecting to a scheduler trusts it with pickles.  The scheduler and its workers
send back results that the client unpickles, so whoever controls the scheduler can run
code on the client.  Connect only to a cluster you (or people you trust) run.
"""

import socket
import struct
import threading
import time

from . import __version__
from .model.params import ParamError

CONNECT_TIMEOUT_S = 10.0
# dask's greeting is a few hundred bytes (compression, python and pickle versions)
HANDSHAKE_MAX_BYTES = 64 * 1024
PACKAGE = 'crimp_twin'


class SchedulerError(ParamError):
    """The scheduler cannot be used: unreachable, not dask, or mismatched workers."""


def _fail(address, why):
    return SchedulerError('dask scheduler %s: %s' % (address, why))


def _recv_exactly(sock, n, deadline, address):
    chunks, got = [], 0
    while got < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise _fail(address, 'no answer from the scheduler within %g s (a listener that '
                        'accepts but is not a dask scheduler?)' % CONNECT_TIMEOUT_S)
        sock.settimeout(left)
        try:
            chunk = sock.recv(min(n - got, 65536))
        except socket.timeout:
            continue
        if not chunk:
            raise _fail(address, 'closed the connection during the handshake (not a dask '
                        'scheduler?)')
        chunks.append(chunk)
        got += len(chunk)
    return b''.join(chunks)


def probe_greeting(address, deadline):
    """
    Read and check a dask scheduler's greeting at ``tcp://host:port`` before ``deadline``.

    Returns the decoded handshake (a dict).  SchedulerError when nothing answers in
    time, the declared frame is larger than HANDSHAKE_MAX_BYTES, or it does not decode.
    """
    # dask only for a parallel run (the optional extra crimp_twin[dask])
    from distributed.comm.addressing import get_address_host_port
    from distributed.protocol import loads
    from distributed.protocol.utils import unpack_frames
    try:
        host, port = get_address_host_port(address)
    except ValueError as exc:
        raise _fail(address, str(exc)) from None
    try:
        sock = socket.create_connection(
            (host, port), timeout=max(0.01, deadline - time.monotonic()))
    except OSError as exc:
        raise _fail(address, 'cannot connect within %g s (%s)'
                    % (CONNECT_TIMEOUT_S, exc.strerror or exc)) from None
    with sock:
        (size,) = struct.unpack('Q', _recv_exactly(sock, 8, deadline, address))
        if size > HANDSHAKE_MAX_BYTES:
            raise _fail(address, 'the greeting declares %d bytes, more than a dask handshake '
                        '(%d): not a dask scheduler' % (size, HANDSHAKE_MAX_BYTES))
        body = _recv_exactly(sock, size, deadline, address)
        try:
            frames, missing = unpack_frames(body, partial=True)
            if missing:
                raise ValueError('%d frames beyond the greeting' % len(missing))
            greeting = loads(frames, deserialize=False)
        except Exception as exc:  # noqa: B902  (any decoding failure means: not dask)
            raise _fail(address, 'the greeting is not a dask handshake (%s: %s)'
                        % (type(exc).__name__, str(exc)[:120])) from None
    if not isinstance(greeting, dict) or 'python' not in greeting:
        raise _fail(address, 'the greeting is not a dask handshake')
    return greeting


def _worker_package():
    """Return (version or None, problem or None) of the crimp_twin a worker imports."""
    try:
        import crimp_twin
    except Exception as exc:  # noqa: B902  (report, on the client)
        return None, '%s: %s' % (type(exc).__name__, exc)
    return getattr(crimp_twin, '__version__', None), None


# sent by value (no module to import on the worker): a copy of _worker_package's code
_WORKER_CHECK = type(_worker_package)(_worker_package.__code__, {'__builtins__': __builtins__},
                                      '_crimp_twin_worker_check')


def environment_problem(reports, version=__version__):
    """
    Return one line on the workers whose crimp_twin differs from ``version``, else None.

    ``reports`` maps a worker address to ``(version or None, import problem or None)``.
    """
    bad = []
    for worker, (found, problem) in sorted(reports.items()):
        if problem is not None:
            bad.append('%s cannot import it (%s)' % (worker, problem))
        elif found != version:
            bad.append('%s has %s' % (worker, found or 'no version'))
    if not bad:
        return None
    more = ' (and %d more)' % (len(bad) - 1) if len(bad) > 1 else ''
    return ('%d of %d workers lack %s %s (the version of this client): %s%s; install this '
            'version on every worker' % (len(bad), len(reports), PACKAGE, version, bad[0],
                                         more))


def _open(address, deadline, result):
    # dask only for a parallel run (the optional extra crimp_twin[dask])
    from distributed import Client
    client = None
    try:
        if address.startswith('tcp://') or '://' not in address:
            probe_greeting(address, deadline)
        try:
            client = Client(address, timeout=max(0.5, deadline - time.monotonic()))
            client.wait_for_workers(1, timeout=max(0.5, deadline - time.monotonic()))
        except (OSError, TimeoutError) as exc:
            raise _fail(address, '%s (within %g s)' % (
                str(exc).split('\n')[0] or type(exc).__name__, CONNECT_TIMEOUT_S)) from None
        problem = environment_problem(client.run(_WORKER_CHECK))
        if problem is not None:
            raise _fail(address, problem)
        result['client'] = client
    except SchedulerError as exc:
        result['error'] = exc
    except Exception as exc:  # noqa: B902  (dask's errors: one line, not a traceback)
        why = str(exc).split('\n')[0][:200]
        result['error'] = _fail(address, '%s: %s' % (type(exc).__name__, why))
    if 'client' not in result and client is not None:
        _close_quietly(client)


def _close_quietly(client):
    try:
        client.close(timeout=2)
    except Exception:  # noqa: B902  (closing a broken client must not hide the error)
        pass


def connect_scheduler(address, timeout_s=None):
    """
    Return a dask Client on the scheduler at ``address`` with checked workers.

    Everything (greeting, client, the first worker, the environment check) happens
    within ``timeout_s`` (default CONNECT_TIMEOUT_S); SchedulerError, one line naming
    the address, otherwise.  The connection runs in a daemon thread, so a peer that
    stalls dask beyond the deadline cannot hold this process.
    """
    import distributed  # noqa: F401  (imported before the clock starts: seconds under load)
    limit = CONNECT_TIMEOUT_S if timeout_s is None else float(timeout_s)
    deadline = time.monotonic() + limit
    result = {}
    worker = threading.Thread(target=_open, args=(address, deadline, result),
                              name='crimp_twin-connect', daemon=True)
    worker.start()
    worker.join(limit + 2.0)  # the steps keep to the deadline; this is the backstop
    if worker.is_alive():
        raise _fail(address, 'no usable answer within %g s' % limit)
    if 'error' in result:
        raise result['error']
    return result['client']
