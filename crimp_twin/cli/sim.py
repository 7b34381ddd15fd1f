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

"""``sim``: run the crimp_twin node (``ros2 run crimp_twin sim [--ros-args ...]``)."""

import signal
import sys

from .common import EXIT_OK, EXIT_USAGE, parse_ros_cli, rcl_message
from ..config import clip
from ..model.params import ParamError
from ..warmup import preload_stepper

EXECUTORS = ('events', 'single')
DESCRIPTION = ('Run the crimper twin as the ROS node crimp_twin. Parameters come from '
               '--ros-args --params-file FILE (see config/sim.yaml) or -p NAME:=VALUE.')
EPILOG = ('example: %(prog)s --ros-args --params-file config/sim.yaml '
          '-p cutoff_pressure_bar:=30.0 -r __ns:=/tool1')


def add_arguments(parser):
    """Add the options of ``sim`` (the ROS arguments are rclpy's)."""
    parser.epilog = EPILOG
    parser.add_argument('--executor', choices=EXECUTORS, default='single',
                        help="rclpy executor: 'single' (SingleThreadedExecutor) or 'events' "
                             "(rclpy's experimental EventsExecutor where rclpy has it: less "
                             'CPU per callback, and per tick under use_sim_time, but no count '
                             'of lost input messages; on the system clock the tick has a '
                             'thread of its own) (default: %(default)s)')


def make_executor(kind):
    """Return the executor ``kind`` ('events' falls back to 'single' on an older rclpy)."""
    # rclpy only here: the offline tools run without ROS
    from rclpy.executors import SingleThreadedExecutor
    if kind == 'events':
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # Humble and Jazzy before 2025: no EventsExecutor
            return SingleThreadedExecutor()
        return EventsExecutor()
    return SingleThreadedExecutor()


# the signals SIGINT and SIGTERM received (``run`` notes them; rclpy's handler, installed
# after, shuts the context down and then calls the one noting them)
SIGNALLED = []
SPIN_WAIT_S = 0.2   # the longest wait of one spin_once: a missed wake-up ends this late


def spin(executor):
    """
    Spin until shutdown (SIGINT or SIGTERM shut the context down) or a signal is noted.

    Each ``spin_once`` runs the ready callbacks, or waits up to SPIN_WAIT_S: a signal ends
    the loop between two calls even where the executor missed the context's shutdown (once
    ``sim_managed`` sat in rcl_wait 60 s after a SIGINT, under load: test_ros2_cli, seed
    36036, with ``executor.spin()``).  The EventsExecutor's ``spin()`` of the Kilted wheels
    never returns, nor dispatches here; its signals are noted here, not by rclpy.
    """
    # rclpy only here: the offline tools run without ROS
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    if isinstance(executor, SingleThreadedExecutor):
        while rclpy.ok() and not SIGNALLED:
            executor.spin_once(timeout_sec=SPIN_WAIT_S)
        return
    stop = []
    handlers = {s: signal.signal(s, lambda signum, frame: stop.append(signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        while rclpy.ok() and not stop:
            executor.spin_once(timeout_sec=SPIN_WAIT_S)
    finally:
        for s, handler in handlers.items():
            signal.signal(s, handler)


def main(argv=None):
    """Run the node until SIGINT or SIGTERM; exit status 0, or 2 for a bad parameter."""
    return run('sim', argv, DESCRIPTION)


def run(prog, argv, description, managed=False):
    """Run ``SimNode`` (or, ``managed``, the lifecycle ``ManagedSimNode``) until a signal."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_ros_cli(prog, argv, add_arguments, description)
    if isinstance(args, int):
        return args  # --help, a usage error, or no rclpy
    preload_stepper()  # the kernels load while rclpy does
    # rclpy only here: the offline tools run without ROS
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    # SIGINT shuts the context down (rclpy's handler), which ends spin(); Python's own
    # KeyboardInterrupt would land wherever the main thread is, even in a __del__.  The
    # handlers set here only note the signal (SIGNALLED): rclpy's, installed by init,
    # calls them after its own
    del SIGNALLED[:]   # (a signal of an earlier run in this process is not this one's)
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda signum, frame: SIGNALLED.append(signum))
    try:
        rclpy.init(args=[prog] + argv)
    except Exception as exc:  # noqa: B902
        print('%s: error: %s' % (prog, rcl_message(exc)), file=sys.stderr)
        return EXIT_USAGE
    node = None
    try:
        if managed:  # the node (rclpy) once rclpy is known to import
            from ..node.managed import ManagedSimNode as SimNode
        else:
            from ..node.sim_node import SimNode
        executor = make_executor(args.executor)
        if not isinstance(executor, SingleThreadedExecutor):
            SimNode.count_lost_inputs = False  # EventsExecutor: one-argument callbacks only
        node = SimNode()
        executor.add_node(node)
        spin(executor)
    except ParamError as exc:
        print('%s: error: %s' % (prog, clip(exc, 1000)), file=sys.stderr)
        return EXIT_USAGE
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # SIGINT or SIGTERM: destroy_node closes a recording as complete
    except Exception as exc:  # noqa: B902
        if rclpy.ok():
            if node is not None:
                node.recording.stop('failed: %s' % (str(exc).splitlines() or [repr(exc)])[0])
            raise
        # else SIGINT or SIGTERM shut the context down while spin() was building its
        # wait set, and rclpy raised RCLError instead of ExternalShutdownException
    finally:
        # a Ctrl-C reaches the node twice under ros2 launch (from the terminal and from
        # launch): the second one must not interrupt closing the bag
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return EXIT_OK


if __name__ == '__main__':
    sys.exit(main())
