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
Benchmark of the node in real time: late ticks and model-vs-clock lag during a crimp.

Starts ``python -m crimp_twin sim`` (default settings unless told: 100 Hz, real-time
factor 1, 750 MCM, 18 V, the file's 690 bar cutoff; ``battery_source`` ideal, the
reading bench/results.json was measured in, where the node's own default is the pack:
``--battery-source pack``) as its own process, presses the
trigger from this process over DDS, and reads the node's own counters from
/diagnostics: ticks and late ticks during the crimp, the largest per-window lag, and the
mean lag.  ``--load`` adds busy-loop processes (one per core but one, by default), so
the node competes for the CPU.  The crimp time and energy the node latched are compared
with the offline crimp of the same inputs and source (``twin.core.reference_crimp``).
Prints JSON (and writes it with
``--out``).

The per-crimp window runs from the diagnostics report before the press to the one
after the cutoff, so it includes up to a second of idle ticks at either end.  Over the
same window the bench reads the sim process's CPU time from /proc (user + system, all
its threads: the share of one core it used), the timer periods that never ran
(``missed_periods``) and the ticks per second it achieved.
"""

import argparse
import json
import os
import platform
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from crimp_twin.config import DEFAULT_CONNECTOR  # noqa: E402
from crimp_twin.rosenv import pin_to_localhost  # noqa: E402
from crimp_twin.streams import ToolState  # noqa: E402


MATRIX = [(rate, executor, load) for rate in (100.0, 1000.0) for executor in ('single', 'events')
          for load in (0, 1)]
MATRIX_KEYS = ('cpu_per_tick_us', 'cpu_percent_of_a_core', 'ticks_per_s',
               'late_tick_percent_max', 'missed_periods', 'lag_max_ms', 'energy_error_percent',
               'crimp_time_error_percent')


def run_matrix(out=None, root=ROOT, only=None):
    """
    Run this bench at 100 Hz and 1 kHz, both executors, with and without a busy process.

    Each case in a fresh subprocess (the sim of the checkout ``root``); returns {case:
    figures} with the keys of MATRIX_KEYS and the 1-minute load average of the machine
    before the case (the other processes' share of its cores).  ``only``: these cases.
    """
    res = {}
    for rate, executor, load in MATRIX:
        case = '%d_hz_%s_load%d' % (rate, executor, load)
        if only and case not in only:
            continue
        load_before = os.getloadavg()[0]
        proc = subprocess.run([sys.executable, os.path.abspath(__file__), '--rate', repr(rate),
                               '--executor', executor, '--load', str(load), '--root', root],
                              capture_output=True, text=True, timeout=600)
        if proc.returncode != 0:
            res[case] = {'error': proc.stderr.strip().splitlines()[-1:]}
        else:
            report = json.loads(proc.stdout)
            res[case] = {k: report[k] for k in MATRIX_KEYS}
        res[case]['load_average_before'] = load_before
        print('%-24s %s' % (case, json.dumps(res[case])), file=sys.stderr, flush=True)
    if out:
        write_json(out, res)
    return res


def write_json(path, data):
    """Write ``data`` as JSON to ``path`` atomically (a temporary file renamed over it)."""
    tmp = '%s.tmp%d' % (path, os.getpid())
    with open(tmp, 'w', encoding='utf-8') as fh:
        json.dump(data, fh, indent=2)
        fh.write('\n')
    os.replace(tmp, path)


def store_results(key, matrix, basis, path=os.path.join(ROOT, 'bench', 'results.json'),
                  merge=False):
    """Put a matrix under results.json's node_tick[key] (with ``merge``, its cases only)."""
    with open(path, encoding='utf-8') as fh:
        results = json.load(fh)
    node_tick = results.setdefault('node_tick', {})
    entry = node_tick.get(key, {}) if merge else {}
    entry.update(matrix)
    if basis or not merge:
        entry['basis'] = basis
    node_tick[key] = entry
    write_json(path, results)


def store_report(key, report, basis, path=os.path.join(ROOT, 'bench', 'results.json')):
    """Put a single run's report under results.json's node_bench[key], with ``basis``."""
    with open(path, encoding='utf-8') as fh:
        results = json.load(fh)
    entry = dict(report)
    entry['basis'] = basis
    entry['date'] = time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())
    results.setdefault('node_bench', {})[key] = entry
    write_json(path, results)


def executor_floor(rate=1000.0, ticks=3000):
    """
    CPU per wake-up of rclpy's SingleThreadedExecutor with an empty timer callback [us].

    A bare node (its parameter services on, as the sim's) spun at ``rate``: what the
    default executor costs a node per tick before the tick does anything.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    rclpy.init()
    node = Node('crimp_bench_executor_floor')
    seen = {'n': 0}

    def tick():
        seen['n'] += 1
        if seen['n'] == 100:
            seen['t0'] = (time.thread_time(), time.monotonic())
        elif seen['n'] == 100 + ticks:
            seen['t1'] = (time.thread_time(), time.monotonic())
            raise SystemExit
    node.create_timer(1.0 / rate, tick)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except SystemExit:
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    cpu = seen['t1'][0] - seen['t0'][0]
    wall = seen['t1'][1] - seen['t0'][1]
    return {'rate_hz': rate, 'ticks': ticks, 'cpu_per_tick_us': 1e6 * cpu / ticks,
            'ticks_per_s': ticks / wall, 'cpu_percent_of_a_core': 100.0 * cpu / wall}


def tick_sections(rate=1000.0, ticks=2000):
    """
    CPU of one tick of the thread path and of its parts, in-process, during a crimp [us].

    A SimNode at ``rate`` whose tick thread is stopped; this loop calls its tick (under
    the model lock, as the thread does) after sleeping 0.8 of a period, with the trigger
    held, and times the tick and, through timing wrappers, the model's stepping
    (``Stepper.step_until``), its outputs (``Stepper.outputs``), the CDR fill and the
    publishes.  ``rest`` is the node's own logic (clock, pacing, statistics, state).
    """
    import rclpy
    from rclpy.parameter import Parameter
    from crimp_twin.twin import realtime
    from crimp_twin.node.sim_node import SimNode
    load_before = os.getloadavg()[0]
    rclpy.init()
    node = SimNode(node_name='crimp_bench_tick_sections', parameter_overrides=[
        Parameter('battery_source', value='ideal'),   # (the recorded figures' reading)
        Parameter('publish_rate_hz', value=float(rate)),
        Parameter('max_lag_s', value=max(0.1, 2.0 / rate))])
    keys = ('step', 'outputs', 'fill', 'publish')
    spent, calls = dict.fromkeys(keys, 0), dict.fromkeys(keys, 0)
    clock = time.thread_time_ns

    def timed(key, func):
        def call(*args, **kwargs):
            calls[key] += 1
            t0 = clock()
            try:
                return func(*args, **kwargs)
            finally:
                spent[key] += clock() - t0
        return call
    # the wrappers' own cost, taken out below: a wrapped call beyond the call itself, and
    # the clock read that a timed section holds
    noop, n = (lambda: None), 20000
    probe = timed('step', noop)
    t0 = clock()
    for _ in range(n):
        noop()
    t1 = clock()
    for _ in range(n):
        probe()
    t2 = clock()
    for _ in range(n):
        clock()
    wrapper_ns = max((t2 - t1 - (t1 - t0)) / n, 0.0)
    read_ns = (clock() - t2) / n
    try:
        node.ticking.stop()
        node.ticking.thread = True  # (the thread path's clock: the system clock)
        stepper = node.stepper
        stepper.step_until = timed('step', stepper.step_until)
        stepper.outputs = timed('outputs', stepper.outputs)
        node.streams.serialized.fill = timed('fill', node.streams.serialized.fill)
        node.streams.stream_publish = [timed('publish', p) for p in node.streams.stream_publish]
        with node.lock:
            node.twin.put(realtime.TRIGGER, True)
        total, period = 0, 1.0 / rate
        for k in range(ticks + 200):
            if k == 200:  # (the first ticks warm the caches up)
                for key in keys:
                    spent[key] = calls[key] = 0
                total = 0
            time.sleep(0.8 * period)
            t0 = clock()
            with node.lock:
                node.ticking.on_thread_tick(0.0)
            total += clock() - t0
    finally:
        node.ticking.thread = None
        node.destroy_node()
        rclpy.try_shutdown()
    res = {key: (spent[key] - calls[key] * read_ns) / ticks / 1e3 for key in keys}
    res['tick'] = (total - sum(calls.values()) * wrapper_ns) / ticks / 1e3
    res['rest'] = res['tick'] - sum(res[key] for key in keys)
    res.update(rate_hz=rate, ticks=ticks, publishes_per_tick=len(node.streams.stream_publish),
               timing_wrapper_us=wrapper_ns / 1e3, load_average_before=load_before)
    return res


def parse_args(argv):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--executor-floor', action='store_true',
                        help='measure only the default executor with an empty 1 kHz timer')
    parser.add_argument('--tick-sections', action='store_true',
                        help='measure only the CPU of a tick and its parts in-process at '
                        '100 Hz and 1 kHz (with --results-key: node_tick.KEY)')
    parser.add_argument('--matrix', action='store_true',
                        help='run 100 Hz and 1 kHz, both executors, with and without one busy '
                        'process (one subprocess each) and print their figures as JSON')
    parser.add_argument('--crimps', type=int, default=1)
    parser.add_argument('--load', type=int, nargs='?', const=-1, default=0, metavar='N',
                        help='busy-loop processes alongside (no N: cores - 1)')
    parser.add_argument('--real-time-factor', type=float, default=1.0)
    parser.add_argument('--rate', type=float, default=100.0, help='publish_rate_hz')
    parser.add_argument('--cutoff-bar', type=float, default=None)
    parser.add_argument('--voltage', type=float, default=18.0)
    parser.add_argument('--battery-source', choices=('ideal', 'pack', 'topic'),
                        default='ideal', help="the sim's battery_source (battery_pack its "
                        "default, cp2.0); default: ideal, the recorded figures' reading")
    parser.add_argument('--connector', default=DEFAULT_CONNECTOR)
    parser.add_argument('--retract-s', type=float, default=2.5)
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID, else a free one)')
    parser.add_argument('--executor', choices=('events', 'single'), default=None,
                        help="the sim's rclpy executor (sim --executor; default: the sim's)")
    parser.add_argument('--out', default=None, help='also write the JSON here')
    parser.add_argument('--root', default=ROOT,
                        help='the checkout whose sim runs (default: this one; another one '
                        'gives a before and after on one machine)')
    parser.add_argument('--results-key', default=None, metavar='KEY',
                        help='store the figures in bench/results.json, with --basis: under '
                        'node_tick.KEY with --matrix or --tick-sections, else the whole '
                        'report under node_bench.KEY (docs/node.md is written from it by '
                        'scripts/make_docs.py)')
    parser.add_argument('--only', default=None, metavar='CASE,...',
                        help='with --matrix: only these cases (e.g. 1000_hz_events_load0); '
                        'with --results-key they replace those cases of the key')
    parser.add_argument('--basis', default='',
                        help='with --results-key: what was measured, and the load')
    return parser.parse_args(argv)


def ros_env(args):
    """Pin this process and its children to localhost and a domain of their own."""
    env = pin_to_localhost(args.domain_id)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (args.root, env.get('PYTHONPATH')) if p)
    return env


def values_of(msg):
    return {kv.key: kv.value for kv in msg.status[0].values}


def cpu_seconds(pid):
    """User + system CPU time of process ``pid`` and its threads [s] (Linux /proc)."""
    with open('/proc/%d/stat' % pid, encoding='ascii') as fh:
        fields = fh.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    env = ros_env(args)
    if args.executor_floor:
        print(json.dumps(executor_floor(), indent=2))
        return 0
    if args.tick_sections:
        res = {'%d_hz' % rate: tick_sections(rate, ticks) for rate, ticks in ((100.0, 300),
                                                                              (1000.0, 2000))}
        print(json.dumps(res, indent=2))
        if args.results_key:
            store_results(args.results_key, res, args.basis)
        return 0
    if args.matrix:
        os.environ.update(env)  # the cases inherit localhost discovery and the domain
        only = set(args.only.split(',')) if args.only else None
        matrix = run_matrix(args.out, args.root, only)
        print(json.dumps(matrix, indent=2))
        if args.results_key:
            store_results(args.results_key, matrix, args.basis, merge=bool(only))
        return 0
    sys.path.insert(0, ROOT)

    import rclpy  # after ros_env: never without localhost discovery and a domain
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from std_msgs.msg import Bool, Float64, String

    from crimp_twin.config import DEFAULT_PACK, load_pack, load_tool
    from crimp_twin.node.sim_node import COMMAND_QOS, STATE_QOS
    from crimp_twin.twin.core import reference_crimp

    tool = load_tool()
    cutoff_bar = (tool.electronics.cutoff_pressure_pa / 1e5 if args.cutoff_bar is None
                  else args.cutoff_bar)
    ros_args = ['--ros-args', '-p', 'publish_rate_hz:=%r' % args.rate,
                '-p', 'real_time_factor:=%r' % args.real_time_factor,
                '-p', 'initial_voltage_v:=%r' % args.voltage,
                '-p', 'cutoff_pressure_bar:=%r' % cutoff_bar,
                '-p', 'connector:=%s' % args.connector,
                '-p', 'battery_source:=%s' % args.battery_source,
                '-p', 'max_lag_s:=%r' % max(0.1, 2.0 * args.real_time_factor / args.rate)]
    n_load = (os.cpu_count() or 2) - 1 if args.load < 0 else args.load
    load_before = os.getloadavg()[0]
    loads = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
             for _ in range(n_load)]
    own = ['--executor', args.executor] if args.executor else []
    sim = subprocess.Popen([sys.executable, '-m', 'crimp_twin', 'sim'] + own + ros_args, env=env,
                           cwd=args.root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True)

    rclpy.init()
    node = Node('crimp_bench')
    trigger = node.create_publisher(Bool, 'trigger', COMMAND_QOS)
    retract = node.create_publisher(Bool, 'retract', COMMAND_QOS)
    seen = {'state': None, 'diag': [], 'energy': None, 'energy_n': 0}
    node.create_subscription(String, 'tool_state', lambda m: seen.__setitem__('state', m.data),
                             STATE_QOS)

    def on_diagnostics(msg):
        values = values_of(msg)
        if 'ticks' in values:  # (not the LOADING status of a slow start, late in a queue)
            seen['diag'].append(values)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 10)

    def on_energy(msg):
        seen['energy'] = msg.data
        seen['energy_n'] += 1
    node.create_subscription(Float64, 'energy', on_energy, qos_profile_sensor_data)
    executor = SingleThreadedExecutor()
    executor.add_node(node)

    def spin_until(predicate, what, timeout=120.0):
        end = time.monotonic() + timeout
        while not predicate():
            if sim.poll() is not None:
                raise SystemExit('sim exited: %s' % sim.stderr.read())
            if time.monotonic() > end:
                raise SystemExit('timed out waiting for %s' % what)
            executor.spin_once(timeout_sec=0.01)

    def next_diag():
        n = len(seen['diag'])
        spin_until(lambda: len(seen['diag']) > n, 'diagnostics')
        return seen['diag'][-1]

    results = []
    try:
        spin_until(lambda: seen['state'] == ToolState.IDLE and trigger.get_subscription_count() > 0
                   and retract.get_subscription_count() > 0, 'the sim')
        next_diag()
        for _ in range(args.crimps):
            before = next_diag()
            cpu0, wall0 = cpu_seconds(sim.pid), time.monotonic()
            n_window = len(seen['diag'])
            e0 = seen['energy']
            t0 = time.monotonic()
            trigger.publish(Bool(data=True))
            spin_until(lambda: seen['state'] == ToolState.CUTOFF, 'CUTOFF')
            wall = time.monotonic() - t0
            n = seen['energy_n']
            spin_until(lambda: seen['energy_n'] > n, 'energy')
            e1 = seen['energy']
            trigger.publish(Bool(data=False))
            after = next_diag()
            cpu1, wall1 = cpu_seconds(sim.pid), time.monotonic()
            windows = seen['diag'][n_window:]
            ticks = int(after['ticks']) - int(before['ticks'])
            late = int(after['late_ticks']) - int(before['late_ticks'])
            lag_sum = (float(after['lag_mean_ms']) * int(after['ticks'])
                       - float(before['lag_mean_ms']) * int(before['ticks']))
            results.append({
                'ticks': ticks, 'late_ticks': late,
                'late_tick_percent': 100.0 * late / ticks if ticks else None,
                'lag_mean_ms': lag_sum / ticks if ticks else None,
                'lag_max_ms': max(float(w['window_lag_max_ms']) for w in windows),
                'jump_aheads': int(after['jump_aheads']) - int(before['jump_aheads']),
                'missed_periods': (int(after.get('missed_periods', 0))
                                   - int(before.get('missed_periods', 0))),
                'ticks_per_s': ticks / (wall1 - wall0),
                'cpu_percent_of_a_core': 100.0 * (cpu1 - cpu0) / (wall1 - wall0),
                'cpu_per_tick_us': 1e6 * (cpu1 - cpu0) / ticks if ticks else None,
                'crimp_time_s': float(after['last_crimp_time_s']),
                'energy_j': float(after['last_crimp_energy_j']),
                'operator_time_s': wall, 'operator_energy_j': e1 - e0})
            retract.publish(Bool(data=True))
            spin_until(lambda: seen['state'] == ToolState.RETRACTING, 'RETRACTING')
            end = time.monotonic() + args.retract_s
            spin_until(lambda: time.monotonic() > end, 'the retract')
            retract.publish(Bool(data=False))
            spin_until(lambda: seen['state'] == ToolState.IDLE, 'IDLE')
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        if sim.poll() is None:
            sim.send_signal(signal.SIGINT)
        sim_rc = sim.wait(timeout=30)
        for proc in loads:
            proc.kill()
            proc.wait()

    load_after = os.getloadavg()[0]
    summary = reference_crimp(tool, args.connector, voltage_v=args.voltage,
                              cutoff_pressure_pa=cutoff_bar * 1e5,
                              battery_source=args.battery_source,
                              battery=(None if args.battery_source == 'ideal'
                                       else load_pack(DEFAULT_PACK)))
    first = results[0]
    report = {
        'load_average_before': load_before, 'load_average_after': load_after,
        'machine': {'cpus': os.cpu_count(), 'python': platform.python_version(),
                    'platform': platform.platform()},
        'settings': {'publish_rate_hz': args.rate, 'real_time_factor': args.real_time_factor,
                     'executor': args.executor,
                     'cutoff_bar': cutoff_bar, 'voltage_v': args.voltage,
                     'battery_source': args.battery_source,
                     'connector': args.connector, 'load_processes': n_load},
        'crimps': results,
        'late_tick_percent_max': max(r['late_tick_percent'] for r in results),
        'lag_max_ms': max(r['lag_max_ms'] for r in results),
        'cpu_percent_of_a_core': (sum(r['cpu_percent_of_a_core'] for r in results)
                                  / len(results)),
        'cpu_per_tick_us': sum(r['cpu_per_tick_us'] for r in results) / len(results),
        'ticks_per_s': sum(r['ticks_per_s'] for r in results) / len(results),
        'missed_periods': sum(r['missed_periods'] for r in results),
        'lag_mean_ms': sum(r['lag_mean_ms'] for r in results) / len(results),
        'offline': {'crimp_time_s': summary.crimp_time_s, 'energy_j': summary.energy_j},
        'crimp_time_error_percent': 100.0 * (first['crimp_time_s'] / summary.crimp_time_s - 1),
        'energy_error_percent': 100.0 * (first['energy_j'] / summary.energy_j - 1),
        'sim_exit_status': sim_rc,
    }
    text = json.dumps(report, indent=2)
    print(text)
    if args.out:
        with open(args.out, 'w', encoding='utf-8') as fh:
            fh.write(text + '\n')
    if args.results_key and sim_rc == 0:
        store_report(args.results_key, report, args.basis)
    return 0 if sim_rc == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
