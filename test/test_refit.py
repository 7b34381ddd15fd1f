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
The calibration with the pack in the loop (issue 30, item 3), in short.

The refit itself is long (``make refit-pack``); here: Problem passes its battery on, the
refitted file reproduces the residuals its record holds (one model run of each figure),
the file differs from the packaged one only where the refit moved it, every row is as
close to the paper as today or says why, and the generated block of docs/calibration.md
renders docs/refit.json, whose figures agree with the two records.
"""

import json
import os

from crimp_twin.calibration import fit, fit_no_worse, FreeParameter, objective, Problem
from crimp_twin.config import bounded_parameters, load_tool, pack_calibration_file, read_yaml
from crimp_twin.model.params import ParamError
from crimp_twin.paper import CALIBRATION_KEYS, calibration_residuals
from helpers import script_module
import numpy as np
import pytest

calibrate = script_module('calibrate')
study = script_module('refit_study')


def _record(path):
    with open(path, encoding='utf-8') as fh:
        return json.load(fh)


def _leaves(doc, prefix=''):
    """Every entry of a parameter document by its dotted key."""
    out = {}
    for key, val in doc.items():
        dotted = prefix + key
        if isinstance(val, dict) and 'value' in val:
            out[dotted] = val
        elif isinstance(val, dict):
            out.update(_leaves(val, dotted + '.'))
        else:
            out[dotted] = val
    return out


def test_a_problem_passes_its_battery_to_the_residuals():
    seen = []

    def with_battery(doc, battery=None):
        seen.append(battery)
        return [doc['a']['value'] - 1.0], {}

    def ideal_only(doc):
        return [doc['a']['value'] - 1.0], {}

    doc = {'a': {'value': 0.5, 'unit': '1', 'provenance': 'assumed: x'}}
    free = (FreeParameter('a', 0.5, 0.0, 2.0, 'test'),)
    marker = object()
    r, _ = Problem(doc, free, with_battery, ('a',), battery=marker).evaluate_z([0.75])
    assert seen == [marker] and r[0] == pytest.approx(0.5)
    r, info = Problem(doc, free, ideal_only, ('a',)).evaluate_z([0.25])
    assert 'error' not in info and r[0] == pytest.approx(-0.5)


def test_fit_no_worse_keeps_every_row_as_close_as_today():
    """A toy: the plain fit buys row 1 with row 2; the constrained fit stops where row 2 ends."""
    def residuals(doc):
        a = doc['a']['value']
        return [10.0 * (a - 1.5), a - 0.5], {}

    doc = {'a': {'value': 0.5, 'unit': '1', 'provenance': 'assumed: x'}}
    prob = Problem(doc, (FreeParameter('a', 0.5, 0.0, 2.0, 'test'),), residuals, ('r1', 'r2'))
    today = [-5.0, 0.7]                      # |r1| <= 5: a >= 1;  |r2| <= 0.7: a <= 1.2
    plain = fit(prob, max_nfev=50)
    assert plain.values[0] > 1.3             # row 2 farther than today
    held = fit_no_worse(prob, today, max_iter=50)
    assert held.converged, held.status
    assert 1.0 - 2e-3 <= held.values[0] <= 1.2 + 2e-3
    assert held.values[0] == pytest.approx(1.2, abs=5e-3)   # as far as row 2 allows


def test_calibrate_refuses_a_pack_without_a_calibration_in_one_line(capsys):
    with pytest.raises(SystemExit) as exc:
        calibrate.main(['--battery', 'xc9.9'])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and '--battery' in err[0] and 'cp2.0' in err[0]
    with pytest.raises(ParamError, match='no tool file'):
        pack_calibration_file('xc9.9')


def test_the_pack_calibration_loads_and_reproduces_its_record():
    """One run of each figure: the file as written gives the residuals of its record."""
    rec = _record(calibrate.PACK_RECORD)
    path = calibrate.pack_params_file('cp2.0')
    assert os.path.samefile(path, pack_calibration_file('cp2.0'))
    load_tool(path)                          # loads as every tool file does
    battery = calibrate.paper_pack('cp2.0')
    assert battery.state == battery.paper_state
    assert rec['battery']['soc'] == list(battery.state.soc)
    r, _ = calibration_residuals(read_yaml(path), battery=battery)
    check = [rec['residuals_final_check'][k] for k in CALIBRATION_KEYS]
    np.testing.assert_allclose(r, check, rtol=1e-9, atol=1e-9)
    # the file holds the fit to six digits: the fit's own residuals within a hundredth
    np.testing.assert_allclose(r, [rec['residuals'][k] for k in CALIBRATION_KEYS], atol=0.01)


def test_the_pack_file_is_the_packaged_one_but_where_the_refit_moved_it():
    packaged = _leaves(read_yaml(calibrate.PARAMS_FILE))
    refit = _leaves(read_yaml(calibrate.pack_params_file('cp2.0')))
    assert set(packaged) == set(refit)
    moved = set(calibrate.FIT_PACK) | {k for k, _ in calibrate.TIES}
    for key, entry in packaged.items():
        if key in moved:
            assert refit[key]['provenance'].startswith(('fitted: scripts/calibrate.py '
                                                        '--battery cp2.0', 'derived: equal'))
        elif isinstance(entry, dict):
            assert refit[key]['value'] == entry['value'], key
    declared = bounded_parameters(read_yaml(calibrate.pack_params_file('cp2.0')))
    for key, entry in refit.items():
        if isinstance(entry, dict) and str(entry['provenance']).startswith('fitted'):
            value, lo, hi, _ = declared[key]
            assert lo <= value <= hi, key
    # the lumped resistance's bounds: the motor and drive's own plus the pack's share
    battery = calibrate.paper_pack('cp2.0')
    lo, hi = declared['motor.resistance_ohm'][1:3]
    assert (lo - battery.lumped_share_ohm(), hi - battery.lumped_share_ohm()) == \
        pytest.approx((0.03, 0.13))


def test_the_refit_block_renders_its_json_and_agrees_with_the_records():
    figs = _record(study.DOC_JSON)
    block = script_module('docblock').read_block(study.DOC_MD, study.BEGIN, study.END)
    assert block == study.doc_lines(figs)
    packaged, refit = _record(calibrate.RECORD), _record(calibrate.PACK_RECORD)
    s = figs['split']
    assert s['motor_drive_ohm'] + s['pack_ohm'] == pytest.approx(
        packaged['parameters']['motor.resistance_ohm']['value'], rel=1e-12)
    assert s['pack_ohm'] == pytest.approx(calibrate.paper_pack('cp2.0').lumped_share_ohm())
    for row in figs['refit']['rows']:
        assert row['today'] == packaged['residuals'][row['key']]
        assert row['refit'] == pytest.approx(refit['residuals_final_check'][row['key']])
        # as close to the paper as today, or the block says why not
        assert row['closer'] == (abs(row['refit']) <= abs(row['today']) + study.AS_CLOSE)
        assert row['closer'] or row['reason']
    # the objective at each optimum, recomputed from its record (data and prior rows)
    for name, rec in (('packaged', packaged), ('pack', refit)):
        z = [(v['value'] - v['bounds'][0]) / (v['bounds'][1] - v['bounds'][0])
             for v in rec['parameters'].values()]
        z0 = [(v['initial'] - v['bounds'][0]) / (v['bounds'][1] - v['bounds'][0])
              for v in rec['parameters'].values()]
        rows = np.concatenate([[rec['residuals'][k] for k in CALIBRATION_KEYS],
                               rec['prior_weight'] * (np.array(z) - np.array(z0))])
        idf = figs['identifiability'][name]
        assert idf['objective_at_optimum'] == pytest.approx(objective(rows), rel=1e-9)
        # a parameter held by its bound: the model runs into the interior cost more
        for b in idf['on_bounds']:
            if b['outward'] and b['position'] in (0.0, 1.0):
                assert b['slice'][1]['objective'] > b['slice'][0]['objective'], b['key']


def test_the_packaged_calibration_on_its_bounds_is_explained():
    """The four figures of the issue: back-EMF, air and stroke on a bound, leakage near."""
    idf = _record(study.DOC_JSON)['identifiability']['packaged']
    held = {b['key']: b for b in idf['on_bounds']}
    for key in ('motor.back_emf_v_s_per_rad', 'fluid.air_fraction', 'cylinder.stroke_m',
                'pump.leakage_conductance_per_circumference_m2_per_pa_s'):
        assert key in held and held[key]['outward'], key
        assert held[key]['pushers'], key
