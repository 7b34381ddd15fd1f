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

"""``operator``: a scripted tool operator: press, wait for the cutoff, release, retract."""

import signal
import sys
import time

from .common import (EXIT_FAIL, EXIT_OK, EXIT_USAGE, parse_ros_cli, positive_float,
                     positive_int, voltage)

DESCRIPTION = ('Drive the crimp_twin node like an operator: press the trigger, wait for '
               'CUTOFF, release, hold the release trigger, repeat. Prints the time of each '
               'crimp (press to CUTOFF, on the clock of this node) and its energy (the '
               'energy topic at CUTOFF minus at the press).')


class OperatorTimeout(Exception):
    """The tool did not reach the awaited state in time."""


class Rejected(Exception):
    """The sim refused an input the operator sent (a user error: exit status 2)."""


class Terminated(Exception):
    """SIGTERM: end like SIGINT, releasing the triggers first."""


DIAGNOSTICS_SUFFIX = ': real-time model'  # the sim's status name: '<node fqn>: real-time model'
# tool_state while the sim loads its model, and of a configured sim_managed not active
NOT_READY = ('LOADING', 'INACTIVE')
# Seconds between two progress lines while the sim loads.
PROGRESS_PERIOD_S = 10.0


def add_arguments(parser):
    parser.add_argument('--crimps', type=positive_int, default=1,
                        help='number of crimps (default: %(default)s)')
    parser.add_argument('--timeout', type=positive_float, default=60.0, metavar='S',
                        help='longest wait for the sim to appear, for news of it while it '
                             'loads (LOADING), and for each cutoff, in seconds (default: '
                             '%(default)s)')
    parser.add_argument('--retract-s', type=positive_float, default=2.0, metavar='S',
                        help='how long to hold the release trigger after each crimp '
                             '(default: %(default)s)')
    parser.add_argument('--voltage', type=voltage, default=None, metavar='V',
                        help='publish this battery voltage before each crimp (the sim '
                             'refuses one above its pack maximum: exit status 2)')


def make_operator_node(context=None):
    """Return the operator node: command publishers and state/energy subscriptions."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from std_msgs.msg import Bool, Float64, String

    from ..node.sim_node import COMMAND_QOS, DIAGNOSTICS_QOS, STATE_QOS

    class OperatorNode(Node):
        """Publishes the operator's inputs; remembers the latest state and energy."""

        def __init__(self):
            super().__init__('crimp_operator', context=context)
            self.trigger = self.create_publisher(Bool, 'trigger', COMMAND_QOS)
            self.retract = self.create_publisher(Bool, 'retract', COMMAND_QOS)
            self.voltage = self.create_publisher(Float64, 'battery_voltage', COMMAND_QOS)
            self.state = None
            self.state_ns = 0
            self.energy = None
            self.energy_count = 0
            self.diag = None  # the sim's latest diagnostics values, {key: text}
            self.diag_count = 0
            ns = self.get_namespace().rstrip('/')
            self._diag_prefix = ns + '/'
            self.create_subscription(String, 'tool_state', self._on_state, STATE_QOS)
            self.create_subscription(Float64, 'energy', self._on_energy, qos_profile_sensor_data)
            self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                     DIAGNOSTICS_QOS)

        def now_ns(self):
            return self.get_clock().now().nanoseconds

        def _on_state(self, msg):
            self.state = msg.data
            self.state_ns = self.now_ns()

        def _on_energy(self, msg):
            self.energy = msg.data
            self.energy_count += 1

        def _on_diagnostics(self, msg):
            for status in msg.status:
                name = status.name
                # the twin in this namespace (not one in a namespace below it)
                if (name.endswith(DIAGNOSTICS_SUFFIX) and name.startswith(self._diag_prefix)
                        and '/' not in name[len(self._diag_prefix):]):
                    self.diag = {kv.key: kv.value for kv in status.values}
                    self.diag_count += 1

        def release(self):
            """Release both triggers (best effort: before leaving, whatever the reason)."""
            self.press(self.trigger, False)
            self.press(self.retract, False)

        def press(self, publisher, value):
            publisher.publish(Bool(data=bool(value)))

    return OperatorNode()


class Script:
    """The operator's script on one node, spun in the calling thread."""

    def __init__(self, node, executor, *, timeout_s, retract_s, voltage_v=None, out=None):
        self.node = node
        self.executor = executor
        self.timeout_s = timeout_s
        self.retract_s = retract_s
        self.voltage_v = voltage_v
        self.out = out or sys.stdout

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.01, max(end - time.monotonic(), 0.0)))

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
        Wait for the sim: its tool_state, and our publishers matched to its subscriptions.

        The timeout counts first to the sim's first tool_state, then, while it says
        LOADING or INACTIVE, from its latest sign of life (state or loading diagnostics),
        with a progress line on stderr now and then: a first start that compiles is slow,
        not dead.
        """
        node = self.node
        pubs = [node.trigger, node.retract] + ([node.voltage] if self.voltage_v is not None
                                               else [])
        self.wait('the sim (its tool_state)', lambda: node.state is not None)
        self.wait_ready('the sim (tool_state and input subscriptions)',
                        lambda: node.state not in NOT_READY and node.energy is not None
                        and all(p.get_subscription_count() > 0 for p in pubs))
        if node.state == 'FAULT':
            raise OperatorTimeout('the sim is in FAULT; call its ~/reset service')
        node.press(node.trigger, False)
        node.press(node.retract, False)
        self.wait('IDLE', lambda: node.state == 'IDLE')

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
                      % (node.state, ', ' + loading if loading and node.state == 'LOADING'
                         else '', now - start), file=sys.stderr, flush=True)
                next_line = now + PROGRESS_PERIOD_S
            if now > deadline:
                raise OperatorTimeout('timed out after %g s without news waiting for %s '
                                      '(tool_state %s)' % (self.timeout_s, what, node.state))
            self.executor.spin_once(timeout_sec=0.01)

    def set_voltage(self):
        """
        Publish ``--voltage`` and wait for the sim to report it in force.

        Rejected on a rejection the sim counts (e.g. above its pack maximum): the sim's
        tool file, not this process, holds the limit.
        """
        node = self.node
        self.wait('a diagnostics report of the sim', lambda: node.diag is not None)
        rejected = int(node.diag.get('rejected_inputs', '0'))
        node.voltage.publish(convert_float(self.voltage_v))

        def settled():
            diag = node.diag
            if int(diag.get('rejected_inputs', '0')) > rejected:
                raise Rejected('the sim rejected --voltage %g: %s'
                               % (self.voltage_v, diag.get('last_rejection', '')))
            # (diagnostics print 6 significant digits)
            return abs(float(diag.get('voltage_v', 'nan')) - self.voltage_v) <= (
                1e-5 * max(abs(self.voltage_v), 1.0))

        self.wait('the sim to report %g V in force' % self.voltage_v, settled)

    def crimp(self):
        """
        Run one crimp; return (time_s, energy_j).

        The energy is the sim's own figure for the crimp (diagnostics
        ``last_crimp_energy_j``: energy at the end of the cutoff tick minus at the press)
        when its report arrives before the crimp's end, else the ``energy`` stream's rise:
        the largest reading by the end of the crimp (energy never falls, and best-effort
        readings can arrive after the reliable CUTOFF state) minus the one before the
        press.
        """
        node = self.node
        if self.voltage_v is not None:
            self.set_voltage()
        count = node.energy_count
        self.wait('an energy reading', lambda: node.energy_count > count)
        e_press = node.energy
        crimps_before = self._diag_crimps()
        t_press = node.now_ns()
        node.press(node.trigger, True)
        self.wait('CUTOFF', lambda: node.state in ('CUTOFF', 'FAULT'))
        if node.state == 'FAULT':
            raise OperatorTimeout('the sim went to FAULT during the crimp')
        t_cut = node.state_ns
        count = node.energy_count
        self.wait('an energy reading after CUTOFF', lambda: node.energy_count > count)
        e_cut = node.energy
        node.press(node.trigger, False)
        e_cut = self._wait_max_energy(e_cut, 'IDLE after releasing the trigger',
                                      lambda: node.state == 'IDLE')
        node.press(node.retract, True)
        e_cut = self._wait_max_energy(e_cut, 'RETRACTING', lambda: node.state == 'RETRACTING')
        self.spin_for(self.retract_s)
        node.press(node.retract, False)
        self.wait('IDLE after the retract', lambda: node.state == 'IDLE')
        energy = e_cut - e_press
        if crimps_before is not None and self._diag_crimps() == crimps_before + 1:
            energy = float(node.diag['last_crimp_energy_j'])
        return (t_cut - t_press) * 1e-9, energy

    def _diag_crimps(self):
        diag = self.node.diag
        return int(diag['crimps']) if diag and 'crimps' in diag else None

    def _wait_max_energy(self, e_max, what, predicate):
        node = self.node
        seen = [e_max]

        def done():
            if node.energy is not None:
                seen.append(node.energy)
            return predicate()

        self.wait(what, done)
        return max(seen)

    def run(self, crimps):
        """Connect and run ``crimps`` crimps, printing each; return [(time_s, energy_j)]."""
        self.connect()
        results = []
        for i in range(crimps):
            t, e = self.crimp()
            results.append((t, e))
            print('crimp %d: %.3f s, %.1f J' % (i + 1, t, e), file=self.out, flush=True)
        return results


def convert_float(value):
    from std_msgs.msg import Float64
    return Float64(data=float(value))


def main(argv=None):
    """Run the script; exit status 0, 1 on a timeout or fault, 2 on bad arguments."""
    argv = sys.argv[1:] if argv is None else list(argv)
    prog = 'operator'
    args = parse_ros_cli(prog, argv, add_arguments, DESCRIPTION)
    if isinstance(args, int):
        return args  # --help, a usage error, or no rclpy
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from rclpy.signals import SignalHandlerOptions
    # own signal handling: the context must outlive SIGINT / SIGTERM to release the triggers
    rclpy.init(args=[prog] + argv, signal_handler_options=SignalHandlerOptions.NO)
    previous = signal.signal(signal.SIGTERM, _terminate)
    node = None
    executor = None
    try:
        node = make_operator_node()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        script = Script(node, executor, timeout_s=args.timeout, retract_s=args.retract_s,
                        voltage_v=args.voltage)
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


def release(node, executor, linger_s=0.2):
    """Release both triggers, and spin a moment so the reliable messages go out."""
    try:
        node.release()
        end = time.monotonic() + linger_s
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.02)
    except (KeyboardInterrupt, Terminated):
        pass  # a second signal: leave now


if __name__ == '__main__':
    sys.exit(main())
