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

"""The subsystem rigs (Figs. 7-11) against analytic limits, and the rig command."""

import json
import math

from crimp_twin.cli import rig as rig_cli
from crimp_twin.model import rigs
from crimp_twin.model.bench import Bench
from crimp_twin.model.params import ParamError
from crimp_twin.model.states import N_STATES, S
from helpers import assert_jacobian_matches, packed, run_python, tool
import numpy as np
import pytest


def _steady_speed(t, volts, brake):
    m = t.motor
    k = m.torque_constant_n_m_per_a
    return (k * volts - m.resistance_ohm * brake) / (
        k * m.back_emf_v_s_per_rad + m.resistance_ohm * m.damping_n_m_s_per_rad)


@pytest.mark.parametrize('volts', [12.0, 18.0, 21.0])
def test_motor_dynamic_no_load_speed_is_the_dc_machine_limit(volts):
    t = tool()
    r = rigs.motor_dynamic(t, voltage_v=volts)
    assert r.summary['no_load_speed_rad_s'] == pytest.approx(_steady_speed(t, volts, 0.0),
                                                             rel=2e-3)
    # no load torque: the linear current model draws its offset only (Eq. 5)
    assert r.summary['no_load_current_a'] == pytest.approx(t.motor.current_offset_a, rel=3e-3)
    # first order with tau = I_m R / (K_T K_b + R c_m): 90 % at tau ln 10 (L_f is tiny)
    m = t.motor
    tau = m.inertia_kg_m2 * m.resistance_ohm / (
        m.torque_constant_n_m_per_a * m.back_emf_v_s_per_rad
        + m.resistance_ohm * m.damping_n_m_s_per_rad)
    assert r.summary['time_to_90pct_speed_s'] == pytest.approx(tau * math.log(10.0), rel=0.03)


def test_motor_braking_stops_much_faster_than_coasting():
    t = tool()
    brake = rigs.motor_dynamic(t).summary['stop_time_s']
    coast = rigs.motor_dynamic(t, coast=True).summary['stop_time_s']
    m = t.motor
    # coasting against bearing drag alone: omega falls as exp(-c_m t / I_m)
    assert coast == pytest.approx(m.inertia_kg_m2 / m.damping_n_m_s_per_rad * math.log(100.0),
                                  rel=0.02)
    assert 0.0 < brake < 0.05 * coast


def test_motor_static_rows_follow_the_speed_torque_line():
    t = tool()
    torques = [0.0, 0.1, 0.3]
    r = rigs.motor_static(t, torques, voltage_v=18.0)
    m = t.motor
    for q, row in zip(torques, r.rows):
        assert row['torque_nm'] == q
        w = _steady_speed(t, 18.0, q)
        assert row['speed_rad_s'] == pytest.approx(w, rel=2e-3)
        assert row['current_linear_a'] == pytest.approx(
            m.current_slope_a_per_n_m * q + m.current_offset_a, rel=3e-3)
        assert row['current_dynamic_a'] == pytest.approx(
            (q + m.damping_n_m_s_per_rad * w) / m.torque_constant_n_m_per_a, rel=5e-3)


@pytest.mark.parametrize('bar', [140.0, 420.0])
def test_pump_closed_torque_and_ripple_at_low_cam_speed(bar):
    # no leakage past the piston: at 5 rad/s it would drain the test volume by about a
    # swept volume per revolution, which the small-signal ripple estimate leaves out
    t = tool('pump.leakage_conductance_per_circumference_m2_per_pa_s=0')
    r = rigs.pump_closed(t, bar * 1e5, cam_speed_rad_s=5.0, settle_rev=1, measure_rev=1)
    s = r.summary
    assert s['cam_speed_rad_s'] == pytest.approx(5.0, rel=1e-3)
    p_mean = s['mean_pressure_bar'] * 1e5
    # quasi-static Eq. 10: T_s = e sin(theta) (A_p p + F_seal sign(xdot_p)): the peak is
    # e (A_p p + F_seal), the trough -e (A_p p - F_seal), so peak to peak 2 e A_p p
    pu = t.pump
    e_ap_p = pu.eccentric_m * pu.piston_area_m2 * p_mean
    f_seal = pu.seal_coulomb_friction_n + pu.seal_pressure_friction_m2 * p_mean
    assert s['cam_torque_peak_nm'] == pytest.approx(e_ap_p + pu.eccentric_m * f_seal,
                                                    rel=0.03)
    assert s['cam_torque_pp_nm'] == pytest.approx(2.0 * e_ap_p, rel=0.03)
    # closed volume: ripple = beta(p) A_p 2e / V (Eqs. 1, 11)
    assert s['pressure_ripple_bar'] * 1e5 == pytest.approx(
        rigs.expected_closed_volume_ripple(t, p_mean), rel=0.03)


def test_pump_closed_ripple_scales_inversely_with_the_test_volume():
    t = tool()
    small = rigs.pump_closed(t, 140e5, cam_speed_rad_s=20.0, test_volume_m3=1e-4,
                             settle_rev=1, measure_rev=1).summary
    big = rigs.pump_closed(t, 140e5, cam_speed_rad_s=20.0, test_volume_m3=4e-4,
                           settle_rev=1, measure_rev=1).summary
    v0 = t.pump.dead_volume_m3 + 0.5 * rigs.displacement_m3(t)
    assert small['pressure_ripple_bar'] / big['pressure_ripple_bar'] == pytest.approx(
        (4e-4 + v0) / (1e-4 + v0), rel=0.05)


def test_pump_open_at_zero_load_delivers_the_displacement():
    # the limit of an incompressible oil: with entrained air the chamber must first be
    # compressed from the inlet's to the outlet's cracking pressure (a few % at 1 bar)
    t = tool('fluid.air_fraction=0')
    r = rigs.pump_open(t, [0.0], cam_speed_rad_s=50.0, settle_rev=1, measure_rev=2)
    row = r.rows[0]
    assert row['cam_speed_rad_s'] == pytest.approx(50.0, rel=1e-3)
    geometric = rigs.displacement_m3(t) * 50.0 / (2.0 * math.pi)
    assert row['flow_m3_s'] == pytest.approx(geometric, rel=0.01)
    assert 0.99 <= row['volumetric_efficiency'] <= 1.0 + 1e-6
    with_air = rigs.pump_open(tool(), [0.0], cam_speed_rad_s=50.0, settle_rev=1,
                              measure_rev=2).rows[0]
    assert 0.9 < with_air['volumetric_efficiency'] < row['volumetric_efficiency']


def test_pump_open_flow_falls_with_load_pressure():
    t = tool()
    r = rigs.pump_open(t, [0.0, 300e5, 690e5])
    flows = [row['flow_m3_s'] for row in r.rows]
    eff = [row['volumetric_efficiency'] for row in r.rows]
    assert flows[0] > flows[1] > flows[2] > 0.0
    assert eff[0] > eff[1] > eff[2]
    assert all(0.0 < e <= 1.0 for e in eff)


def test_cylinder_free_speed_is_flow_over_ram_area():
    t = tool()
    r = rigs.cylinder(t)
    s = r.summary
    assert s['completed']
    assert s['free_speed_m_s'] == pytest.approx(s['free_speed_flow_m_s'], rel=0.02)
    assert s['ram_travel_m'] == pytest.approx(t.cylinder.stroke_m, rel=0.01)
    assert s['final_pressure_bar'] * 1e5 >= 0.99 * t.electronics.cutoff_pressure_pa
    assert 0.0 < s['transition_time_s'] < s['time_to_cutoff_s']


BENCHES = [Bench(brake_torque_n_m=0.2, cam_engaged=False),
           Bench(hold_motor_speed=True, lock_ram=True, valves_blocked=True),
           Bench(hold_cylinder_pressure=True, lock_ram=True)]


@pytest.mark.parametrize('bench', BENCHES)
def test_bench_jacobian_matches_finite_differences(bench):
    x = np.zeros(N_STATES)
    x[S.I_F], x[S.THETA_M], x[S.OMEGA_M] = 20.0, 3.0, 1500.0
    x[S.P_PUMP], x[S.P_CYL], x[S.X_RAM] = 3.0e7, 2.9e7, 0.01
    x[S.XB_OUT] = 2e-4
    assert_jacobian_matches(bench.apply(packed()), x, np.array([1.0, 18.0, 0.0]))


def test_the_tool_bench_changes_nothing():
    prm = packed()
    assert np.array_equal(Bench().apply(prm.copy()), prm)


def test_bench_and_rig_inputs_are_checked():
    t = tool()
    with pytest.raises(ValueError, match='brake torque'):
        Bench(brake_torque_n_m=-1.0)
    with pytest.raises(ParamError, match='pre-charge pressure'):
        rigs.pump_closed(t, 900e5)
    with pytest.raises(ParamError, match='rig voltage'):
        rigs.motor_dynamic(t, voltage_v=40.0)
    with pytest.raises(ParamError, match='brake torques'):
        rigs.motor_static(t, [])
    with pytest.raises(ParamError, match='cam speed'):
        rigs.pump_open(t, [0.0], cam_speed_rad_s=-1.0)


SCENARIO = """
import json, sys
from crimp_twin.config import load_tool
from crimp_twin.model import rigs
r = rigs.pump_closed(load_tool(), 140e5, cam_speed_rad_s=60.0, settle_rev=1, measure_rev=1)
s = dict(r.summary)
s['jit'] = __import__('crimp_twin.model._jit', fromlist=['DISABLED']).DISABLED
json.dump(s, sys.stdout)
"""


def test_rig_compiled_and_reference_paths_agree():
    fast, ref = run_python(SCENARIO, pure=False), run_python(SCENARIO, pure=True)
    assert ref['jit'] is True and fast['jit'] is False
    for key in ('mean_pressure_bar', 'pressure_ripple_bar', 'cam_torque_pp_nm',
                'cam_torque_peak_nm', 'cam_speed_rad_s'):
        assert fast[key] == pytest.approx(ref[key], rel=1e-6), key


@pytest.mark.parametrize('argv,keys', [
    (['motor-dynamic'], ['no_load_speed_rad_s', 'no_load_current_a', 'time_to_90pct_speed_s',
                         'stop_time_s']),
    (['motor-static', '--torques', '0,0.2'], ['rows']),
    (['pump-closed', '--pressure-bar', '140', '--cam-speed', '40'],
     ['mean_pressure_bar', 'pressure_ripple_bar', 'cam_torque_pp_nm', 'cam_torque_peak_nm',
      'cam_speed_rad_s']),
    (['pump-open', '--pressures-bar', '0,200'], ['rows']),
    (['cylinder'], ['transition_time_s', 'ram_travel_m', 'free_speed_m_s',
                    'final_pressure_bar']),
])
def test_rig_command_writes_json_csv_and_plot(tmp_path, argv, keys):
    out = tmp_path / 'r.json'
    status = rig_cli.main(argv + ['--json', str(out), '--csv', str(tmp_path / 'r.csv'),
                                  '--plot', str(tmp_path / 'r.png'), '--quiet'])
    assert status == 0
    data = json.loads(out.read_text())
    for key in keys:
        assert key in data
    if 'rows' in data:
        want = {'motor-static': {'torque_nm', 'speed_rad_s', 'current_linear_a',
                                 'current_dynamic_a'},
                'pump-open': {'load_pressure_bar', 'flow_m3_s', 'cam_speed_rad_s',
                              'volumetric_efficiency'}}[argv[0]]
        assert want <= set(data['rows'][0])
        lines = (tmp_path / 'r.csv').read_text().splitlines()
        assert len(lines) == 1 + len(data['rows'])
    assert (tmp_path / 'r.png').read_bytes()[:4] == b'\x89PNG'


@pytest.mark.parametrize('argv,match', [
    (['pump-closed'], 'required: --pressure-bar'),
    (['pump-closed', '--pressure-bar', 'x'], 'expected a number'),
    (['pump-closed', '--pressure-bar', '750'], 'within 0-700 bar'),
    (['motor-static', '--torques', '0,-1'], 'finite numbers >= 0'),
    (['motor-dynamic', '--set', 'motor.nonsense=1'], 'unknown parameter path'),
    (['pump-open', '--voltage', 'abc'], 'voltage'),
    (['cylinder', '--json', '/nonexistent-folder/x.json'], 'does not exist'),
    (['bogus'], 'invalid choice'),
    (['pump-open', '--cam-speed', '1e308'], 'cam speed: must be a number in (0, 3142] rad/s'),
    (['pump-closed', '--pressure-bar', '1', '--cam-speed', '4000'], 'cam speed: must be'),
])
def test_rig_user_errors_are_one_line_and_exit_2(capsys, argv, match):
    assert rig_cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1
