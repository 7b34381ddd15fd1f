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

"""Sweeps on dask.distributed: the local cluster, an existing one, and the serial run agree."""

import json
import math

from crimp_twin.cli import sweep as sweep_cli
from crimp_twin.config import DEFAULT_CONNECTOR as CONNECTOR, default_params_file, read_yaml
from crimp_twin.model.params import ParamError
from crimp_twin.sweep import choose_path, grid, local_cluster, run_sweep
import pytest

# short crimps (cut at the time limit) keep the grid fast; the figures are still exact
GRID = ['gear.ratio=8,10.587,14', 'gear.efficiency=0.96,1.5']


def _doc():
    doc = read_yaml(default_params_file())
    doc['solver']['time_limit_s']['value'] = 0.3
    return doc


def _strip(rows):
    return [{k: v for k, v in r.items() if k != 'wall_time_s'} for r in rows]


def test_local_cluster_matches_the_serial_run_bit_for_bit_and_isolates_failures():
    doc, designs = _doc(), grid(GRID)
    serial = run_sweep(doc, CONNECTOR, designs, jobs=1)
    dask = run_sweep(doc, CONNECTOR, designs, jobs=2, path='dask')
    assert _strip(dask) == _strip(serial)  # == on floats: bit for bit
    failed = [r for r in dask if r['error']]
    assert len(failed) == 3 and all('gear.efficiency' in r['error'] for r in failed)
    good = [r for r in dask if not r['error']]
    assert len(good) == 3 and all(r['energy_j'] > 0 for r in good)
    # the rows keep the order of the designs
    assert [r['name'] for r in dask] == [d['name'] for d in designs]


def test_local_cluster_binds_loopback_only():
    with local_cluster(1) as cluster:
        assert cluster.scheduler_address.startswith('tcp://127.0.0.1:')
        info = cluster.scheduler_info
        assert info['workers'] and all(w.startswith('tcp://127.0.0.1:') for w in info['workers'])
        # the scheduler's HTTP server (health routes; no dashboard) listens on loopback too
        http = cluster.scheduler.http_server
        assert [s.getsockname()[0] for s in http._sockets.values()] == ['127.0.0.1']


def test_sweep_on_an_existing_scheduler_matches_the_local_run(tmp_path, capsys):
    doc = tmp_path / 'p.yaml'
    import yaml
    doc.write_text(yaml.safe_dump(_doc()))
    argv = ['--params', str(doc), '--grid', 'gear.ratio=9,12', '--json', '-']
    assert sweep_cli.main(argv + ['--jobs', '1']) == 0
    serial = json.loads(capsys.readouterr().out)
    with local_cluster(2) as cluster:
        assert sweep_cli.main(argv + ['--scheduler', cluster.scheduler_address]) == 0
    remote = json.loads(capsys.readouterr().out)
    assert _strip(remote['designs']) == _strip(serial['designs'])
    assert all(math.isfinite(r['energy_j']) for r in remote['designs'])


def test_unreachable_scheduler_is_a_one_line_user_error(capsys):
    rc = sweep_cli.main(['--grid', 'gear.ratio=9', '--scheduler', 'tcp://127.0.0.1:9',
                         '--set', 'solver.time_limit_s=0.1'])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and 'dask scheduler' in err and len(err.splitlines()) == 1


@pytest.mark.parametrize('model', ['nope'])
def test_unknown_model_is_refused(model):
    with pytest.raises(ValueError, match='model must be one of'):
        run_sweep(_doc(), CONNECTOR, grid(['gear.ratio=9']), jobs=1, model=model)


def test_reduced_model_batches_on_the_cluster_give_the_serial_rows():
    doc = _doc()
    designs = grid(['gear.ratio=9,10,11,12,13,14,15,16,17,18', 'pump.eccentric_m=0.0025,0.0027'])
    serial = run_sweep(doc, CONNECTOR, designs, jobs=1, model='reduced')
    dask = run_sweep(doc, CONNECTOR, designs, jobs=2, model='reduced', path='dask')
    assert _strip(dask) == _strip(serial)
    assert [r['name'] for r in dask] == [d['name'] for d in designs]


def test_a_short_local_sweep_stays_in_this_process_and_says_why():
    """path='auto': a few ms of designs do not pay for a cluster; the rows are the same."""
    doc = _doc()
    designs = grid(['gear.ratio=9,10,11,12,13,14,15,16'])
    notes = []
    auto = run_sweep(doc, CONNECTOR, designs, jobs=2, model='reduced', note=notes.append)
    serial = run_sweep(doc, CONNECTOR, designs, jobs=1, model='reduced')
    assert _strip(auto) == _strip(serial)
    assert len(notes) == 1 and 'in this process' in notes[0] and 'dask workers' in notes[0]


def test_the_path_choice_weighs_the_cluster_start_against_the_work():
    assert choose_path(0.005, 1000, 2, idle=2) == 'process'  # 5 s of reduced designs
    assert choose_path(0.3, 1000, 2, idle=2) == 'dask'       # 300 s of full crimps
    assert choose_path(0.3, 10, 2, idle=2) == 'process'
    assert choose_path(0.3, 1000, 1, idle=2) == 'process'    # one worker never pays off
    assert choose_path(0.3, 1000, 2, idle=1) == 'process'    # the other core is busy
    with pytest.raises(ParamError, match='path must be one of'):
        run_sweep(_doc(), CONNECTOR, grid(['gear.ratio=9']), path='cloud')
