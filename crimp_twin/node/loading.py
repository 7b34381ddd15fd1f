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

A mixin of ``SimNode``.  The ``tool_state`` and ``/diagnostics`` publishers come first,
``tool_state`` says LOADING (latched: transient local), and a thread publishes a
diagnostics status every period saying what is loading and for how long, until the
model is ready; the executor does not spin meanwhile (the node is being constructed, or
in its configure transition).  A machine whose cache holds no compiled kernels compiles
them here, once, with one log line saying why (``crimp_twin.warmup``).
"""

import contextlib
import threading
import time

from . import convert
from .diagnostics import DIAGNOSTICS_PERIOD_S
from .interface import DIAGNOSTICS_QOS, STATE_QOS
from ..model import _jit
from ..twin import realtime


class LoadingMixin:
    """Publish LOADING and loading diagnostics while the model loads (or compiles)."""

    def _make_status_publishers(self):
        """Create the tool_state and diagnostics publishers (before the model loads)."""
        self._pub_state = self._publisher(convert.String, 'tool_state', STATE_QOS)
        self._pub_diag = self._publisher(convert.DiagnosticArray, '/diagnostics',
                                         DIAGNOSTICS_QOS)

    @contextlib.contextmanager
    def _loading(self):
        """Say LOADING, and what loads, until the block ends; compile first if needed."""
        from rclpy.executors import ExternalShutdownException
        from ..warmup import compile_in_child
        fits, why = _jit.cache_status()
        what = 'loading the model' if fits else 'compiling the model (%s)' % why
        self.state = realtime.LOADING
        self._pub_state.publish(convert.string(realtime.LOADING))
        stop = threading.Event()
        start = time.monotonic()

        def beat():
            while self.context.ok():  # (a Ctrl-C shuts the context down: nothing to say)
                try:
                    self._publish_loading(what, time.monotonic() - start)
                except Exception:  # noqa: B902  (the context went down while it published)
                    if self.context.ok():
                        raise
                    return
                if stop.wait(DIAGNOSTICS_PERIOD_S):
                    return

        thread = threading.Thread(target=beat, name='crimp_twin-loading', daemon=True)
        thread.start()
        try:
            # in a child process, so that a Ctrl-C ends it at once (it took 20 s and more)
            if not fits and compile_in_child(self.get_name(), progress=self._log_while_up,
                                             alive=self.context.ok) is None:
                raise ExternalShutdownException()  # (Ctrl-C: no model to load)
            yield
        finally:
            stop.set()
            thread.join()

    def _log_while_up(self, line):
        # after a Ctrl-C the context is down: rcl would print 'Failed to publish log message'
        if self.context.ok():
            self.get_logger().info(line)

    def _publish_loading(self, what, elapsed_s):
        self._pub_diag.publish(convert.diagnostics(
            self.get_clock().now().to_msg(), name='%s: real-time model'
            % self.get_fully_qualified_name(), hardware_id=self.tool.name, level=convert.OK,
            message='%s: %s (%.0f s)' % (realtime.LOADING, what, elapsed_s),
            values={'state': realtime.LOADING, 'loading': what, 'loading_s': elapsed_s}))
