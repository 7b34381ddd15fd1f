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
A reference no one here wrote: the twin's cell against PyBaMM's Thevenin model.

The twin's cell tables (OCV, R0 over SoC, R1, tau1, the Arrhenius law) are passed to
``pybamm.equivalent_circuit.Thevenin`` as a ParameterValues built on its ECM_Example set
(scripts/pack_study.py, ``pybamm_cell``), and both are driven by the same current: the
as-is crimp's pack current with the CP2.0 in the loop, and fifty such crimps with rests
on an XC5.0 (the issue's bounds: terminal voltage within 0.5 % RMS and 1 % at most, the
irreversible heat within 2 %).
"""

import os

from crimp_twin.config import load_pack, load_tool
from crimp_twin.model.crimp import run_crimp
from helpers import script_module
import numpy as np
import pytest

os.environ.setdefault('PYBAMM_DISABLE_TELEMETRY', 'true')
study = script_module('pack_study')


@pytest.fixture(scope='module')
def crimp_current():
    battery = load_pack('cp2.0')
    summary, res = run_crimp(load_tool(), study.CONNECTOR, battery=battery)
    assert summary.completed
    return battery, study.crimp_profile(res)


def _check(found):
    assert found['rms_pct'] < 0.5
    assert found['max_pct'] < 1.0
    assert abs(found['heat_pct']) < 2.0
    assert found['soc_end_twin'] == pytest.approx(found['soc_end_pybamm'], abs=1e-4)


def test_cell_against_pybamm_on_the_crimp_current(crimp_current):
    battery, (t, i) = crimp_current
    found = study.oracle(battery, t, i)
    _check(found)
    assert found['points'] > 10000     # the 1 kHz current, the pump strokes resolved


def test_cell_against_pybamm_on_fifty_crimps_with_rests(crimp_current):
    _, (t, i) = crimp_current
    full = load_pack(study.FIFTY_PACK, soc=study.FIFTY_SOC)
    t50, i50 = study.fifty_crimps(t, i)
    assert t50[-1] > 50 * study.REST_S
    found = study.oracle(full, t50, i50, study.FIFTY_DT_S)
    _check(found)
    # the discharge went a long way down the OCV curve: the oracle saw its shape
    assert found['soc_end_twin'] < study.FIFTY_SOC - 0.3
    assert np.isfinite(found['heat_twin_j']) and found['heat_twin_j'] > 0.0
