# Copyright 2026 crimp_twin contributors  # noqa: A005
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

"""``operator``: a scripted cell: one ``~/crimp`` action goal per crimp, as a robot would."""

import signal
import sys
import time

from .common import (EXIT_FAIL, EXIT_OK, EXIT_USAGE, parse_ros_cli, positive_float,
                     positive_int, voltage)
from ..streams import NODE_NAME, ToolState

DESCRIPTION = ('Drive the crimp_twin node as a robot cell does: send its ~/crimp action '
               'a goal per crimp (press, cutoff, release, retract to home) and print each '
               "crimp's time (press to cutoff, model time) and energy, from the result.")
SIM_NODE = NODE_NAME  # the sim's node name: its action is <namespace>/crimp_twin/crimp


class OperatorTimeout(Exception):
    """The tool did not reach the awaited state in time, or the crimp failed."""


class Rejected(Exception):
    """The sim refused what the operator asked (a user error: exit status 2)."""


class Terminated(Exception):
    """SIGTERM: end like SIGINT, cancelling the goal first."""


DIAGNOSTICS_SUFFIX = ': real-time model'  # the sim's status name: '<node fqn>: real-time model'
# tool_state while the sim loads its model, and of a configured sim_managed not active
NOT_READY = (ToolState.LOADING, ToolState.INACTIVE)
# Seconds between two progress lines while the sim loads.
PROGRESS_PERIOD_S = 10.0


def add_arguments(parser):
    parser.add_argument('--crimps', type=positive_int, default=1,
                        help='number of crimps (default: %(default)s)')
    parser.add_argument('--timeout', type=positive_float, default=60.0, metavar='S',
                        help='longest wait for the sim to appear, for news of it while it '
                             'loads (LOADING), and for each crimp, in seconds (default: '
                             '%(default)s)')
    parser.add_argument('--voltage', type=voltage, default=None, metavar='V',
                        help="the goals' battery voltage (the sim refuses one above its "
                             'pack maximum: exit status 2)')


def make_operator_node(context=None, namespace=None):
    """Return the operator node: the Crimp action client, state and diagnostics readers."""
    # rclpy only here: the offline tools run without ROS
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.action import ActionClient
    from rclpy.node import Node
    from std_msgs.msg import String

    from ..node.action import load_interfaces
    from ..node.sim_node import DIAGNOSTICS_QOS, STATE_QOS

    types = load_interfaces()
    if types is None:
        raise OperatorTimeout('crimp_twin_interfaces is not installed (build the workspace '
                              'and source install/setup.bash): no Crimp action type')

    class OperatorNode(Node):
        """The action client; remembers the sim's latest state and diagnostics."""

        Crimp = types[0]

        def __init__(self):
            super().__init__('crimp_operator', context=context, namespace=namespace)
            self.client = ActionClient(self, self.Crimp, '%s/crimp' % SIM_NODE)
            self.goal = None  # the handle of the goal running, if any
            self.state = None
            self.diag = None  # the sim's latest diagnostics values, {key: text}
            self.diag_count = 0
            ns = self.get_namespace().rstrip('/')
            self._diag_prefix = ns + '/'
            self.create_subscription(String, 'tool_state', self._on_state, STATE_QOS)
            self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                     DIAGNOSTICS_QOS)

        def _on_state(self, msg):
            self.state = msg.data

        def _on_diagnostics(self, msg):
            for status in msg.status:
                name = status.name
                # the twin in this namespace (not one in a namespace below it)
                if (name.endswith(DIAGNOSTICS_SUFFIX) and name.startswith(self._diag_prefix)
                        and '/' not in name[len(self._diag_prefix):]):
                    self.diag = {kv.key: kv.value for kv in status.values}
                    self.diag_count += 1

        def release(self):
            """Cancel the goal running, if any: the sim releases the trigger and retracts."""
            goal, self.goal = self.goal, None
            if goal is not None:
                return goal.cancel_goal_async()
            return None

    return OperatorNode()


class Script:
    """The operator's script on one node, spun in the calling thread."""

    def __init__(self, node, executor, *, timeout_s, voltage_v=None, out=None):
        self.node = node
        self.executor = executor
        self.timeout_s = timeout_s
        self.voltage_v = voltage_v
        self.out = out or sys.stdout

    def wait(self, what, predicate, timeout_s=None):
        """Spin until ``predicate()`` holds; OperatorTimeout after the timeout."""
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        end = time.monotonic() + timeout_s
        while not predicate():
            if time.monotonic() > end:
                raise OperatorTimeout('timed out after %g s waiting for %s (tool_state %s)'
                                      % (timeout_s, what, self.node.state))
            self.executor.spin_once(timeout_sec=0.01)

    def connect(self):
        """
        Wait for the sim: its tool_state, a diagnostics report and its action server.

        The timeout counts first to the sim's first tool_state, then, while it says
        LOADING or INACTIVE, from its latest sign of life (state or loading diagnostics),
        with a progress line on stderr now and then: a first start that compiles is slow,
        not dead.
        """
        node = self.node
        self.wait('the sim (its tool_state)', lambda: node.state is not None)
        self.wait_ready('the sim (tool_state, diagnostics and the %s/crimp action)'
                        % SIM_NODE, lambda: node.state not in NOT_READY
                        and node.diag is not None and node.client.server_is_ready())
        if node.state == ToolState.FAULT:
            raise OperatorTimeout('the sim is in FAULT; call its ~/reset service')

    def wait_ready(self, what, predicate):
        """``wait``, with the deadline moved on by each sign of life of a loading sim."""
        node = self.node
        start = time.monotonic()
        seen = (node.state, node.diag_count)
        deadline = start + self.timeout_s
        next_line = start
        while not predicate():
            now = time.monotonic()
            if (node.state, node.diag_count) != seen:
                seen = (node.state, node.diag_count)
                deadline = now + self.timeout_s
            if node.state in NOT_READY and now >= next_line:
                loading = (node.diag or {}).get('loading', '')
                print('operator: waiting for the sim: %s%s (%.0f s)'
                      % (node.state, ', ' + loading if loading and node.state == ToolState.LOADING
                         else '', now - start), file=sys.stderr, flush=True)
                next_line = now + PROGRESS_PERIOD_S
            if now > deadline:
                raise OperatorTimeout('timed out after %g s without news waiting for %s '
                                      '(tool_state %s)' % (self.timeout_s, what, node.state))
            self.executor.spin_once(timeout_sec=0.01)

    def crimp(self):
        """
        Run one crimp, a goal to the cutoff and back to home; return its time and energy.

        Both figures are the sim's, from the result: the time from the press to the cutoff
        in model time, and the electrical energy over it.  A rejected goal raises Rejected
        for a voltage the sim refuses (the reason from its diagnostics), else
        OperatorTimeout, as does a goal that ends without the cutoff.
        """
        node = self.node
        rejected = int(node.diag.get('rejected_inputs', '0'))
        goal = node.Crimp.Goal(voltage_v=float(self.voltage_v or 0.0))
        future = node.client.send_goal_async(goal)
        self.wait('the goal response', future.done)
        handle = future.result()
        if not handle.accepted:
            self.wait('the reason in the diagnostics',
                      lambda: int(node.diag.get('rejected_inputs', '0')) > rejected)
            reason = node.diag.get('last_rejection', '')
            if 'voltage_v' in reason:
                raise Rejected('the sim rejected --voltage %g: %s' % (self.voltage_v, reason))
            raise OperatorTimeout('the sim rejected the goal: %s' % reason)
        node.goal = handle
        future = handle.get_result_async()
        self.wait('the crimp', future.done)
        node.goal = None
        result = future.result().result
        if not result.success:
            raise OperatorTimeout('the crimp ended at %s, not at the cutoff: %s'
                                  % (result.outcome, result.reason))
        return result.crimp_time_s, result.energy_j

    def run(self, crimps):
        """Connect and run ``crimps`` crimps, printing each; return [(time_s, energy_j)]."""
        self.connect()
        results = []
        for i in range(crimps):
            t, e = self.crimp()
            results.append((t, e))
            print('crimp %d: %.3f s, %.1f J' % (i + 1, t, e), file=self.out, flush=True)
        return results


def main(argv=None):
    """Run the script; exit status 0, 1 on a timeout or fault, 2 on bad arguments."""
    argv = sys.argv[1:] if argv is None else list(argv)
    prog = 'operator'
    args = parse_ros_cli(prog, argv, add_arguments, DESCRIPTION)
    if isinstance(args, int):
        return args  # --help, a usage error, or no rclpy
    # rclpy only here: the offline tools run without ROS
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from rclpy.signals import SignalHandlerOptions
    # own signal handling: the context must outlive SIGINT / SIGTERM to cancel the goal
    rclpy.init(args=[prog] + argv, signal_handler_options=SignalHandlerOptions.NO)
    previous = signal.signal(signal.SIGTERM, _terminate)
    node = None
    executor = None
    try:
        node = make_operator_node()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        script = Script(node, executor, timeout_s=args.timeout, voltage_v=args.voltage)
        results = script.run(args.crimps)
        if len(results) > 1:
            print('mean: %.3f s, %.1f J over %d crimps'
                  % (sum(r[0] for r in results) / len(results),
                     sum(r[1] for r in results) / len(results), len(results)))
        return EXIT_OK
    except Rejected as exc:
        print('%s: error: %s' % (prog, exc), file=sys.stderr)
        return EXIT_USAGE
    except OperatorTimeout as exc:
        print('%s: error: %s' % (prog, exc), file=sys.stderr)
        return EXIT_FAIL
    except (KeyboardInterrupt, Terminated, ExternalShutdownException):
        print('%s: interrupted' % prog, file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
        if node is not None:
            if executor is not None and rclpy.ok():
                release(node, executor)
            node.destroy_node()
        rclpy.try_shutdown()


def _terminate(signum, frame):
    raise Terminated()


def release(node, executor, linger_s=2.0):
    """Cancel the goal running (best effort), and spin until the sim accepts the cancel."""
    try:
        future = node.release()
        end = time.monotonic() + linger_s
        while future is not None and not future.done() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.02)
    except (KeyboardInterrupt, Terminated):
        pass  # a second signal: leave now


if __name__ == '__main__':
    sys.exit(main())
