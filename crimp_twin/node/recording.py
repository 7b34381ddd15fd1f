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
The node's optional recording (``record_bag``): open the bag, write to it, close it.

``Recording`` owns the recorder, the bag thread and the bag's epoch; a failure to write
stops the recording, never the node.

The bag is opened, written and closed in one thread of its own, whatever thread asks:
the tick thread (node/ticker.py) writes the outputs, the executor's callbacks the inputs,
states and diagnostics, and an sqlite3 connection may only be used in the thread that made
it.  The writes are queued in order (a write never waits for the disk in the tick); a
close waits for the queue.  A failed write is logged once and stops the recording: the
bag thread detaches the recorder under the node's model lock (the tick reads it under
that lock), then marks the bag incomplete.  Nothing waits for the bag thread while it
holds the model lock, so the bag thread may always take it.
"""

from concurrent.futures import ThreadPoolExecutor
import sys
import threading

from rclpy.serialization import serialize_message

from ..config import default_params_file
from ..model.params import ParamError


class Recording:
    """Record the node's inputs, outputs and states to a bag (``crimp_twin.bag``)."""

    def __init__(self, node):
        self.node = node
        self.recorder = None
        self._writer = None
        self._bag_thread_id = None
        self._epoch_ns = 0

    def start(self, path, storage, voltage):
        """Open the bag at ``path`` in its own thread; ParamError (one line) if it cannot."""
        try:  # (rosbags: an optional dependency, only for record_bag)
            from ..bag.errors import BagError
            from ..bag.topics import RECORDED_KEYS, TEMPERATURE_KEYS, TOPICS
            from ..bag.writer import BagRecorder, FLUSH_PERIOD_S
        except ImportError as exc:
            raise ParamError("parameter 'record_bag': needs the rosbags package (%s)"
                             % exc) from None
        node, params = self.node, self.node.params
        tool = params.tool
        # bag times are seconds since a whole second of the clock, which converts to and
        # from nanoseconds exactly: the header stamps in the bag are the published ones
        epoch_s = node.get_clock().now().nanoseconds // 10**9
        self._epoch_ns = epoch_s * 10**9
        names = {t.key: node.resolve_topic_name(t.key) for t in TOPICS}
        names['diagnostics'] = '/diagnostics'  # (absolute, as the node publishes it)
        # every output, the stamped current and energy too (the layouts plot those)
        topics = list(RECORDED_KEYS)
        if params.record_diagnostics:
            topics.append('diagnostics')
        if params.faults_enabled:
            topics.append('fault_truth')    # what ~/inject_fault injected (docs/faults.md)
        if params.battery is not None:  # the node on a pack: its temperatures
            topics += [key for key, _ in TEMPERATURE_KEYS]
        metadata = {
            'source': 'crimp_twin sim node %s' % node.get_fully_qualified_name(),
            'tool': tool.name, 'connector': params.connector,
            'params_file': node.get_parameter('params_file').value or default_params_file(),
            'cutoff_pressure_bar': '%g' % (params.cutoff_pressure_pa / 1e5),
            'initial_voltage_v': '%g' % voltage,
            # what battery_voltage means in this bag (docs/node.md): a terminal voltage of
            # the pack (topic), the ideal source's (ideal); with the pack, not applied
            'battery_source': params.battery_source,
            'battery_pack': node.get_parameter('battery_pack').value,
            'real_time_factor': '%g' % params.effective_rtf(),
            'use_sim_time': str(params.sim_time()).lower(),
            'stamps': 'node clock of the model state; log time = header stamp',
        }
        writer = ThreadPoolExecutor(max_workers=1, thread_name_prefix='crimp_twin-bag')

        def open_in_writer():
            self._bag_thread_id = threading.get_ident()
            recorder = BagRecorder(path, storage=storage,
                                   atmospheric_pa=tool.fluid.atmospheric_pressure_pa,
                                   epoch_offset_s=float(epoch_s), metadata=metadata,
                                   names=names, topics=topics,
                                   flush_period_s=FLUSH_PERIOD_S,
                                   frame_id=params.frame_id, battery=tool.battery)
            recorder.open()
            return recorder
        try:
            recorder = writer.submit(open_in_writer).result()
        except BagError as exc:
            writer.shutdown()
            raise ParamError("parameter 'record_bag': %s" % exc) from None
        except BaseException:
            writer.shutdown()
            raise
        self.recorder, self._writer = recorder, writer
        node.get_logger().info('recording to %s (%s)' % (recorder.path, storage))

    def record(self, method, model_s, *args, **kwargs):
        """Write to the bag at the clock time of model time ``model_s``, if recording."""
        recorder = self.recorder
        if recorder is None:
            return
        t_s = (self.node.twin.clock.clock_ns(model_s) - self._epoch_ns) * 1e-9
        self._call(getattr(recorder, method), t_s, *args, **kwargs)

    def record_message(self, key, msg):
        """Write an rclpy message (e.g. the diagnostics just published) at the clock's now."""
        with self.node.lock:
            recorder = self.recorder
            if recorder is None or key not in recorder.keys:
                return
            t_s = (self.node.get_clock().now().nanoseconds - self._epoch_ns) * 1e-9
            self._call(recorder.write_serialized, key, t_s, serialize_message(msg))

    def flush(self):
        """Queue a flush of what the bag holds (each diagnostics period)."""
        if self.recorder is not None:
            self._call(self.recorder.flush)

    def _call(self, func, *args, **kwargs):
        """Queue ``func(*args, **kwargs)`` (a method of the recorder) in the bag thread."""
        writer = self._writer
        if writer is None:
            return
        try:
            future = writer.submit(func, *args, **kwargs)
        except RuntimeError:  # the writer has been shut down: the recording is over
            return
        future.add_done_callback(self._done)

    def _done(self, future):
        # in the bag thread (or, for a write done at once, the thread that queued it)
        exc = future.exception()
        if exc is None:
            return
        with self.node.lock:
            recorder, writer = self._detach()
        if recorder is None:
            return  # (a write queued before a failure that stopped the recording)
        self.node.get_logger().error('recording to %s failed, stopped: %s'
                                     % (recorder.path, exc))
        # after the writes queued before it, without waiting here: this may be the bag
        # thread itself, or a thread that holds the model lock
        writer.submit(recorder.abort, 'failed: %s' % exc)
        writer.shutdown(wait=False)

    def _detach(self):
        """Take the recorder and the bag thread from the node (under the model lock)."""
        recorder, writer = self.recorder, self._writer
        self.recorder = self._writer = None
        if recorder is None or recorder.closed or writer is None:
            return None, None
        return recorder, writer

    def _in_bag_thread(self, writer, func, *args):
        """Run ``func(*args)`` in the bag thread after the writes queued before it."""
        if threading.get_ident() == self._bag_thread_id:
            return func(*args)
        return writer.submit(func, *args).result()

    def stop(self, failure=None):
        """Close the bag under its name, or after ``failure`` leave it marked incomplete."""
        node = self.node
        if node.lock.held():
            raise RuntimeError('the recording stops without the model lock held: its close '
                               'waits for the bag thread, which may wait for the lock')
        with node.lock:
            recorder, writer = self._detach()
        if recorder is None:
            return
        try:
            if failure is not None:
                self._in_bag_thread(writer, recorder.abort, failure)
                return
            try:
                self._in_bag_thread(writer, recorder.close)
            except Exception as exc:  # noqa: B902
                self._in_bag_thread(writer, recorder.abort, 'failed to close: %s' % exc)
                return
        finally:
            writer.shutdown(wait=threading.get_ident() != self._bag_thread_id)
        message = 'recorded %d messages into %s' % (recorder.count, recorder.path)
        if node.context.ok():
            node.get_logger().info(message)
        else:  # after SIGINT: /rosout went with the context
            print('[%s] %s' % (node.get_fully_qualified_name(), message), file=sys.stderr)
