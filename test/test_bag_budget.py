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
Hostile and damaged MCAP files: the decompression budget and a salvaging, atomic recover.

Each attack of issue 19 (items 2 and 3) is built here from a good bag: a chunk that
declares and inflates to 2 GiB (zstd, lz4), one that inflates to more than it declares, a
flipped byte (bad CRC), a wrong declared size, a record length of 2**62.  The readers refuse
in one line before inflating (validate, calibrate); recover keeps every good chunk before
and after the damage and says what it skipped.
"""

import dataclasses
import os
import shutil
import subprocess
import sys

from crimp_twin.bag import mcapio, reader
from crimp_twin.bag import recover as recover_mod
from crimp_twin.bag.errors import BagError
from crimp_twin.bag.recover import recover, RECOVERING_SUFFIX
from crimp_twin.cli import calibrate, validate
from crimp_twin.cli import recover as recover_cli
from crimp_twin.config import DEFAULT_CONNECTOR
import helpers_bag_attacks as attacks
import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RSS_LIMIT_MB = 300  # issue 19: every reproduction answered under 300 MB
CHUNKS, PER_CHUNK = 5, 50


@pytest.fixture(scope='module')
def bombs(tmp_path_factory):
    root = tmp_path_factory.mktemp('bombs')
    return {c: attacks.bomb_bag(root, 'bomb_' + c, c) for c in ('zstd', 'lz4')}


@pytest.fixture(scope='module')
def good(tmp_path_factory):
    root = tmp_path_factory.mktemp('good')
    bag = attacks.good_bag(root / 'good', chunks=CHUNKS, per_chunk=PER_CHUNK)
    rec = reader.read_bag(bag, required=['energy'])
    return bag, rec.series['energy'].columns['value'].tolist()


def one_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in err, err
    return lines[0]


# runs a crimp_twin command and reports its own peak RSS: VmHWM of its memory map (Linux),
# not ru_maxrss, which keeps the high-water mark of the forked test process across exec
_MEASURED = (
    'import resource, runpy, sys\n'
    'sys.argv = ["crimp_twin"] + sys.argv[1:]\n'
    'code = 0\n'
    'try:\n'
    '    runpy.run_module("crimp_twin", run_name="__main__")\n'
    'except SystemExit as exc:\n'
    '    code = exc.code\n'
    'try:\n'
    '    with open("/proc/self/status") as fh:\n'
    '        kb = [int(l.split()[1]) for l in fh if l.startswith("VmHWM:")][0]\n'
    'except (OSError, IndexError):\n'
    '    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n'
    'sys.stderr.write("MAXRSS_KB %d\\n" % kb)\n'
    'sys.exit(code)\n')


def child_rss_mb(argv):
    """Run a crimp_twin command in a child; return (exit code, stderr, its peak RSS [MB])."""
    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))
    done = subprocess.run([sys.executable, '-c', _MEASURED] + argv, env=env,
                          capture_output=True, text=True, timeout=600)
    lines = done.stderr.splitlines()
    assert lines and lines[-1].startswith('MAXRSS_KB '), done.stderr
    return done.returncode, '\n'.join(lines[:-1]), int(lines[-1].split()[1]) / 1024.0


@pytest.mark.parametrize('compression', ['zstd', 'lz4'])
def test_a_2_gib_chunk_is_refused_before_inflating_in_one_line(bombs, compression, tmp_path):
    bag, _ = bombs[compression]
    rc, err, rss = child_rss_mb(['validate', bag, '--quiet', '--out', str(tmp_path / 'v')])
    assert rc == 2
    line = one_line(err)
    assert 'declares 2 GiB uncompressed, over the budget of 64 MiB per chunk' in line
    assert 'refused before inflating' in line and '/trigger' in line
    assert rss < RSS_LIMIT_MB


@pytest.mark.parametrize('compression', ['zstd', 'lz4'])
def test_calibrate_shares_the_budget(bombs, compression, tmp_path, capsys):
    bag, _ = bombs[compression]
    assert calibrate.main([bag, '--out', str(tmp_path / 'c')]) == 2
    assert 'refused before inflating' in one_line(capsys.readouterr().err)


@pytest.mark.parametrize('compression', ['zstd', 'lz4'])
def test_recover_keeps_the_good_chunks_around_a_bomb(bombs, compression, tmp_path):
    bag, file = bombs[compression]
    partial, _ = attacks.as_partial(bag, tmp_path, 'b')
    rc, err, rss = child_rss_mb(['recover', partial])
    assert rc == 0, err
    assert rss < RSS_LIMIT_MB
    got = reader.read_bag(str(tmp_path / 'b'), required=['energy'])
    assert got.series['energy'].columns['value'].tolist() == [float(i) for i in range(60)]


def test_a_chunk_inflating_past_what_it_declares_is_stopped_at_the_declared_size(tmp_path):
    bag, _ = attacks.bomb_bag(tmp_path, 'liar', 'zstd', size=64 << 20, declared=1 << 10)
    with pytest.raises(BagError, match='declares 1024 bytes uncompressed, holds more'):
        reader.read_bag(bag)
    partial, _ = attacks.as_partial(bag, tmp_path, 'l')
    report = recover(partial)
    assert [r.split(';')[0] for _, _, r in report.skipped] == [
        'chunk: declares 1024 bytes uncompressed, holds more']


def test_the_file_budget_counts_every_chunk(good, monkeypatch):
    bag, _ = good
    size = os.path.getsize(attacks.mcap_file(bag))
    monkeypatch.setenv(mcapio.ENV_FILE, '%.6f' % (size / 4.0 / mcapio.MIB))
    with pytest.raises(BagError, match='would take the file past the budget of .* per file '
                                       r'\(CRIMP_TWIN_MAX_BAG_MIB\); refused before'):
        reader.read_bag(bag)
    monkeypatch.setenv(mcapio.ENV_FILE, 'lots')
    with pytest.raises(BagError, match='CRIMP_TWIN_MAX_BAG_MIB=.lots.: expected a size in '
                                       'MiB'):
        reader.read_bag(bag)


DAMAGE = {
    'bad crc': attacks.flip_a_byte,
    'bad declared size': attacks.bad_declared_size,
    'record length 2**62': attacks.huge_record_length,
    # issue 29 item 3: a flipped top bit of the data length was an OverflowError, nothing
    # salvaged; a record length that grew swallowed the next chunk without a word
    'data length 2**63': attacks.huge_data_length,
    'record length over the next chunk': attacks.record_length_over_the_next,
}


@pytest.mark.parametrize('damage', sorted(DAMAGE))
@pytest.mark.parametrize('chunk', [0, 2, CHUNKS - 2])
def test_recover_salvages_every_good_chunk_before_and_after_the_damage(
        good, tmp_path, capsys, damage, chunk):
    bag, values = good
    partial, file = attacks.as_partial(bag, tmp_path, 'd')
    # (the recorder's first flush puts the first message, the trigger, in a chunk alone)
    DAMAGE[damage](file, chunk + 1)
    assert recover_cli.main([partial]) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert '1 skipped' in out and 'skipped at byte' in out, out
    # what was lost: the log times the damaged chunk declares it held
    assert 'lost with it: log times %.3f to %.3f s' % values_span(chunk) in out, out
    got = reader.read_bag(str(tmp_path / 'd'), required=['energy'])
    # exactly the damaged chunk's samples are gone, the rest is there in order
    lost = set(range(chunk * PER_CHUNK, (chunk + 1) * PER_CHUNK))
    assert got.series['energy'].columns['value'].tolist() == [v for v in values
                                                              if v not in lost]


def values_span(chunk):
    """Log times [s] of chunk ``chunk``'s samples (good_bag writes one every 10 ms)."""
    return 0.01 * chunk * PER_CHUNK, 0.01 * ((chunk + 1) * PER_CHUNK - 1)


@pytest.mark.parametrize('damage', sorted(DAMAGE))
def test_validate_refuses_a_damaged_bag_in_one_line(good, tmp_path, capsys, damage):
    bag, _ = good
    copy = str(tmp_path / 'c')
    shutil.copytree(bag, copy)
    DAMAGE[damage](os.path.join(copy, 'good.mcap'), 2)
    assert validate.main([copy, '--quiet', '--out', str(tmp_path / 'v')]) == 2
    line = one_line(capsys.readouterr().err)
    assert 'truncated or corrupt' in line and '/trigger' in line


def test_a_flipped_bit_in_a_chunk_without_crc_passes_and_the_report_says_so(good, tmp_path):
    bag, values = good
    partial, file = attacks.as_partial(bag, tmp_path, 'n')
    attacks.drop_crc(file, 2)
    attacks.flip_a_byte(file, 2)
    report = recover(partial)
    assert report.skipped == []
    assert any('no CRC' in line and 'cannot be detected' in line for line in report.lines())


def test_recover_writes_into_a_temporary_folder_and_renames_it_at_the_end(
        good, tmp_path, monkeypatch):
    from crimp_twin.bag import writer
    bag, _ = good
    partial, _ = attacks.as_partial(bag, tmp_path, 'a')
    out = str(tmp_path / 'a')
    # what a recover killed half-way leaves: the temporary folder, never DIR
    os.makedirs(out + RECOVERING_SUFFIX + '/a')
    with open(out + RECOVERING_SUFFIX + '/a/a.mcap', 'wb') as fh:
        fh.write(b'\x89MCAP0\r\n')
    calls = {'n': 0}
    real = writer.BagWriter.write

    def failing(self, handle, t_ns, data):
        calls['n'] += 1
        if calls['n'] > 100:
            raise OSError(28, 'No space left on device')
        real(self, handle, t_ns, data)
    monkeypatch.setattr(writer.BagWriter, 'write', failing)
    with pytest.raises(BagError, match='cannot recover .*No space left on device'):
        recover(partial)
    assert not os.path.exists(out) and not os.path.exists(out + RECOVERING_SUFFIX)
    monkeypatch.undo()
    # and a second run starts over
    report = recover(partial)
    assert report.out == out and os.path.isfile(os.path.join(out, 'metadata.yaml'))
    assert not os.path.exists(out + RECOVERING_SUFFIX)


# issue 29 item 4: what a bag's YAML may cost (the parameter files' bounds)
HOSTILE_METADATA = {
    # 9**9 list items through aliases: 26 s and 1.9 GB before; a 3**9 one still passed
    'alias bomb': (lambda: attacks.alias_bomb(levels=9, width=3),
                   r'metadata.yaml: line \d+ not valid YAML \(aliases \(\*x0\) are not '
                   r'accepted in bag metadata\)'),
    # a 2 MiB custom_data value (a 50 MB one took 14-35 s)
    'large': (lambda: '    big: ' + 'x' * (2 << 20) + '\n',
              'metadata.yaml: larger than 1024 KiB, not rosbag2 metadata'),
    'deep': (lambda: '    deep: ' + '[' * 1000 + ']' * 1000 + '\n',
             'nested deeper than 32 levels'),
}


@pytest.fixture(scope='module')
def small(tmp_path_factory):
    root = tmp_path_factory.mktemp('small')
    return {storage: attacks.good_bag(root / storage, chunks=2, per_chunk=10, storage=storage)
            for storage in ('mcap', 'sqlite3')}


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
@pytest.mark.parametrize('attack', sorted(HOSTILE_METADATA))
def test_a_hostile_metadata_yaml_is_refused_in_one_line(small, tmp_path, capsys, storage,
                                                        attack):
    from crimp_twin.cli import monitor
    make, words = HOSTILE_METADATA[attack]
    bag = str(tmp_path / storage)
    shutil.copytree(small[storage], bag)
    attacks.hostile_metadata(bag, make())
    with pytest.raises(BagError, match=words):
        reader.read_bag(bag)
    for main, extra in ((validate.main, ['--quiet']), (calibrate.main, []),
                        (monitor.main, ['--quiet'])):
        assert main([bag, '--out', str(tmp_path / 'out')] + extra) == 2
        line = one_line(capsys.readouterr().err)
        assert bag in line and 'metadata.yaml' in line, line


def test_recover_takes_a_hostile_metadata_record_as_absent(small, tmp_path):
    from crimp_twin.bag import rosbag2
    with pytest.raises(BagError, match='aliases'):
        rosbag2.load_yaml('custom_data:\n' + attacks.alias_bomb(levels=9, width=3), 'record')
    assert recover_mod._meta_of('custom_data:\n' + attacks.alias_bomb(3, 3)) == ('', {})
    assert recover_mod._meta_of('ros_distro: jazzy\ncustom_data: {k: v}\n') == (
        'jazzy', {'k': 'v'})


# issue 29 item 5: a million tiny messages (validate 8.8 s / 374 MB before); here a tenth
# of it, memory counted with tracemalloc (not timed); the full size is the slow test below
TINY = 100000


@pytest.fixture(scope='module')
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp('tiny')
    return attacks.tiny_bag(root / 'tiny', TINY)


def test_a_flood_of_tiny_messages_is_read_in_a_few_bytes_each(tiny):
    import tracemalloc
    tracemalloc.start()
    try:
        rec = reader.read_bag(tiny, required=['trigger'])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    got = rec.series['motor_current']
    assert got.size == TINY
    assert got.columns['value'][:8].tolist() == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 1.0]
    # the messages as read (12 bytes, their log time and end: 28 bytes each) and the
    # decoded columns (16 bytes each) with a chunk in flight; a list of the messages as
    # objects took over 150 bytes each
    assert peak < 90 * TINY + (8 << 20), peak / TINY


def test_the_comparison_of_a_flood_holds_a_few_arrays_of_it(tiny):
    # validate's comparison (compare.assess) of the flood's current and its derived energy
    # against a twin on its 1 kHz grid, memory counted with tracemalloc: what it keeps is
    # three float64 arrays per signal (times, recorded, twin: 48 bytes a sample for the
    # two) and the recorded current scaled; every per-sample copy of a mask, a window
    # and a scale on top took it to 119 bytes a sample (326 MB for 10**6 in validate)
    import tracemalloc
    from crimp_twin.bag import compare
    from crimp_twin.config import load_tool
    rec = reader.read_bag(tiny, required=['trigger'])
    pl = compare.plan(rec)
    t = np.arange(-0.5, 10.5, 1e-3)
    twin = compare.Twin(series={s.name: (t, np.sin(t)) for s in pl.present}, edge_s=0.5,
                        model_time_s=11.0, wall_time_s=0.0, cutoff_time_s=float('nan'))
    tool = load_tool()
    tracemalloc.start()
    try:
        cmp = compare.assess(rec, pl, twin, tool, connector=DEFAULT_CONNECTOR)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert [s.name for s in cmp.signals] == ['motor_current', 'energy']
    assert [s.samples for s in cmp.signals] == [TINY, TINY]
    # the same figures as the per-sample arithmetic written out
    cur = cmp.signals[0]
    err = np.interp(cur.t_s, t, np.sin(t)) - rec.series['motor_current'].columns['value']
    assert cur.rms_error == pytest.approx(float(np.sqrt(np.mean(err * err))), rel=1e-12)
    assert peak < 96 * TINY, peak / TINY


def test_a_fit_of_a_flood_has_a_row_per_millisecond_of_the_twin(tiny):
    # issue 29 item 5: calibrate on a bag whose fitted signal had 10**6 samples ran for
    # over 20 minutes (a residual row per sample, a 50 ms smoother of 40,000 taps each);
    # a signal sampled faster than the twin's 1 ms output is averaged onto its bins
    from crimp_twin.bag import compare, fit
    from crimp_twin.config import load_tool
    tool = load_tool()
    rec = reader.read_bag(tiny, required=['trigger'])
    pl = compare.plan(rec)
    t = np.arange(-0.5, 10.5, 1e-3)
    twin = compare.Twin(series={s.name: (t, np.sin(t)) for s in pl.present}, edge_s=0.5,
                        model_time_s=11.0, wall_time_s=0.0, cutoff_time_s=float('nan'))
    cmp = compare.assess(rec, pl, twin, tool, connector=DEFAULT_CONNECTOR)
    period = tool.solver.output_period_s
    case = fit.Case(rec=rec, connector=DEFAULT_CONNECTOR)
    r, layout, spread = fit.BagObjective(cases=(case,), row_period_s=period).rows([cmp])
    span = float(cmp.signals[1].t_s[-1] - cmp.signals[1].t_s[0])
    assert layout == [(tiny, 'energy', layout[0][2])]  # (the current weighs 0)
    assert span / period - 1 <= layout[0][2] <= span / period + 2
    assert r.size == spread.size == layout[0][2] and np.all(np.isfinite(r))
    # a bin's row is the mean of its samples, both sides alike
    sig = cmp.signals[1]
    thin, _ = fit.on_twin_grid(sig, np.zeros(sig.t_s.size), period)
    first = sig.t_s < (np.floor(sig.t_s[0] / period) + 1) * period
    assert thin.recorded[0] == pytest.approx(sig.recorded[first].mean(), rel=1e-12)
    assert thin.twin[0] == pytest.approx(sig.twin[first].mean(), rel=1e-12)
    # a signal at the twin's rate or slower (every packaged bag: 200 Hz) is fitted as is
    slow = dataclasses.replace(sig, t_s=sig.t_s[::20], recorded=sig.recorded[::20],
                               twin=sig.twin[::20])
    spread = np.zeros(slow.t_s.size)
    same = fit.on_twin_grid(slow, spread, period)
    assert same[0] is slow and same[1] is spread


def test_out_of_order_log_stamps_are_refused_before_any_message_is_decoded(
        tmp_path, monkeypatch):
    # issue 29 item 5: a flood whose last message goes back in time was refused only after
    # decoding every message (13.1 s for 10**6); log stamps are known without decoding
    bag = attacks.tiny_bag(tmp_path / 'back', 10000, out_of_order=True)

    decoded = []

    def counting(decode, at):
        def call(*args, **kwargs):
            decoded.append(len(args[at]))
            return decode(*args, **kwargs)
        return call
    monkeypatch.setattr(reader, '_fixed_values', counting(reader._fixed_values, 1))
    monkeypatch.setattr(reader, '_decode_each', counting(reader._decode_each, 4))
    with pytest.raises(BagError) as exc:
        reader.read_bag(bag, required=['trigger'])
    assert 'topic /motor_current: log stamps go backwards at message 9999' in str(exc.value)
    assert decoded and max(decoded) < 10, decoded  # the trigger's few, none of the flood


def test_the_numpy_decoding_of_float64_and_bool_is_rosbags_own(tmp_path):
    from crimp_twin.bag import convert
    from crimp_twin.bag.topics import BOOL, FLOAT64
    store = convert.typestore(convert.DEFAULT_DISTRO)
    values = [0.0, -1.5, 1e300, float('inf'), float('nan'), 5e-324]
    cases = {FLOAT64: values, BOOL: [True, False, True]}
    for msgtype, items in cases.items():
        msgs = reader.Messages()
        for i, v in enumerate(items):
            msg = store.types[msgtype](data=v)
            msgs.add(i, store.serialize_cdr(msg, msgtype))
        fast = reader._fixed_values(msgtype, msgs)
        slow = [float(store.deserialize_cdr(msgs.message(i), msgtype).data)
                for i in range(len(msgs))]
        np.testing.assert_array_equal(fast, slow)
    # another size or a big-endian message: decoded one by one by rosbags
    msgs = reader.Messages()
    msgs.add(0, b'\x00\x00\x00\x00' + b'\x3f\xf0' + bytes(6))  # big endian 1.0
    assert reader._fixed_values(FLOAT64, msgs) is None
    series = reader._decode('b', '/x', 'energy', FLOAT64, msgs, store, 'log')
    assert series.columns['value'].tolist() == [1.0]


def test_a_plotted_line_keeps_its_envelope_and_gaps():
    from crimp_twin.bag.report import envelope
    t = np.arange(10 ** 6) * 1e-5
    y = np.sin(t * 7.0)
    y[123456] = 5.0       # a spike
    y[500000:500010] = np.nan  # a gap
    tt, yy = envelope(t, y, buckets=1000)
    assert tt.size < 5000 and np.all(np.diff(tt) > 0)
    assert np.nanmax(yy) == 5.0 and np.nanmin(yy) == np.nanmin(y)
    assert np.isnan(yy).any() and tt[0] == t[0] and tt[-1] == t[-1]
    short = np.arange(10.0)
    assert envelope(short, short)[0] is short or envelope(short, short)[0].size == 10


@pytest.mark.slow
@pytest.mark.parametrize('verb', ['validate', 'monitor'])
def test_a_million_tiny_messages_within_300_mb(tmp_path, verb):
    bag = attacks.tiny_bag(tmp_path / 'million', 10 ** 6)
    rc, err, rss = child_rss_mb([verb, bag, '--quiet', '--out', str(tmp_path / 'out')])
    assert rc in (0, 1, 2) and 'Traceback' not in err, err
    assert rss < RSS_LIMIT_MB, rss


def test_calibrate_refuses_a_fitted_signal_sampled_above_ten_per_step_of_the_twin(
        tiny, tmp_path, capsys):
    # issue 29 item 5: a fitted signal at 100 kHz (the energy, derived from the current)
    # was fitted: 10**6 samples took 22.6 s and 374 MB.  Its rows are averaged to the twin's
    # 1 ms grid, so above 10 samples per step it is refused before any replay
    bag = attacks.tiny_bag(tmp_path / 'fast', 2000, span_s=0.02)  # 10 us apart: 100 kHz
    out = tmp_path / 'out'
    assert calibrate.main([bag, '--quiet', '--out', str(out)]) == 2
    line = one_line(capsys.readouterr().err)
    assert 'energy (from motor_current /motor_current) is sampled at 100 kHz' in line
    assert 'above the 10 kHz calibrate fits' in line and 'resample it to 1 kHz' in line
    assert not out.exists()
    from crimp_twin.bag import fit
    # at the bound (10**5 samples over 10 s: 10 kHz, ten per 1 ms) a signal is fitted ...
    rec = reader.read_bag(tiny, required=['trigger'])
    fit.check_rate(rec, fit.DEFAULT_WEIGHTS, 1e-3)
    # ... and refused against a twin of twice the step
    with pytest.raises(BagError, match='at 10 kHz, above the 5 kHz'):
        fit.check_rate(rec, fit.DEFAULT_WEIGHTS, 2e-3)
    # a signal the fit does not read (energy and current weigh 0) is not held to it
    fit.check_rate(rec, fit.DEFAULT_WEIGHTS + (('energy', 0.0),), 2e-3)


@pytest.mark.slow
def test_calibrate_refuses_a_million_samples_at_100_khz_within_300_mb(tmp_path):
    # issue 29 item 5: fitted on the twin's grid it took 22.6 s and 374 MB (over 20 minutes
    # before that); refused now once read, before any replay
    bag = attacks.tiny_bag(tmp_path / 'million', 10 ** 6)
    out = tmp_path / 'out'
    rc, err, rss = child_rss_mb(['calibrate', bag, '--quiet', '--out', str(out)])
    assert rc == 2
    assert 'is sampled at 100 kHz, above the 10 kHz calibrate fits' in one_line(err)
    assert rss < RSS_LIMIT_MB, rss
    assert not out.exists()


@pytest.mark.slow
@pytest.mark.parametrize('verb', ['validate', 'monitor', 'calibrate'])
def test_a_million_tiny_messages_out_of_order_are_refused_in_one_line(tmp_path, verb):
    bag = attacks.tiny_bag(tmp_path / 'back', 10 ** 6, out_of_order=True)
    rc, err, rss = child_rss_mb([verb, bag, '--quiet', '--out', str(tmp_path / 'out')])
    assert rc == 2
    assert 'log stamps go backwards at message 999999' in one_line(err)
    assert rss < RSS_LIMIT_MB, rss
