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
Nothing looks dead while the model loads: LOADING, diagnostics, and a patient operator.

The node's warm-up is held on an event, so the loading phase lasts as long as the test
needs, whatever the machine's speed; a listener in the same process plays ``ros2 topic
echo``.  The operator's wait runs on a stand-in node, without DDS.
"""

import io
import threading
import time

from crimp_twin.cli.operator import OperatorTimeout, Script
from crimp_twin.node import sim_node
from crimp_twin.node.interface import STATE_QOS
from diagnostic_msgs.msg import DiagnosticArray
import helpers
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String

WAIT_S = 60.0
NAMESPACE = 'loading'


def wait_for(predicate, what, timeout=WAIT_S):
    helpers.wait_for(predicate, what, timeout)


class Listener(Node):
    """tool_state and the twin's diagnostics statuses, as a user's tools see them."""

    def __init__(self, context):
        super().__init__('crimp_listener', namespace=NAMESPACE, context=context)
        self.states = []
        self.statuses = []
        self.create_subscription(String, 'tool_state', lambda m: self.states.append(m.data),
                                 STATE_QOS)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10)

    def _on_diag(self, msg):
        for status in msg.status:
            if status.name.startswith('/%s/' % NAMESPACE):
                self.statuses.append({kv.key: kv.value for kv in status.values})


@pytest.fixture
def held_warm_up(monkeypatch):
    """Hold the node's warm-up until the test sets the returned event."""
    gate = threading.Event()
    real = sim_node.warm_up

    def held(*args, **kwargs):
        assert gate.wait(WAIT_S), 'the test never released the warm-up'
        return real(*args, **kwargs)

    monkeypatch.setattr(sim_node, 'warm_up', held)
    yield gate
    gate.set()


@pytest.fixture
def listener():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Listener(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    yield node, context
    executor.shutdown(timeout_sec=5.0)
    thread.join(timeout=5.0)
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def _in_thread(fn):
    box = {}

    def run():
        try:
            box['value'] = fn()
        except BaseException as exc:  # noqa: B902  (re-raised by the test)
            box['error'] = exc
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, box


def _loading_seen(probe):
    wait_for(lambda: probe.states == ['LOADING'], 'a latched LOADING (states %r)'
             % probe.states)
    wait_for(lambda: any(s.get('state') == 'LOADING' for s in probe.statuses),
             'a diagnostics status saying LOADING')
    status = [s for s in probe.statuses if s.get('state') == 'LOADING'][-1]
    assert status['loading'].startswith(('loading the model', 'compiling the model'))
    assert float(status['loading_s']) >= 0.0


@pytest.mark.parametrize('managed', [False, True], ids=['sim', 'sim_managed'])
def test_the_node_says_loading_at_once_then_its_state(held_warm_up, listener, managed):
    probe, context = listener
    params = [Parameter('max_lag_s', value=2.0)]
    if managed:
        from crimp_twin.node.managed import ManagedSimNode
        node = ManagedSimNode(namespace=NAMESPACE, context=context, parameter_overrides=params)
        thread, box = _in_thread(node.trigger_configure)
    else:
        thread, box = _in_thread(lambda: sim_node.SimNode(
            namespace=NAMESPACE, context=context, parameter_overrides=params))
    try:
        _loading_seen(probe)
        assert thread.is_alive()  # still loading: the warm-up is held
        held_warm_up.set()
        thread.join(WAIT_S)
        assert 'error' not in box, box
        if managed:
            wait_for(lambda: probe.states[-1:] == ['INACTIVE'], 'INACTIVE after configure')
            node.trigger_activate()
        else:
            node = box['value']
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        end = time.monotonic() + WAIT_S
        while probe.states[-1:] != ['IDLE'] and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        assert probe.states[-1] == 'IDLE', probe.states
        executor.remove_node(node)
    finally:
        held_warm_up.set()
        thread.join(WAIT_S)
        if managed or 'value' in box:
            node.destroy_node()


class StandIn:
    """The operator node's attributes that ``Script.connect`` reads, driven by a timeline."""

    def __init__(self, timeline):
        self.timeline = timeline  # [(seconds from start, state, diagnostics count)]
        self.start = time.monotonic()
        self.state = None
        self.diag = None
        self.diag_count = 0
        self.energy = None
        self.trigger = self.retract = self.voltage = self.client = self
        self.presses = []

    def server_is_ready(self):
        # the sim's ~/crimp action server: up once the model has loaded
        return self.state == 'IDLE'

    def get_subscription_count(self):
        return 1 if self.energy is not None else 0

    def press(self, publisher, value):
        self.presses.append(value)

    def spin_once(self, timeout_sec):
        time.sleep(timeout_sec)
        now = time.monotonic() - self.start
        for t, state, count in self.timeline:
            if now >= t:
                self.state, self.diag_count = state, count
                self.diag = {'loading': 'compiling the model (test)'}
                self.energy = 0.0 if state == 'IDLE' else None


def _script(timeline, timeout_s):
    node = StandIn(timeline)
    return Script(node, node, timeout_s=timeout_s), node


def test_the_operator_waits_for_a_loading_sim_while_it_gives_news(capsys):
    # LOADING for 4 timeouts, a heartbeat every half timeout, then IDLE
    beats = [(0.05 + 0.1 * k, 'LOADING', k) for k in range(8)]
    script, node = _script(beats + [(0.85, 'IDLE', 8)], timeout_s=0.2)
    script.connect()
    assert node.state == 'IDLE'
    err = capsys.readouterr().err
    assert err.startswith('operator: waiting for the sim: LOADING, compiling the model (test)')


def test_the_operator_times_out_on_a_sim_that_stops_giving_news():
    script, node = _script([(0.05, 'LOADING', 1), (0.1, 'LOADING', 2)], timeout_s=0.3)
    script.out = io.StringIO()
    start = time.monotonic()
    with pytest.raises(OperatorTimeout, match='without news waiting for the sim .*LOADING'):
        script.connect()
    assert time.monotonic() - start >= 0.4  # counted from the last news, not the start


def test_the_operator_times_out_on_a_sim_that_never_appears():
    script, _ = _script([], timeout_s=0.2)
    with pytest.raises(OperatorTimeout, match='the sim .its tool_state.'):
        script.connect()


def test_ctrl_c_during_a_first_start_compile_ends_sim_cleanly(tmp_path):
    """
    Issue 29.13: Ctrl-C during the compile was honoured only when it ended (20-23 s).

    And then with a traceback from the loading thread and 'Failed to publish log message'
    lines.  The cache here is empty (its stamp lists no machine, so nothing is seeded from
    the package's), so the node compiles; SIGINT comes as it says so.  The process must
    end before the compile's first target (the full model, tens of seconds) is done: no
    progress line of it, no ready line.
    """
    import os
    import signal
    import subprocess
    import sys
    from crimp_twin.model import _jit
    cache = tmp_path / 'cache' / os.path.basename(_jit.cache_folder())
    cache.mkdir(parents=True)
    (cache / _jit.STAMP).write_text('{"machines": []}')
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / 'cache'),
               PYTHONPATH=root + os.pathsep + os.environ.get('PYTHONPATH', ''))
    err = tmp_path / 'sim.err'
    with open(err, 'w') as fh:
        proc = subprocess.Popen([sys.executable, '-m', 'crimp_twin', 'sim', '--ros-args',
                                 '-r', '__ns:=/ctrl_c'], env=env, cwd=str(tmp_path),
                                stdout=subprocess.DEVNULL, stderr=fh)
    try:
        wait_for(lambda: 'compiling the model once' in err.read_text()
                 or proc.poll() is not None, 'the compile to start', timeout=300.0)
        assert proc.poll() is None, err.read_text()
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=300.0)  # (a watchdog: the assertions below are the test)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    text = err.read_text()
    assert rc == 0, text
    assert 'Traceback' not in text and 'Failed to publish' not in text, text
    assert '[1/3] full model' not in text and 'ready: ' not in text, text
    assert _jit.cache_status()[0]  # (this session's own cache is untouched)
