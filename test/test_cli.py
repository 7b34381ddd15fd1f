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

"""The offline tools: crimp and sweep, their outputs and their one-line user errors."""

import json
import os
import subprocess
import sys

from crimp_twin.cli import crimp as crimp_cli
from crimp_twin.cli import sweep as sweep_cli
from crimp_twin.config import apply_overrides, DEFAULT_CONNECTOR, default_params_file, load_tool
from crimp_twin.model.crimp import run_crimp
from crimp_twin.model.params import ToolParams
from crimp_twin.sweep import monotonic_decrease
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_crimp_writes_json_and_plot(tmp_path, capsys):
    js = tmp_path / 'c.json'
    png = tmp_path / 'c.png'
    assert crimp_cli.main(['--json', str(js), '--plot', str(png)]) == 0
    data = json.loads(js.read_text())
    for key in ('crimp_time_s', 'energy_j', 'cutoff_cylinder_pressure_pa',
                'peak_pump_pressure_pa', 'ram_travel_m', 'ram_force_at_cutoff_n',
                'mean_motor_torque_nm', 'crimps_per_charge', 'wall_time_s',
                'real_time_factor'):
        assert key in data
    assert data['completed'] is True
    assert data['crimps_per_charge'] == pytest.approx(129600.0 / data['energy_j'])
    budget = data['energy_budget']  # where the energy goes (docs/model.md)
    assert budget['electrical_j'] == pytest.approx(data['energy_j'])
    assert abs(budget['closure_pct']) < 0.5
    assert budget['connector_work_j'] < budget['lower_bound_j'] < data['energy_j']
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert 'crimp time' in capsys.readouterr().out
    assert not [p for p in os.listdir(tmp_path) if p.endswith('.part')]


def test_crimp_that_never_cuts_off_is_reported_not_an_error(capsys):
    assert crimp_cli.main(['--voltage', '2', '--time-limit', '1.0', '--json', '-']) == 0
    data = json.loads(capsys.readouterr().out)
    assert data['completed'] is False and 'time limit' in data['reason']
    # issue 29.19: a stall has no crimps per charge (it said 77.8)
    assert data['crimps_per_charge'] is None
    assert crimp_cli.main(['--voltage', '2', '--time-limit', '1.0']) == 0
    out = capsys.readouterr().out
    assert 'NOT COMPLETED' in out
    (line,) = [x for x in out.splitlines() if 'crimps per charge' in x]
    assert 'no cutoff: not a crimp' in line
    assert not any(ch.isdigit() for ch in line)


@pytest.mark.parametrize('argv,match', [
    (['--connector', 'nope'], "unknown connector 'nope'"),
    (['--set', 'gear.nope=1'], "unknown parameter path 'gear.nope'"),
    (['--set', 'gear.ratio'], 'expected KEY=VALUE'),
    (['--set', 'gear.ratio=-3'], r'gear\.ratio: must be > 0'),
    (['--params', '/no/such.yaml'], 'cannot read'),
    (['--voltage', 'lots'], 'expected a voltage'),
    (['--json', '/no/such/dir/x.json'], 'does not exist'),
    (['--voltage', '25'], r'--voltage: above the pack maximum 21 V, got 25.0 V'),
    (['--voltage', '-1'], 'expected a finite voltage >= 0 V'),
    (['--json', '/dev/null'], 'not a regular file'),
    (['--plot', '/tmp'], 'is a folder'),
    # the pack maximum is bounded by what the motor can be given (issue 19)
    (['--set', 'battery.max_voltage_v=1e308', '--voltage', '1e300'],
     r'battery\.max_voltage_v: must be 0 or of magnitude 1e-30 to 1e\+30 .* got 1e\+308'),
    (['--set', 'battery.max_voltage_v=1e4', '--voltage', '5000'],
     r'battery\.max_voltage_v: the no-load motor speed .* at most 785\.4 V, got 10000'),
])
def test_crimp_user_errors_are_one_line_exit_2(argv, match, capsys):
    assert crimp_cli.main(argv + ['--time-limit', '0.5']) == 2
    err = capsys.readouterr().err.strip()
    assert match in err or __import__('re').search(match, err)
    assert len(err.splitlines()) == 1 and 'Traceback' not in err


def test_crimp_horizon_is_bounded(capsys):
    assert crimp_cli.main(['--time-limit', '1e9']) == 2
    err = capsys.readouterr().err
    assert 'longer than the 600 s the simulation allows' in err and err.count('\n') == 1


def test_outputs_keep_their_mode_and_fifos_are_refused(tmp_path, capsys, monkeypatch):
    js = tmp_path / 'c.json'
    js.write_text('{}')
    os.chmod(str(js), 0o640)
    assert crimp_cli.main(['--json', str(js), '--quiet', '--time-limit', '0.2']) == 0
    assert os.stat(str(js)).st_mode & 0o777 == 0o640 and json.loads(js.read_text())
    fifo = tmp_path / 'fifo'
    os.mkfifo(str(fifo))
    link = tmp_path / 'link.json'
    link.symlink_to(js)

    def no_run(*args, **kwargs):
        raise AssertionError('the run started before the output path was checked')

    monkeypatch.setattr(crimp_cli, 'run_crimp', no_run)   # the name the verb calls
    for target, words in ((fifo, 'not a regular file'), (link, 'symbolic link'),
                          (tmp_path, 'is a folder')):
        assert crimp_cli.main(['--json', str(target)]) == 2
        assert words in capsys.readouterr().err
    assert os.path.islink(str(link)) and not os.path.isfile(str(fifo))


def test_sweep_table2_monotonic_and_outputs(tmp_path):
    js, csv_path, png = tmp_path / 's.json', tmp_path / 's.csv', tmp_path / 's.png'
    # simulation 1 (ratio 0.5) never cuts off: a 15 s limit instead of 60 s ends it four
    # times sooner and leaves every other row as it is (the slowest cuts off at 12.5 s)
    rc = sweep_cli.main(['--jobs', '2', '--json', str(js), '--csv', str(csv_path),
                         '--plot', str(png), '--quiet', '--set', 'solver.time_limit_s=15'])
    assert rc == 0
    data = json.loads(js.read_text())
    assert len(data['designs']) == 11
    # the paper's trend is a prediction the twin reports, not an input (docs/validation.md)
    assert data['energy_decreasing'] == monotonic_decrease(data['designs'], 'energy_j')
    assert data['time_decreasing'] == monotonic_decrease(data['designs'], 'crimp_time_s')
    asis = [r for r in data['designs'] if r['name'] == 'tool as is'][0]
    summary, _ = run_crimp(load_tool(), DEFAULT_CONNECTOR)
    assert asis['energy_j'] == pytest.approx(summary.energy_j, rel=1e-9)
    assert asis['crimp_time_s'] == pytest.approx(summary.crimp_time_s, rel=1e-9)
    assert csv_path.read_text().count('\n') == 12
    assert 'budget_connector_work_j' in csv_path.read_text().splitlines()[0]
    assert data['reading'] == 'physical'
    for row in data['designs']:
        assert row['reading'] == 'physical'
        assert row['lower_bound_j'] == pytest.approx(row['energy_budget']['lower_bound_j'])
    assert png.stat().st_size > 1000


def test_sweep_as_computed_rows_say_the_reading_and_carry_the_budget(tmp_path):
    """Simulation 9 (the recommended design) alone, as ``paper`` computes it."""
    import yaml
    from crimp_twin.config import config_dir, read_yaml
    from crimp_twin.paper import CONNECTOR, RECOMMENDED
    from crimp_twin.sweep import design_overrides, reading_slip, TABLE2_FILE
    table = read_yaml(os.path.join(config_dir(), TABLE2_FILE))
    table['designs'] = [d for d in table['designs'] if d['name'] == 'simulation 9']
    sim9 = table['designs'][0]
    assert (sim9['gear_ratio'], sim9['efficiency'], sim9['piston_diameter_mm'] * 1e-3) == (
        pytest.approx((RECOMMENDED['gear.ratio'], RECOMMENDED['gear.efficiency'],
                       RECOMMENDED['pump.piston_diameter_m']), rel=1e-12))
    path, js = tmp_path / 'sim9.yaml', tmp_path / 's.json'
    path.write_text(yaml.safe_dump(table))
    assert sweep_cli.main(['--table', str(path), '--reading', 'as-computed', '--jobs', '1',
                           '--json', str(js), '--quiet']) == 0
    data = json.loads(js.read_text())
    assert data['reading'] == 'as-computed' and data['model'] == 'full'
    [row] = data['designs']
    assert row['name'] == 'simulation 9' and row['reading'] == 'as-computed'
    budget = row['energy_budget']
    assert abs(budget['closure_pct']) < 0.5 and budget['as_computed_slip_j'] < 0.0
    assert row['lower_bound_j'] == budget['lower_bound_j']
    # the same crimp as paper's recommended as-computed figure (crimp_twin.paper), its
    # piston diameter one rounding apart (10.287 mm * 1e-3 against 10.287e-3 m: 8e-10 of
    # the energy)
    doc = read_yaml(default_params_file())
    tool = ToolParams.from_mapping(apply_overrides(
        doc, design_overrides(doc, RECOMMENDED, 'as-computed')))
    summary, _ = run_crimp(tool, CONNECTOR, slip=reading_slip(doc, 'as-computed'))
    assert row['energy_j'] == pytest.approx(summary.energy_j, rel=1e-8)
    assert row['crimp_time_s'] == pytest.approx(summary.crimp_time_s, rel=1e-9)
    assert budget['lower_bound_j'] == pytest.approx(summary.energy_budget['lower_bound_j'])


def test_sweep_grid_with_one_failing_design(capsys):
    # an efficiency of 1.5 is refused by the parameter checks: that design fails
    rc = sweep_cli.main(['--grid', 'gear.efficiency=0.96,1.5', '--jobs', '2',
                         '--json', '-', '--set', 'solver.time_limit_s=2.0'])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1
    assert [r['error'] is None for r in out['designs']] == [True, False]
    assert 'gear.efficiency' in out['designs'][1]['error']


@pytest.mark.parametrize('argv,match', [
    (['--grid', 'gear.ratio'], 'expected KEY=V1,V2'),
    (['--grid', 'gear.ratio=a,b'], 'values must be numbers'),
    (['--grid', 'gear.nope=1,2'], "unknown parameter path 'gear.nope'"),
    (['--connector', 'nope'], "unknown connector 'nope'"),
    (['--jobs', '0'], 'expected an integer >= 1'),
    # a ceiling on the work of one sweep, refused before any design is built (issue 19)
    (['--grid', 'gear.ratio=' + ','.join(str(9 + i / 1e3) for i in range(1000)),
      '--grid', 'gear.efficiency=' + ','.join(str(0.9 + i / 1e5) for i in range(1000))],
     '--grid 1000 x 1000: 1000000 designs, more than the 10000 a sweep allows'),
])
def test_sweep_user_errors(argv, match, capsys):
    assert sweep_cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1


def test_python_dash_m_entry_point():
    env = dict(os.environ, PYTHONPATH=REPO)
    out = subprocess.run([sys.executable, '-m', 'crimp_twin', 'crimp', '--connector', 'x'],
                         env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 2 and "unknown connector 'x'" in out.stderr
    out = subprocess.run([sys.executable, '-m', 'crimp_twin', 'bogus'], env=env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2


def test_help_lists_every_verb_with_a_line_and_version():
    env = dict(os.environ, PYTHONPATH=REPO)
    out = subprocess.run([sys.executable, '-m', 'crimp_twin', '--help'], env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0
    from crimp_twin.cli import COMMANDS
    listed = {line.split()[0]: line for line in out.stdout.splitlines()
              if line.startswith('  ') and line.split()}
    assert set(listed) == set(COMMANDS)
    assert all(len(line.split()) > 3 for line in listed.values())
    out = subprocess.run([sys.executable, '-m', 'crimp_twin', '--version'], env=env,
                         capture_output=True, text=True, timeout=120)
    import crimp_twin
    assert out.returncode == 0 and out.stdout.split()[-1] == crimp_twin.__version__


NO_RCLPY = """
import sys

class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] == 'rclpy':
            raise ImportError('No module named %r' % name)
        return None

sys.meta_path.insert(0, Block())
from crimp_twin.__main__ import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize('verb', ['sim', 'operator'])
def test_ros_verbs_without_rclpy_say_so_in_one_line(verb):
    env = dict(os.environ, PYTHONPATH=REPO)
    out = subprocess.run([sys.executable, '-c', NO_RCLPY, verb], env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.count('\n') == 1 and 'rclpy' in out.stderr
    assert 'Traceback' not in out.stderr


def test_validate_help_shows_percent_signs_once():
    env = dict(os.environ, PYTHONPATH=REPO)
    out = subprocess.run([sys.executable, '-m', 'crimp_twin', 'validate', '--help'], env=env,
                         capture_output=True, text=True, timeout=120)
    text = ' '.join(out.stdout.split())
    assert out.returncode == 0 and '%%' not in text and 'max % error' in text
