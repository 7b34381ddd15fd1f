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

A mixin of ``SimNode``; a failure to write stops the recording, never the node.

The bag is opened, written and closed in one thread of its own, whatever thread asks:
the tick thread (node/ticker.py) writes the outputs, the executor's callbacks the inputs,
states and diagnostics, and an sqlite3 connection may only be used in the thread that made
it.  The writes are queued in order (a write never waits for the disk in the tick); a
close waits for the queue.  A failed write is logged once and stops the recording.
"""

from concurrent.futures import ThreadPoolExecutor
import sys
import threading

from ..config import default_params_file
from ..model.params import ParamError


class RecordingMixin:
    """Record the node's inputs, outputs and states to a bag (``crimp_twin.bag``)."""

    def _open_bag(self, path, storage, voltage):
        try:
            from ..bag.errors import BagError
            from ..bag.topics import RECORDED_KEYS, TEMPERATURE_KEYS, TOPICS
            from ..bag.writer import BagRecorder, FLUSH_PERIOD_S
        except ImportError as exc:
            raise ParamError("parameter 'record_bag': needs the rosbags package (%s)"
                             % exc) from None
        tool = self.tool
        # bag times are seconds since a whole second of the clock, which converts to and
        # from nanoseconds exactly: the header stamps in the bag are the published ones
        epoch_s = self.get_clock().now().nanoseconds // 10**9
        self._bag_epoch_ns = epoch_s * 10**9
        names = {t.key: self.resolve_topic_name(t.key) for t in TOPICS}
        names['diagnostics'] = '/diagnostics'  # (absolute, as the node publishes it)
        # every output, the stamped current and energy too (the layouts plot those)
        topics = list(RECORDED_KEYS)
        if getattr(self, 'record_diagnostics', False):
            topics.append('diagnostics')
        if getattr(self, 'faults_enabled', False):
            topics.append('fault_truth')    # what ~/inject_fault injected (docs/faults.md)
        if getattr(self, 'heat', None) is not None:  # the node on a pack (battery.py)
            topics += [key for key, _ in TEMPERATURE_KEYS]
        metadata = {
            'source': 'crimp_twin sim node %s' % self.get_fully_qualified_name(),
            'tool': tool.name, 'connector': self.connector,
            'params_file': self.get_parameter('params_file').value or default_params_file(),
            'cutoff_pressure_bar': '%g' % (self.cutoff_pressure_pa / 1e5),
            'initial_voltage_v': '%g' % voltage,
            'real_time_factor': '%g' % self._effective_rtf(),
            'use_sim_time': str(self._sim_time()).lower(),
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
                                   frame_id=self.frame_id, battery=tool.battery)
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
        self._bag_writer = writer
        self.get_logger().info('recording to %s (%s)' % (recorder.path, storage))
        return recorder

    def _record(self, method, model_s, *args, **kwargs):
        """Write to the bag at the clock time of model time ``model_s``, if recording."""
        recorder = self.recorder  # (once: a failed write in the bag thread clears it)
        if recorder is None:
            return
        t_s = (self.model_clock.clock_ns(model_s) - self._bag_epoch_ns) * 1e-9
        self._record_call(getattr(recorder, method), t_s, *args, **kwargs)

    def _record_message(self, key, msg):
        """Write an rclpy message (e.g. the diagnostics just published) at the clock's now."""
        recorder = self.recorder
        if recorder is None or key not in recorder.keys:
            return
        from rclpy.serialization import serialize_message
        t_s = (self.get_clock().now().nanoseconds - self._bag_epoch_ns) * 1e-9
        self._record_call(recorder.write_serialized, key, t_s, serialize_message(msg))

    def _record_call(self, func, *args, **kwargs):
        """Queue ``func(*args, **kwargs)`` (a method of the recorder) in the bag thread."""
        writer = getattr(self, '_bag_writer', None)
        if writer is None:
            return
        try:
            future = writer.submit(func, *args, **kwargs)
        except RuntimeError:  # the writer has been shut down: the recording is over
            return
        future.add_done_callback(self._record_done)

    def _record_done(self, future):
        exc = future.exception()
        recorder = self.recorder
        if exc is None or recorder is None:
            return  # (a write queued before a failure that stopped the recording)
        self.get_logger().error('recording to %s failed, stopped: %s' % (recorder.path, exc))
        self.stop_recording('failed: %s' % exc)

    def _in_bag_thread(self, writer, func, *args):
        """Run ``func(*args)`` in the bag thread after the writes queued before it."""
        if threading.get_ident() == getattr(self, '_bag_thread_id', None):
            return func(*args)
        return writer.submit(func, *args).result()

    def stop_recording(self, failure=None):
        """Close the bag under its name, or after ``failure`` leave it marked incomplete."""
        recorder, self.recorder = getattr(self, 'recorder', None), None
        writer, self._bag_writer = getattr(self, '_bag_writer', None), None
        if recorder is None or recorder.closed or writer is None:
            return
        in_writer = threading.get_ident() == getattr(self, '_bag_thread_id', None)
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
            writer.shutdown(wait=not in_writer)
        message = 'recorded %d messages into %s' % (recorder.count, recorder.path)
        if self.context.ok():
            self.get_logger().info(message)
        else:  # after SIGINT: /rosout went with the context
            print('[%s] %s' % (self.get_fully_qualified_name(), message), file=sys.stderr)
