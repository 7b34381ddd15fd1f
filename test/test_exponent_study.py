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
scripts/exponent_study.py: what makes its fits and its design studies stale.

The fits replay at a solver tolerance of at most FIT_TOLERANCE, the design studies at the
file's own: a looser solver tolerance leaves the fits current and the studies stale.  No
fit and no crimp runs here.
"""

import json

from crimp_twin.bag.fit import FIT_TOLERANCE
from crimp_twin.config import apply_overrides, read_yaml
from helpers import script_module
import pytest

study = script_module('exponent_study')
DOC = read_yaml(study.calibrate.PARAMS_FILE)


def at_tolerance(tol, doc=DOC):
    return apply_overrides(doc, [('solver.rtol', tol), ('solver.atol_scale', tol)])


def test_the_fit_digest_sees_the_tolerance_only_below_the_fits_cap():
    at_cap = study.fit_digest(at_tolerance(FIT_TOLERANCE))
    for looser in (2.0 * FIT_TOLERANCE, 10.0 * FIT_TOLERANCE):
        assert study.fit_digest(at_tolerance(looser)) == at_cap
        assert study.params_digest(at_tolerance(looser)) != study.params_digest(
            at_tolerance(FIT_TOLERANCE))
    assert study.fit_digest(at_tolerance(0.5 * FIT_TOLERANCE)) != at_cap
    for key, value in (('solver.max_step_s', 5e-4), ('pump.eccentric_m', 1.1e-3),
                       (study.EXPONENT_KEY, 1.5)):
        assert study.fit_digest(apply_overrides(DOC, [(key, value)])) != study.fit_digest(DOC)


def test_the_committed_fits_are_of_the_packaged_parameter_file():
    record = study._load()
    assert record.get('params_sha256') == study.fit_digest(DOC), (
        'docs/exponent_study.json is stale: python scripts/exponent_study.py --stage fit')
    assert sorted(record['fits'], key=float) == ['%g' % n for n in study.EXPONENTS]


@pytest.fixture
def fake_study(tmp_path, monkeypatch):
    """STUDY_OUT in tmp_path, a design study that only counts its calls."""
    calls = []
    monkeypatch.setattr(study, 'STUDY_OUT', str(tmp_path / 'designs.json'))
    monkeypatch.setattr(study, 'design_study',
                        lambda doc, *, jobs: calls.append(doc) or {'energy_j': len(calls)})
    record = {'params_sha256': study.fit_digest(DOC),
              'fits': {'2': {'overrides': {study.EXPONENT_KEY: 2.0}}}}
    return record, calls


def test_a_study_of_another_solver_tolerance_is_redone_and_a_current_one_kept(fake_study):
    record, calls = fake_study
    doc = at_tolerance(2.0 * FIT_TOLERANCE)
    old = {'params_sha256': study.params_digest(at_tolerance(FIT_TOLERANCE)),
           'study': {'2': {'overrides': {study.EXPONENT_KEY: 2.0}, 'energy_j': 0}}}
    with open(study.STUDY_OUT, 'w', encoding='utf-8') as fh:
        json.dump(old, fh)
    assert study.fit_digest(doc) == record['params_sha256']
    assert [p for p, _ in study.stale(record, doc)] == [study.STUDY_OUT]

    study.run_study(record, doc, jobs=1)
    assert len(calls) == 1 and calls[0]['solver']['rtol']['value'] == 2.0 * FIT_TOLERANCE
    with open(study.STUDY_OUT, encoding='utf-8') as fh:
        written = json.load(fh)
    assert written['params_sha256'] == study.params_digest(doc)
    assert written['fits_sha256'] == record['params_sha256']
    assert written['study']['2']['energy_j'] == 1
    assert study.stale(record, doc) == []

    study.run_study(record, doc, jobs=1)
    assert len(calls) == 1


def test_the_study_refuses_fits_of_another_file(fake_study):
    record, calls = fake_study
    with pytest.raises(SystemExit, match='fits are of another parameter file'):
        study.run_study(record, apply_overrides(DOC, [('pump.eccentric_m', 1.1e-3)]), jobs=1)
    assert calls == []
