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

"""Bounded calibration: declared bounds, recovery of a known parameter, bounds never left."""

import copy
import functools

from crimp_twin.calibration import fit, free_parameters, Problem
from crimp_twin.config import (apply_overrides, bounded_parameters, default_params_file,
                               read_yaml)
from crimp_twin.model import rigs
from crimp_twin.model.params import ParamError, ToolParams
import pytest

DOC = read_yaml(default_params_file())
KEY = 'pump.eccentric_m'


def _torque(doc):
    tool = ToolParams.from_mapping(doc)
    return rigs.pump_closed(tool, 140e5, cam_speed_rad_s=40.0, settle_rev=1,
                            measure_rev=1).summary['cam_torque_pp_nm']


@functools.lru_cache(maxsize=None)
def truth():
    """Return the closed-volume torque at e = 2.4 mm (a rig run: on first use, not import)."""
    return _torque(apply_overrides(DOC, [(KEY, 2.4e-3)]))


def torque_residual(doc):
    """Residual of the closed-volume torque against the twin's own value at e = 2.4 mm."""
    t = _torque(doc)
    return [(t - truth()) / (0.01 * truth())], {'torque': t}


def far_residual(doc):
    """Return the residual of a target no eccentric inside the bounds can meet."""
    t = _torque(doc)
    return [(t - 0.5 * truth()) / (0.01 * truth())], {'torque': t}


def test_every_fitted_entry_declares_bounds_and_lies_within_them():
    declared = bounded_parameters(DOC)
    assert KEY in declared and 'motor.resistance_ohm' in declared
    for key, (value, lo, hi, basis) in declared.items():
        assert lo <= value <= hi, key
        assert len(basis) > 20, key

    def walk(node, path):
        if isinstance(node, dict) and 'provenance' in node:
            if str(node['provenance']).startswith('fitted'):
                assert path in declared, path
            return
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, '%s.%s' % (path, k) if path else k)
    walk(DOC, '')


@pytest.mark.parametrize('entry,match', [
    ({'bounds': [0.0, 1.0]}, 'bounds and basis come together'),
    ({'basis': 'because'}, 'bounds and basis come together'),
    ({'bounds': [1.0, 0.0], 'basis': 'because'}, 'finite lo < hi'),
    ({'bounds': [0.0, 'x'], 'basis': 'because'}, 'finite lo < hi'),
    ({'bounds': [0.0, 1.0], 'basis': ''}, 'why the bounds are plausible'),
    ({'bounds': [0.0, 1.0], 'basis': 'b', 'extra': 1}, "unknown field 'extra'"),
])
def test_malformed_bounds_are_refused(entry, match):
    doc = copy.deepcopy(DOC)
    doc['gear']['ratio'].update(entry)
    with pytest.raises(ParamError, match=match):
        ToolParams.from_mapping(doc)


def test_a_parameter_without_bounds_cannot_be_fitted():
    with pytest.raises(ParamError, match='declares no bounds'):
        free_parameters(DOC, ['gear.ratio'])


def test_fit_recovers_a_known_eccentric_with_an_interval_covering_it():
    prob = Problem(doc=DOC, free=tuple(free_parameters(DOC, [KEY])),
                   residual_fn=torque_residual, residual_names=('torque',),
                   prior_weight=0.01)
    res = fit(prob, jobs=2, max_nfev=15)
    table = res.parameter_table()[KEY]
    assert table['value'] == pytest.approx(2.4e-3, rel=0.01)
    assert table['ci95'][0] <= 2.4e-3 <= table['ci95'][1]
    assert not table['at_bound'] and table['pinned_by_data']
    assert abs(res.residuals[0]) < abs(res.start_residuals[0])


def test_fit_never_leaves_the_declared_bounds():
    prob = Problem(doc=DOC, free=tuple(free_parameters(DOC, [KEY])),
                   residual_fn=far_residual, residual_names=('torque',), prior_weight=0.01)
    res = fit(prob, jobs=1, max_nfev=10)
    table = res.parameter_table()[KEY]
    lo, hi = table['bounds']
    assert table['value'] == pytest.approx(lo, abs=1e-3 * (hi - lo))
    assert table['at_bound']
    assert lo <= table['ci95'][0] <= table['ci95'][1] <= hi


def test_ties_follow_their_source():
    prob = Problem(doc=DOC, free=tuple(free_parameters(DOC, ['motor.back_emf_v_s_per_rad'])),
                   residual_fn=torque_residual, residual_names=('torque',),
                   ties=(('motor.torque_constant_n_m_per_a', 'motor.back_emf_v_s_per_rad'),))
    tool = ToolParams.from_mapping(prob.document([0.01]))
    assert tool.motor.torque_constant_n_m_per_a == tool.motor.back_emf_v_s_per_rad == 0.01
