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
The node while it loads the model: visible at once, never silent.

``loading(node)``, at configure.  The ``tool_state`` and ``/diagnostics`` publishers come
first,
``tool_state`` says LOADING (latched: transient local), and a thread publishes a
diagnostics status every period saying what is loading and for how long, until the
model is ready; the executor does not spin meanwhile (the node is being constructed, or
in its configure transition).  A machine whose cache holds no compiled kernels compiles
them here, once, with one log line saying why (``crimp_twin.warmup``).
"""

import contextlib
import threading
import time

from rclpy.executors import ExternalShutdownException

from . import convert
from .diagnostics import DIAGNOSTICS_PERIOD_S
from ..model import _jit
from ..twin import realtime
from ..warmup import compile_in_child


@contextlib.contextmanager
def loading(node):
    """Say LOADING, and what loads, until the block ends; compile first if needed."""
    fits, why = _jit.cache_status()
    what = 'loading the model' if fits else 'compiling the model (%s)' % why
    node.streams.say(realtime.LOADING)
    stop = threading.Event()
    start = time.monotonic()

    def beat():
        while node.context.ok():  # (a Ctrl-C shuts the context down: nothing to say)
            try:
                publish_loading(node, what, time.monotonic() - start)
            except Exception:  # noqa: B902  (the context went down while it published)
                if node.context.ok():
                    raise
                return
            if stop.wait(DIAGNOSTICS_PERIOD_S):
                return

    def log_while_up(line):
        # after a Ctrl-C the context is down: rcl would print 'Failed to publish log message'
        if node.context.ok():
            node.get_logger().info(line)

    thread = threading.Thread(target=beat, name='crimp_twin-loading', daemon=True)
    thread.start()
    try:
        # in a child process, so that a Ctrl-C ends it at once (it took 20 s and more)
        if not fits and compile_in_child(node.get_name(), progress=log_while_up,
                                         alive=node.context.ok) is None:
            raise ExternalShutdownException()  # (Ctrl-C: no model to load)
        yield
    finally:
        stop.set()
        thread.join()


def publish_loading(node, what, elapsed_s):
    """Publish the diagnostics of a node loading its model."""
    node.streams.pub_diag.publish(convert.diagnostics(
        node.get_clock().now().to_msg(), name='%s: real-time model'
        % node.get_fully_qualified_name(), hardware_id=node.params.tool.name, level=convert.OK,
        message='%s: %s (%.0f s)' % (realtime.LOADING, what, elapsed_s),
        values={'state': realtime.LOADING, 'loading': what, 'loading_s': elapsed_s}))
