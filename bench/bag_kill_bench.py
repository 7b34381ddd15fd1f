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
What a SIGKILL of a recording costs: samples written but not recovered, per rate and mode.

A child process records the node's streams with ``BagRecorder`` at a paced rate (100 Hz,
1 kHz: one sample of every output topic per tick), printing each tick it wrote; the parent
kills it with SIGKILL after a few seconds, runs ``recover`` on what is left and counts the
``/energy`` samples that were written but are not in the recovered bag.  Modes (MCAP):

- ``flush``: chunked, the chunk closed and handed to the file every 0.5 s of wall time
  (``mcap.writer.Writer.flush``; what the node does);
- ``chunk``: chunked, the chunk size tied to the rate (the bytes of 0.5 s), no timed flush;
- ``unchunked``: no chunks, the file flushed every 0.5 s.

sqlite3 has one mode: the transaction committed every 0.5 s.  ``--tree DIR`` measures
another checkout (the code before a change): its ``crimp_twin`` is imported instead.

Usage: python bench/bag_kill_bench.py [--kills 3] [--after 3.0] [--tree DIR] [--json]
"""

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
FLUSH_S = 0.5

CHILD = r"""
import os, sys, time
sys.path.insert(0, sys.argv[1])
from crimp_twin.bag.writer import BagRecorder
path, storage, mode, rate = sys.argv[2], sys.argv[3], sys.argv[4], float(sys.argv[5])
kw = {'storage': storage, 'metadata': {'bench': 'kill'}}
if mode == 'flush':
    kw['flush_period_s'] = 0.5
elif mode == 'chunk':
    kw['chunk_bytes'] = int(float(sys.argv[6]) * rate * 0.5)  # the bytes of 0.5 s
elif mode == 'unchunked':
    kw.update(flush_period_s=0.5, chunk_bytes=0)
rec = BagRecorder(path, **kw)
rec.open()
out = {'pump_pressure_pa': 1e5, 'cylinder_pressure_pa': 1e5, 'sensor_pa': 0.0,
       'ram_position_m': 0.0, 'ram_velocity_m_s': 0.0, 'ram_force_n': 0.0,
       'motor_angle_rad': 0.0, 'motor_speed_rad_s': 0.0, 'motor_torque_nm': 0.0,
       'motor_current_a': 1.0, 'energy_j': 0.0, 'tool_state': 'ADVANCING'}
rec.write_inputs(0.0, trigger=True, voltage_v=18.0)
t0 = time.monotonic()
i = 0
while True:
    out['energy_j'] = float(i)
    rec.write_outputs(i / rate, out)
    os.write(1, b'%d\n' % i)
    i += 1
    delay = t0 + i / rate - time.monotonic()
    if delay > 0:
        time.sleep(delay)
"""


# Bytes one tick of outputs takes in an MCAP chunk, for the 'chunk' mode: nine messages of
# about 110 bytes with their record headers (an estimate: MCAP size / messages of a run)
TICK_BYTES = 9 * 110.0


def kill_time_s(after_s, k, kills):
    """
    When kill ``k`` of ``kills`` comes after the first tick [s]: phases across a flush period.

    The recorder flushes every FLUSH_S from its first message on, so a kill a whole number
    of periods after it lands just after a flush and loses almost nothing; the kills are
    spread over one period instead, the last just before a flush (the worst case).
    """
    return after_s + FLUSH_S * (k + 0.95) / kills


def kill_once(tree, storage, mode, rate, after_s):
    work = tempfile.mkdtemp(prefix='killbench-')
    bag = os.path.join(work, 'run')
    env = dict(os.environ, PYTHONPATH=tree)
    proc = subprocess.Popen([sys.executable, '-c', CHILD, tree, bag, storage, mode, str(rate),
                             str(TICK_BYTES)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=work)
    written = -1
    end = None  # counted from the first tick written (the child's imports take a while)
    buf = b''
    try:
        os.set_blocking(proc.stdout.fileno(), False)
        while end is None or time.monotonic() < end:
            if end is None and b'\n' in buf:
                end = time.monotonic() + after_s
            chunk = proc.stdout.read() or b''
            buf += chunk
            time.sleep(0.01)
            if proc.poll() is not None:
                raise SystemExit('the recording child died: %s' % proc.stderr.read().decode())
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        buf += proc.stdout.read() or b''
        lines = buf.split(b'\n')
        done = [int(x) for x in lines if x.strip()]
        written = done[-1] + 1 if done else 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()
    recovered = recovered_samples(tree, bag + '.partial', os.path.join(work, 'out'))
    shutil.rmtree(work, ignore_errors=True)
    return written, recovered


def recovered_samples(tree, partial, out):
    code = ('import sys; sys.path.insert(0, sys.argv[1])\n'
            'from crimp_twin.bag.recover import recover\n'
            'from crimp_twin.bag.reader import read_bag\n'
            'r = recover(sys.argv[2], sys.argv[3])\n'
            'out = r[0] if isinstance(r, tuple) else r.out\n'
            'print(read_bag(out, required=["energy"]).series["energy"].size)\n')
    done = subprocess.run([sys.executable, '-c', code, tree, partial, out],
                          capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=tree))
    if done.returncode != 0:
        return 0  # nothing recoverable
    return int(done.stdout.split()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--kills', type=int, default=3)
    parser.add_argument('--after', type=float, default=3.0,
                        help='kill after this long [s], plus a phase across one flush period')
    parser.add_argument('--tree', default=ROOT, help='checkout whose crimp_twin is measured')
    parser.add_argument('--modes', default='flush,chunk,unchunked')
    parser.add_argument('--json', action='store_true')
    parser.add_argument('--results-key', default=None, metavar='KEY',
                        help='also store the rows in bench/results.json under bag_kill.KEY '
                        '(the other keys of the file kept)')
    args = parser.parse_args(argv)
    rows = []
    for rate in (100.0, 1000.0):
        for storage, modes in (('mcap', args.modes.split(',')), ('sqlite3', ['flush'])):
            for mode in modes:
                lost = []
                for k in range(args.kills):
                    written, recovered = kill_once(args.tree, storage, mode, rate,
                                                   kill_time_s(args.after, k, args.kills))
                    lost.append(written - recovered)
                rows.append({'rate_hz': rate, 'storage': storage, 'mode': mode,
                             'lost_max': max(lost), 'lost_s_max': max(lost) / rate,
                             'lost': lost})
                print('%6.0f Hz %-7s %-9s lost %s samples (max %.2f s)'
                      % (rate, storage, mode, lost, max(lost) / rate), flush=True)
    if args.json:
        print(json.dumps(rows))
    if args.results_key:
        store_rows(args.results_key, rows, args)
    return 0


def store_rows(key, rows, args, path=os.path.join(HERE, 'results.json')):
    """Put the rows under results.json's bag_kill[key], written atomically."""
    with open(path, encoding='utf-8') as fh:
        results = json.load(fh)
    results.setdefault('bag_kill', {})[key] = {
        'rows': rows, 'tree': os.path.relpath(os.path.abspath(args.tree), ROOT),
        'kills_per_case': args.kills,
        'killed_after_s': [kill_time_s(args.after, k, args.kills) for k in range(args.kills)],
        'load_average_after': os.getloadavg()[0],
        'basis': 'bench/bag_kill_bench.py: samples written and not in the recovered bag '
                 'after SIGKILL (max over the kills), per rate, storage and mode'}
    tmp = '%s.tmp%d' % (path, os.getpid())
    with open(tmp, 'w', encoding='utf-8') as fh:
        json.dump(results, fh, indent=2)
        fh.write('\n')
    os.replace(tmp, path)


if __name__ == '__main__':
    sys.exit(main())
