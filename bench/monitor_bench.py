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
Benchmark of ``monitor`` (``make bench``): detection, false alarms, time per crimp.

Offline: scripts/monitor_scenarios.py (the leakage drift 1x to 3x and the unchanged tool,
60 crimps each from bags): detection delay, false alarms, update time per crimp.
Live: the node in its own process (``python -m crimp_twin monitor --ros-args``, wall
clock), fed LIVE_CRIMPS crimps of the leakage fleet in real time, one every 15 s, by
node/monitor_replay.py: the delay from each cutoff to its published record, the node's
own time per crimp, and its CPU share over the run.  Writes bench/monitor_results.json.

Usage: python bench/monitor_bench.py [--cache DIR] [--rtol 3e-3] [--live-crimps 4]
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, 'scripts'))

from crimp_twin.rosenv import pin_to_localhost  # noqa: E402
import monitor_scenarios  # noqa: E402, I100
from node_bench import write_json  # noqa: E402

CADENCE_S = 15.0


def cpu_seconds(pid):
    with open('/proc/%d/stat' % pid) as fh:
        fields = fh.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def live(paths, env):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from crimp_twin.bag.reader import read_bag
    from crimp_twin.node.monitor_node import RECORD_QOS
    from crimp_twin.node.monitor_replay import replay_realtime
    from std_msgs.msg import String
    proc = subprocess.Popen([sys.executable, '-m', 'crimp_twin', 'monitor', '--ros-args',
                             '-r', '__ns:=/monbench'], env=env, cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    recordings = [read_bag(p, required=['trigger']) for p in paths]
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('monbench_replay', namespace='/monbench', context=ctx)
    got = []
    node.create_subscription(String, 'crimp_twin_monitor/record',
                             lambda m: got.append((time.time(), json.loads(m.data))),
                             RECORD_QOS)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    import threading
    thread = threading.Thread(target=ex.spin, daemon=True)
    thread.start()
    try:
        deadline = time.monotonic() + 120.0   # the node builds its reference crimp first
        while node.count_publishers('crimp_twin_monitor/record') == 0:
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError('the monitor node did not start: %s'
                                   % (proc.stderr.read() if proc.poll() is not None else ''))
            time.sleep(0.2)
        time.sleep(2.0)
        cpu0, wall0 = cpu_seconds(proc.pid), time.monotonic()
        replay_realtime(recordings, node, gap_s=CADENCE_S)
        deadline = time.monotonic() + 10.0
        while len(got) < len(paths) and time.monotonic() < deadline:
            time.sleep(0.1)
        cpu1, wall1 = cpu_seconds(proc.pid), time.monotonic()
    finally:
        ex.shutdown(timeout_sec=5.0)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        proc.terminate()
        proc.wait(timeout=20)
    latency = [t - (r['press_ns'] * 1e-9 + r['cutoff_s']) for t, r in got
               if r['cutoff_s'] is not None]
    return {'crimps_sent': len(paths), 'records': len(got),
            'verdicts': [r['verdict'] for _, r in got],
            'cutoff_to_record_s': {'mean': sum(latency) / len(latency), 'max': max(latency)}
            if latency else None,
            'node_wall_s': {'mean': sum(r['node_wall_s'] for _, r in got) / len(got),
                            'max': max(r['node_wall_s'] for _, r in got)} if got else None,
            'node_cpu_share': (cpu1 - cpu0) / (wall1 - wall0),
            'cadence_s': CADENCE_S}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--cache', default=os.path.join(tempfile.gettempdir(),
                                                        'crimp_twin_fleets'))
    # the fleets' tolerance of docs/monitor.md and the tests (monitor_scenarios.FLEET_RTOL),
    # so that make bench's figures are the docs' setting
    parser.add_argument('--rtol', type=float, default=monitor_scenarios.FLEET_RTOL)
    parser.add_argument('--live-crimps', type=int, default=4)
    args = parser.parse_args(argv)
    load_before = os.getloadavg()  # (1, 5, 15 min): how loaded the machine was
    offline_json = os.path.join(tempfile.gettempdir(), 'monitor_scenarios.json')
    monitor_scenarios.main(['--cache', args.cache, '--rtol', str(args.rtol),
                            '--json', offline_json])
    with open(offline_json) as fh:
        offline = json.load(fh)
    env = pin_to_localhost()
    paths, _ = monitor_scenarios.ensure_fleet(args.cache, 'leakage_1x_to_3x', args.rtol)
    result = {
        'machine': '%s, %d cores' % (platform.machine(), os.cpu_count()),
        'date': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime()),
        'offline': offline,
        'live': live(paths[:args.live_crimps], env),
        'load_average_before': list(load_before),
    }
    result['load_average_after'] = list(os.getloadavg())
    print(json.dumps(result['live'], indent=1))
    write_json(os.path.join(ROOT, 'bench', 'monitor_results.json'), result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
