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
``calibrate BAG``: known perturbations recovered from recordings, bad input refused.

The recordings follow scripts/make_reference_bag.py (a tight-tolerance solve through the
emulated instruments) from tools with one known perturbation each, cut 4 s after the
press to keep the fits small; the fit of four parameters together on whole crimps, and
its timing, are in bench/calibrate_bench.py.
"""

import json
import os

from crimp_twin.calibration import autocorrelation_time
from crimp_twin.cli import calibrate, validate
from crimp_twin.config import (bounded_parameters, default_params_file, load_tool,
                               read_yaml)
from crimp_twin.config import DEFAULT_CONNECTOR as C
from helpers import script_module, wait_for
import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
BASE = {k: v[0] for k, v in bounded_parameters(read_yaml(default_params_file())).items()}
DURATION_S = 4.0
# the seal friction and the resistance act with the pressure (the load torque): they need
# the whole crimp to 690 bar
DURATIONS = {'seal_friction': None, 'resistance': None}
PERTURBED = {
    'resistance': ('motor.resistance_ohm', BASE['motor.resistance_ohm'] * 1.2),
    'eccentric': ('pump.eccentric_m', BASE['pump.eccentric_m'] * 0.95),
    'seal_friction': ('pump.seal_pressure_friction_per_circumference_m',
                      BASE['pump.seal_pressure_friction_per_circumference_m'] * 1.3),
    'contact': ('connectors.%s.contact_position_m' % C,
                BASE['connectors.%s.contact_position_m' % C] + 1e-3),
}
# How close the fitted value must come.  The seal friction acts through the energy of the
# whole crimp, whose cost against it is a sawtooth of pump-stroke teeth about 4.5 % of its
# range (7 % of this value) wide (crimp_twin.bag.fit.JACOBIAN_STEP): within half a tooth.
RECOVERED_REL = {'seal_friction': 0.04}


def _recipe():
    return script_module('make_reference_bag')


@pytest.fixture(scope='module')
def recipe():
    return _recipe()


@pytest.fixture(scope='module')
def bags(tmp_path_factory, recipe):
    """One short recording per perturbation, made once."""
    out = tmp_path_factory.mktemp('truth')
    return {name: recipe.record(str(out / name), [pert],
                                duration_s=DURATIONS.get(name, DURATION_S))
            for name, pert in PERTURBED.items()}


def run(capsys, *argv):
    rc = calibrate.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def result(out):
    with open(os.path.join(str(out), 'calibration.json'), encoding='utf-8') as fh:
        return json.load(fh)


@pytest.mark.parametrize('name', sorted(PERTURBED))
def test_a_known_perturbation_is_recovered_with_an_interval_covering_it(
        name, bags, tmp_path, capsys):
    key, truth = PERTURBED[name]
    rc, out, err = run(capsys, bags[name], '--out', tmp_path, '--fit', key, '--quiet')
    assert rc in (0, 1), err
    doc = result(tmp_path)
    p = doc['parameters'][key]
    assert p['value'] == pytest.approx(truth, rel=RECOVERED_REL.get(name, 0.02)), p
    assert p['ci95'][0] <= truth <= p['ci95'][1], p
    assert not p['at_bound'] and p['pinned_by_data']
    assert doc['improved'] and doc['cost_after'] < 0.5 * doc['cost_before']
    # the fitted file is a complete parameter file: it loads, with the fitted value
    tool = load_tool(str(tmp_path / 'params.yaml'))
    assert tool is not None
    entry = read_yaml(str(tmp_path / 'params.yaml'))
    for part in key.split('.'):
        entry = entry[part]
    assert entry['value'] == pytest.approx(p['value'], rel=1e-5)
    assert entry['provenance'].startswith('fitted: calibrate to %s (95 %% interval'
                                          % bags[name])


def test_outputs_exit_status_and_the_validate_metrics(bags, tmp_path, capsys):
    key, truth = PERTURBED['eccentric']
    rc, out, err = run(capsys, bags['eccentric'], '--out', tmp_path / 'a', '--fit', key)
    doc = result(tmp_path / 'a')
    assert rc == 0 and doc['converged'] and doc['passed'], err
    assert 'converged, every signal within its limits' in out
    for name in ('params.yaml', 'calibration.json', 'calibration.md', 'calibration.png'):
        assert os.path.getsize(str(tmp_path / 'a' / name)) > 100
    assert set(doc['parameters'][key]) >= {'initial', 'value', 'ci95', 'at_bound'}
    before = {s['name']: s for s in doc['before'][0]['signals']}
    after = {s['name']: s for s in doc['after'][0]['signals']}
    assert after['ram_position']['max_pct'] < 0.5 * before['ram_position']['max_pct']
    assert doc['evaluations'] > 2 and doc['wall_time_s'] > 0.0
    # validate agrees with the fitted file
    rc, _, err = run_validate(capsys, bags['eccentric'], '--params',
                              tmp_path / 'a' / 'params.yaml', '--quiet')
    assert rc == 0, err
    # a limit no fit can meet: the fit is done, the limit exceeded, exit 1
    rc, out, _ = run(capsys, bags['eccentric'], '--out', tmp_path / 'b', '--fit', key,
                     '--max-pct', 'ram_position=0.01')
    assert rc == 1 and not result(tmp_path / 'b')['passed']
    assert 'a validate limit is still exceeded: ram_position' in out


def run_validate(capsys, *argv):
    rc = validate.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_a_parameter_pushed_to_its_bound_is_reported(bags, tmp_path, capsys):
    import yaml
    key, truth = PERTURBED['eccentric']
    # the lower bound raised to halfway between the truth and the packaged value: the fit
    # that the recording pulls below it ends on it
    doc = read_yaml(default_params_file())
    entry = doc['pump']['eccentric_m']
    low = 0.5 * (truth + entry['value'])
    assert entry['bounds'][0] < truth < low < entry['bounds'][1]
    entry['bounds'] = [low, entry['bounds'][1]]
    params = tmp_path / 'narrow.yaml'
    params.write_text(yaml.safe_dump(doc), encoding='utf-8')
    rc, out, _ = run(capsys, bags['eccentric'], '--out', tmp_path, '--fit', key, '--params',
                     params, '--max-evals', '6')
    p = result(tmp_path)['parameters'][key]
    assert rc == 1
    assert p['at_bound'] and p['value'] == pytest.approx(low, rel=1e-3)
    assert 'at a bound' in out and key in out


def test_noise_robustness(recipe, tmp_path, capsys):
    # three times the instruments' noise, another seed: still within 2 %, interval covers
    keys = [PERTURBED['eccentric'], PERTURBED['contact']]
    bag = recipe.record(str(tmp_path / 'noisy'), keys, duration_s=DURATION_S, noise=3.0,
                        seed=7)
    argv = [bag, '--out', tmp_path / 'o', '--quiet']
    for key, _ in keys:
        argv += ['--fit', key]
    rc, _, err = run(capsys, *argv)
    assert rc in (0, 1), err
    params = result(tmp_path / 'o')['parameters']
    for key, truth in keys:
        assert params[key]['value'] == pytest.approx(truth, rel=0.02), key
        assert params[key]['ci95'][0] <= truth <= params[key]['ci95'][1], key


def test_two_bags_fit_one_parameter_set(recipe, tmp_path, capsys):
    # two voltages, one tool: eccentric and connector contact fitted to both together
    truths = [PERTURBED['eccentric'], PERTURBED['contact']]
    paths = [recipe.record(str(tmp_path / ('v%d' % v)), truths, voltage_v=float(v),
                           duration_s=3.0) for v in (16, 20)]
    argv = [*paths, '--out', tmp_path / 'o', '--quiet']
    for key, _ in truths:
        argv += ['--fit', key]
    rc, _, err = run(capsys, *argv)
    assert rc in (0, 1), err
    doc = result(tmp_path / 'o')
    assert [a['bag'] for a in doc['after']] == paths
    assert set(doc['fit_error_after']) == set(paths)
    for key, truth in truths:
        p = doc['parameters'][key]
        assert p['value'] == pytest.approx(truth, rel=0.02), key
        assert p['ci95'][0] <= truth <= p['ci95'][1], key
    entry = read_yaml(str(tmp_path / 'o' / 'params.yaml'))['pump']['eccentric_m']
    assert paths[0] in entry['provenance'] and paths[1] in entry['provenance']


def test_connector_shorthand_and_default_set():
    from crimp_twin.bag import fit as bag_fit
    assert bag_fit.expand_keys(['connector'], ['a', 'b']) == [
        'connectors.a.contact_position_m', 'connectors.b.contact_position_m',
        'connectors.a.travel_to_rated_m', 'connectors.b.travel_to_rated_m',
        'connectors.a.exponent', 'connectors.b.exponent']
    keys = bag_fit.expand_keys(bag_fit.DEFAULT_FIT, [C])
    assert set(keys) <= set(BASE) and len(keys) == len(bag_fit.DEFAULT_FIT)
    assert bag_fit.ties_for(['motor.back_emf_v_s_per_rad']) == bag_fit.TIES


def test_autocorrelation_time():
    rng = np.random.default_rng(1)
    white = rng.normal(size=4000)
    assert autocorrelation_time(white) < 3.0
    smooth = np.convolve(white, np.ones(50) / 50, mode='same')
    assert autocorrelation_time(smooth) > 40.0
    walk = np.cumsum(white)
    assert autocorrelation_time(walk) > 200.0


# -- unusable input: the same one-line errors as validate, exit 2 ---------------------------

def _bad_cases(tmp_path, tool, short_run):
    import shutil
    from test_validate import custom_bag, DATA
    from crimp_twin.bag.writer import write_result_bag
    cases = {
        'missing topic': [custom_bag(tmp_path / 'm', tool, short_run,
                                     topics=['battery_voltage', 'ram'])],
        'mapped topic missing': [os.path.join(DATA, 'twin_jazzy'), '--map', 'ram=/tool/ram'],
        'wrong type': [custom_bag(tmp_path / 'w', tool, short_run,
                                  topics=['trigger', 'battery_voltage', 'motor_current'],
                                  names={'motor_current': '/ram'}), '--map', 'ram=/ram'],
        'empty': [custom_bag(tmp_path / 'e', tool, short_run, write=False)],
        'no such bag': [str(tmp_path / 'nope')],
        'backwards': [custom_bag(tmp_path / 'b', tool, short_run, backwards_at=500)],
        'all nan': [custom_bag(tmp_path / 'n', tool, short_run, all_nan=True)],
        'unknown connector': [os.path.join(DATA, 'twin_jazzy'), '--connector', 'nope'],
        'unknown signal limit': [os.path.join(DATA, 'twin_jazzy'), '--max-pct', 'x=1'],
        'bad map key': [os.path.join(DATA, 'twin_jazzy'), '--map', 'nope=/x'],
        'bad override': [os.path.join(DATA, 'twin_jazzy'), '--set', 'gear.nope=1'],
        'bad unit': [os.path.join(DATA, 'twin_jazzy'), '--unit', 'ram=furlong'],
        'missing map file': [os.path.join(DATA, 'twin_jazzy'), '--map-file',
                             str(tmp_path / 'nope.yaml')],
        'missing joint': [os.path.join(DATA, 'twin_jazzy'), '--joint', 'ram=nope_joint'],
    }
    for storage, ext in (('mcap', 'mcap'), ('sqlite3', 'db3')):
        path = write_result_bag(short_run, tool, str(tmp_path / ('t' + storage)),
                                storage=storage)
        name = os.path.join(path, 't%s.%s' % (storage, ext))
        with open(name, 'r+b') as fh:
            fh.truncate(os.path.getsize(name) // 2)
        cases['truncated ' + storage] = [path]
    junk = tmp_path / 'junk'
    shutil.copytree(os.path.join(DATA, 'twin_jazzy'), str(junk))
    (junk / 'twin_jazzy.mcap').write_bytes(b'\x89MCAP0\r\n' + b'\x00' * 100)
    cases['garbage'] = [str(junk)]
    from crimp_twin.bag.writer import BagRecorder, result_outputs
    never = str(tmp_path / 'never')
    rec = BagRecorder(never, topics=['trigger', 'battery_voltage', 'ram'])
    with rec:
        rec.write_inputs(0.0, trigger=False, voltage_v=18.0)
        rec.write_outputs(0.0, result_outputs(short_run, 0))
        rec.write_outputs(0.5, result_outputs(short_run, 1))
    cases['never pressed'] = [never]
    fast = str(tmp_path / 'fast')
    rec = BagRecorder(fast, topics=['trigger', 'battery_voltage', 'ram'],
                      metadata={'real_time_factor': '2'})
    with rec:
        rec.write_inputs(0.0, trigger=False, voltage_v=18.0)
        rec.write_inputs(0.1, trigger=True)
        rec.write_outputs(0.2, result_outputs(short_run, 200))
    cases['real time factor'] = [fast]
    return cases


def test_every_bad_input_validate_refuses_is_refused_alike(tmp_path, tool, short_run, capsys):
    cases = _bad_cases(tmp_path, tool, short_run)
    for name, argv in cases.items():
        rc_v, _, err_v = run_validate(capsys, *argv)
        rc_c, _, err_c = run(capsys, *argv, '--out', tmp_path / 'out')
        assert rc_v == 2, (name, err_v)
        assert rc_c == 2, (name, err_c)
        lines = err_c.strip().splitlines()
        assert len(lines) == 1 and 'Traceback' not in err_c, (name, err_c)
        assert lines[0].replace('calibrate: ', 'validate: ', 1) == err_v.strip(), name
    assert not os.path.exists(str(tmp_path / 'out' / 'params.yaml'))


@pytest.mark.parametrize('argv, words', [
    (['--fit', 'gear.ratio'], 'declares no bounds'),
    (['--fit', 'pump.nope_m'], 'declares no bounds'),
    (['--weights', 'energy=-1'], 'expected a weight >= 0'),
    (['--weights', 'torque=1'], 'unknown signal'),
    (['--weights', 'ram_position=0', '--weights', 'cylinder_pressure=0',
      '--weights', 'energy=0', '--weights', 'pump_pressure=0',
      '--weights', 'sensor_pressure=0'], 'nothing to fit'),
    (['--connector', C, '--connector', C], 'one per bag'),
])
def test_bad_options_are_one_line_and_exit_2(argv, words, tmp_path, capsys):
    bag = os.path.join(HERE, 'data', 'twin_jazzy')
    rc, _, err = run(capsys, bag, '--out', tmp_path, *argv)
    assert rc == 2
    assert words in err and len(err.strip().splitlines()) == 1 and 'Traceback' not in err


def test_a_bag_recorded_by_the_node(tmp_path, capsys):
    # the sim node (packaged tool, cutoff at 40 bar for a short crimp) records in real
    # time: calibrate reads its bag (all its topics, its own energy) and fits it.  On a
    # loaded machine the node's ticks run late against the clock its stamps come from, so
    # the recording is a slightly slower tool: only a loose agreement is asserted.
    rclpy = pytest.importorskip('rclpy')
    from crimp_twin.node.sim_node import COMMAND_QOS, running
    from rclpy.parameter import Parameter
    from std_msgs.msg import Bool
    bag = str(tmp_path / 'node')
    with running(namespace='/', parameter_overrides=[
            Parameter('battery_source', value='ideal'),   # calibrate's model: the ideal source
            Parameter('cutoff_pressure_bar', value=40.0),
            Parameter('publish_rate_hz', value=200.0),
            Parameter('record_bag', value=bag)]) as node:
        probe = rclpy.create_node('calibrate_probe', context=node.context)
        try:
            pub = probe.create_publisher(Bool, 'trigger', COMMAND_QOS)
            wait_for(lambda: pub.get_subscription_count() > 0, 'the twin on /trigger')
            # the model at rest for 0.3 s (recorded before the press), then pressed
            t0 = node.stepper.t
            wait_for(lambda: node.stepper.t > t0 + 0.3, '0.3 s of the model at rest')
            pub.publish(Bool(data=True))
            wait_for(lambda: node.outputs['trigger'], 'the twin to take the press')
            wait_for(lambda: node.crimps, 'the cutoff', timeout=60.0)
            # the cutoff held for 0.3 s, then released; 0.3 s of the release recorded
            t_cut = node.stepper.t
            wait_for(lambda: node.stepper.t > t_cut + 0.3, '0.3 s of the model at cutoff')
            pub.publish(Bool(data=False))
            wait_for(lambda: not node.outputs['trigger'], 'the twin to take the release')
            t_off = node.stepper.t
            wait_for(lambda: node.stepper.t > t_off + 0.3, '0.3 s of the model released')
        finally:
            probe.destroy_node()
    key, truth = 'pump.eccentric_m', BASE['pump.eccentric_m']
    rc, _, err = run(capsys, bag, '--out', tmp_path / 'o', '--fit', key, '--set',
                     'electronics.cutoff_pressure_pa=4e6', '--quiet')
    assert rc in (0, 1), err
    doc = result(tmp_path / 'o')
    p = doc['parameters'][key]
    assert p['value'] == pytest.approx(truth, rel=0.1), p
    assert p['ci95'][0] <= p['value'] <= p['ci95'][1] and not p['at_bound']
    assert os.path.getsize(str(tmp_path / 'o' / 'params.yaml')) > 1000
    names = {s['name'] for s in doc['after'][0]['signals']}
    assert {'ram_position', 'cylinder_pressure', 'energy'} <= names
    energy = [s for s in doc['after'][0]['signals'] if s['name'] == 'energy'][0]
    assert not energy['derived']  # the node records its energy
