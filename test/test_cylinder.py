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

"""Cylinder and ram: static balance p A_r = spring + load (Eq. 16), end stops."""

from crimp_twin.config import DEFAULT_CONNECTOR
from crimp_twin.model import load
from crimp_twin.model.simulate import InputSchedule, simulate
from crimp_twin.model.states import P, S, Y
from helpers import packed, tool
import pytest


def test_ram_static_balance_after_the_motor_stops():
    t = tool()
    res = simulate(t, DEFAULT_CONNECTOR, InputSchedule.constant(trigger=True), 20.0,
                   stop_after_cutoff=0.0, cutoff_pressure_pa=400e5)
    hold = simulate(t, DEFAULT_CONNECTOR, InputSchedule.constant(trigger=False), 0.5,
                    x0=res.final_state)
    prm = packed()
    x = hold.final_state
    assert abs(x[S.V_RAM]) < 1e-5
    spring = prm[P.K_R] * (x[S.X_RAM] + prm[P.X_RO])
    f_app, _ = load.application_force(x[S.X_RAM], prm)
    assert x[S.P_CYL] * prm[P.A_R] == pytest.approx(spring + f_app, rel=1e-4)
    assert hold.y[-1, Y.RAM_FORCE] == pytest.approx(f_app)


def test_no_load_advance_stops_at_the_stroke_end():
    t = tool()
    res = simulate(t, 'no_load', InputSchedule.constant(trigger=True), 20.0,
                   stop_after_cutoff=0.05)
    prm = packed(connector='no_load')
    assert res.cutoff_time_s == res.cutoff_time_s  # it cut off (not NaN)
    assert res.x[-1, S.X_RAM] == pytest.approx(prm[P.STROKE], abs=1e-4)
    # during free travel the cylinder pressure only carries the return spring
    mid = res.x[:, S.X_RAM] < 0.5 * prm[P.STROKE]
    spring_p = prm[P.K_R] * (prm[P.STROKE] + prm[P.X_RO]) / prm[P.A_R]
    assert res.x[mid, S.P_CYL].max() < 1.5 * spring_p + 2e5
