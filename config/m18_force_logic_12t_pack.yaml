# The M18 FORCE LOGIC 12-ton utility crimper of config/m18_force_logic_12t.yaml, calibrated
# with the battery pack in the loop: scripts/calibrate.py --battery cp2.0 (issue 30, item 3)
# refits it with the M18 CP2.0 model (config/pack_m18_cp2_0.yaml) at that pack's paper_state
# (SoC 0.30, where the cells' OCV gives the paper's 18.0 V for the pack, at 25 degC) and the
# physical current, against the same published numbers (crimp_twin.paper, role 'fitted').
# Use it with a pack: `crimp --params config/m18_force_logic_12t_pack.yaml --battery cp2.0`.
# The packaged paper calibration (the ideal 18 V source, Eq. 5) is m18_force_logic_12t.yaml,
# unchanged; this file started from its values, and the refit moved those that say
# "fitted: scripts/calibrate.py --battery cp2.0". docs/calibration.md gives the refit table.
# Every value is SI with its unit and provenance, as in the packaged file.
# motor.resistance_ohm is, as in every tool file, the lumped field-circuit resistance that
# the paper's ideal source sees: with a pack in the loop the model keeps for the motor and
# drive motor.resistance_ohm less the pack's resistance at its paper_state (pack.Pack,
# lumped_share_ohm: 0.130 ohm for the CP2.0, five cells of R0 0.023 ohm and 0.015 ohm of
# contacts). Its bounds here are the motor's and drive's own bounds plus that share.
# Temperatures the calibration holds for: as the packaged file (oil 40 degC, winding 25 degC).
tool:
  name: M18 FORCE LOGIC 12 t utility crimper

motor:
  inductance_h: {value: 6.0e-5, unit: H, provenance: "assumed: phase inductance of an 18 V power-tool BLDC motor, 20-100 uH"}
  resistance_ohm: {value: 0.180791, unit: ohm, provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
    bounds: [0.16, 0.26], basis: "the motor and drive's own 0.03-0.13 ohm (winding 0.02-0.1 ohm phase to phase, two bridge switches conducting 0.01-0.03 ohm) plus the CP2.0's 0.130 ohm at its paper_state (cells and contacts, config/pack_m18_cp2_0.yaml), which the pack in the loop models itself"}
  back_emf_v_s_per_rad: {value: 0.0075, unit: V s/rad, provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
    bounds: [0.0075, 0.011], basis: "no-load speed 1640-2400 rad/s (16-23 krpm) at 18 V, the range of 18 V tool motors; the lower end keeps c_is K_b >= 1 within the c_is bounds"}
  torque_constant_n_m_per_a: {value: 0.0075, unit: N m/A, provenance: "derived: equal to motor.back_emf_v_s_per_rad in SI (an ideal machine), which scripts/calibrate.py fits"}
  inertia_kg_m2: {value: 1.5e-5, unit: kg m^2, provenance: "assumed: rotor, pinion and first gear stage reflected to the motor"}
  damping_n_m_s_per_rad: {value: 2.0e-6, unit: N m s/rad, provenance: "assumed: bearing and windage drag, 4 mN m at 2000 rad/s"}
  current_slope_a_per_n_m: {value: 136.813, unit: A/(N m), provenance: "fitted: scripts/calibrate.py to the paper on the ideal source (m18_force_logic_12t.yaml); Eq. 5 only: with the pack in the loop the current is the motor's own and this value does not enter",
    bounds: [135.0, 200.0], basis: "c_is K_T = 1 / eta of the torque path alone: the copper loss is in the motor's resistance (the speed under load), so the whole motor-and-drive efficiency 0.55-0.82 is eta times omega K_b / V, not 1 / (c_is K_T) (scripts/refit_study.py computes both for the crimp); at K_T 0.0075 these bounds give eta 0.67-0.99"}
  current_offset_a: {value: 0.416473, unit: A, provenance: "fitted: scripts/calibrate.py to the paper on the ideal source (m18_force_logic_12t.yaml); Eq. 5 only: with the pack in the loop the current is the motor's own and this value does not enter",
    bounds: [0.3, 4.0], basis: "standby and no-load losses of a BLDC drive at 18 V: 5-70 W"}
  current_torque_smoothing_n_m: {value: 1.0e-5, unit: N m, provenance: "assumed: smoothing of the drive's positive part of T_L (no regeneration); it enters only the energy quadrature, so it can be small: 7e-4 A at T_L = 0"}

gear:
  ratio: {value: 10.587, unit: '1', provenance: "paper: Table 2, tool as is"}
  efficiency: {value: 0.96, unit: '1', provenance: "paper: Table 2, tool as is"}
  torque_smoothing_n_m: {value: 1.0e-3, unit: N m, provenance: "assumed: numerical smoothing of |T_s| in the loss term, 1e-4 of the peak cam torque"}

pump:
  piston_diameter_m: {value: 6.693e-3, unit: m, provenance: "paper: Table 2, tool as is"}
  eccentric_m: {value: 0.00259319, unit: m, provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
    bounds: [0.002, 0.003], basis: "the closed-volume cam torques (2 e A_p p at 140 and 420 bar, Fig. 9) imply 2.17-2.44 mm with the paper piston; +-0.3 mm"}
  piston_mass_kg: {value: 6.0e-3, unit: kg, provenance: "assumed: steel piston 6.7 mm x 20 mm with retainer"}
  piston_damping_per_circumference_n_s_per_m2: {value: 556.106, unit: N s/m^2, provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
    bounds: [0.0, 750.0], basis: "viscous shear mu L / h of the piston clearance: mu 0.01-0.05 Pa s, L 5-15 mm, film h >= 1 um"}
  seal_coulomb_friction_per_circumference_n_per_m: {value: 56.886, unit: N/m, provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
    bounds: [0.0, 500.0], basis: "preload friction of an O-ring or lip seal, 0-10 N on a 6.7 mm piston"}
  seal_pressure_friction_per_circumference_m: {value: 9.58998e-05, unit: m, provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
    bounds: [0.0, 2.0e-4], basis: "friction coefficient 0.02-0.15 times an energised contact width 0.5-1.5 mm: up to 12 % of the pressure force"}
  seal_friction_velocity_m_s: {value: 2.0e-3, unit: m/s, provenance: "assumed: numerical smoothing of the friction reversal, under 1 % of the piston speed amplitude"}
  leakage_conductance_per_circumference_m2_per_pa_s: {value: 4.69256e-13, unit: m^2/(Pa s), provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
    bounds: [0.0, 5.0e-13], basis: "annular clearance 0-12 um, viscosity 0.02-0.05 Pa s, seal length 5-15 mm"}
  dead_volume_m3: {value: 1.5e-7, unit: m^3, provenance: "assumed: pump chamber at top dead centre plus valve cavities and drillings"}

inlet_valve:
  ball_diameter_m: {value: 3.175e-3, unit: m, provenance: "assumed: 1/8 in steel ball"}
  seat_diameter_m: {value: 2.4e-3, unit: m, provenance: "assumed: seat bore under a 1/8 in ball"}
  ball_mass_kg: {value: 1.32e-4, unit: kg, provenance: "derived: steel (7850 kg/m^3) ball of 3.175 mm"}
  damping_n_s_per_m: {value: 1.0, unit: N s/m, provenance: "assumed: squeeze flow past a ball in a close cage (6 pi mu r (r/gap)^3, 0.15 mm gap): overdamped, c/k = 10 ms"}
  spring_rate_n_per_m: {value: 100.0, unit: N/m, provenance: "assumed: light suction-valve spring"}
  spring_preload_m: {value: 1.0e-3, unit: m, provenance: "assumed: 0.1 N preload, cracking pressure about 0.2 bar"}
  lift_max_m: {value: 6.0e-4, unit: m, provenance: "assumed: lift stop"}
  leakage_area_m2: {value: 1.0e-11, unit: m^2, provenance: "assumed: seat leakage, about 0.01 mL/s at 690 bar"}

outlet_valve:
  ball_diameter_m: {value: 3.175e-3, unit: m, provenance: "assumed: 1/8 in steel ball"}
  seat_diameter_m: {value: 2.4e-3, unit: m, provenance: "assumed: seat bore under a 1/8 in ball"}
  ball_mass_kg: {value: 1.32e-4, unit: kg, provenance: "derived: steel (7850 kg/m^3) ball of 3.175 mm"}
  damping_n_s_per_m: {value: 1.0, unit: N s/m, provenance: "assumed: squeeze flow past a ball in a close cage, as the inlet ball"}
  spring_rate_n_per_m: {value: 300.0, unit: N/m, provenance: "assumed: delivery-valve spring"}
  spring_preload_m: {value: 1.0e-3, unit: m, provenance: "assumed: 0.3 N preload, cracking pressure about 0.7 bar"}
  lift_max_m: {value: 6.0e-4, unit: m, provenance: "assumed: lift stop"}
  leakage_area_m2: {value: 1.0e-11, unit: m^2, provenance: "assumed: seat leakage"}

fluid:
  density_kg_per_m3: {value: 870.0, unit: kg/m^3, provenance: "assumed: mineral hydraulic oil"}
  liquid_bulk_modulus_pa: {value: 1.5e+9, unit: Pa, provenance: "assumed: mineral oil, 1.4-1.8 GPa"}
  air_fraction: {value: 0.01, unit: '1', provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
    bounds: [0.01, 0.1], basis: "the paper: oil contains 5-10 % air (Eq. 11 text); down to 1 % for well de-aerated oil"}
  polytropic_index: {value: 1.4, unit: '1', provenance: "assumed: adiabatic air, as in Simscape's fluid block"}
  atmospheric_pressure_pa: {value: 101325.0, unit: Pa, provenance: "assumed: standard atmosphere"}
  discharge_coefficient: {value: 0.65, unit: '1', provenance: "assumed: sharp-edged orifice, 0.6-0.7"}
  transition_pressure_pa: {value: 1.0e+4, unit: Pa, provenance: "assumed: laminar-turbulent transition of the regularised orifice, 0.1 bar"}
  min_absolute_pressure_pa: {value: 2000.0, unit: Pa, provenance: "assumed: vapour/air-release pressure floor of the oil"}
  reservoir_pressure_pa: {value: 0.0, unit: Pa, provenance: "assumed: bladder reservoir at atmospheric pressure (gauge 0)"}

cylinder:
  ram_diameter_m: {value: 0.045, unit: m, provenance: "derived: 110 kN rated force at 690 bar needs A_r = 1.59e-3 m^2"}
  ram_mass_kg: {value: 0.8, unit: kg, provenance: "assumed: steel ram 45 mm x 60 mm with die holder"}
  ram_damping_n_s_per_m: {value: 3000.0, unit: N s/m, provenance: "assumed: seal friction, 15 N at 5 mm/s; damps the oil-column mode"}
  spring_rate_n_per_m: {value: 8000.0, unit: N/m, provenance: "assumed: return spring"}
  spring_preload_m: {value: 0.03, unit: m, provenance: "assumed: 240 N preload; no-load pressure under 1 % of 700 bar as the paper says"}
  dead_volume_m3: {value: 1.2e-5, unit: m^3, provenance: "assumed: cylinder end clearance, drillings, return valve and sensor port"}
  stroke_m: {value: 0.038, unit: m, provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
    bounds: [0.038, 0.045], basis: "the dies must close on the ~36 mm crimp travel of Table 1 at least 2 mm before the ram reaches its stop; 12 t crimpers have 40-45 mm"}
  end_stop_stiffness_n_per_m: {value: 2.0e+9, unit: N/m, provenance: "assumed: steel stop, 55 um under the full 110 kN"}
  end_stop_damping_n_s_per_m: {value: 80000.0, unit: N s/m, provenance: "assumed: near critical for the stop (2 sqrt(k m) = 80,000)"}
  end_stop_smoothing_m: {value: 1.0e-6, unit: m, provenance: "assumed: numerical smoothing of the stop onset"}
  return_valve_area_m2: {value: 3.0e-6, unit: m^2, provenance: "assumed: return valve, ram returns 36 mm in about 2 s on its spring"}
  relief_cracking_pressure_pa: {value: 7.5e+7, unit: Pa, provenance: "assumed: the paper's relief valve is 'only actuated if the pressure sensor fails': set above the 690 bar cutoff and the sensor's 700 bar range, about 9 % over the cutoff, as relief valves sit 5-10 % over the working pressure"}
  relief_full_open_pressure_pa: {value: 8.0e+7, unit: Pa, provenance: "assumed: a direct-acting poppet opens fully some 5-10 % over its cracking pressure (its spring rate over its seat area)"}
  relief_valve_area_m2: {value: 1.0e-6, unit: m^2, provenance: "assumed: a 1.1 mm poppet seat; fully open it passes 250 cm^3/s at 750 bar, some hundred times the pump's flow, so it holds the cylinder near its cracking pressure"}

electronics:
  sensor_range_pa: {value: 7.0e+7, unit: Pa, provenance: "paper: 700 bar pressure sensor"}
  sensor_resolution_pa: {value: 17089.84375, unit: Pa, provenance: "assumed: 12-bit converter over 700 bar"}
  sensor_noise_pa: {value: 0.0, unit: Pa, provenance: "assumed: the tool's own reading is taken as noise-free; set > 0 to emulate noise"}
  sensor_seed: {value: 0, unit: '1', provenance: "assumed: seed of the emulated sensor noise"}
  sample_period_s: {value: 1.0e-3, unit: s, provenance: "assumed: 1 kHz sensor sampling by the tool electronics"}
  cutoff_pressure_pa: {value: 6.9e+7, unit: Pa, provenance: "paper: maximum pump pressure p_pmax = 690 bar (Eq. 22)"}

battery:
  nominal_voltage_v: {value: 18.0, unit: V, provenance: "paper: M18 CP2.0 battery, 18 V nominal"}
  pack_energy_j: {value: 129600.0, unit: J, provenance: "derived: 18 V x 2.0 Ah; 49 x 2625 J = 128.6 kJ"}
  max_voltage_v: {value: 21.0, unit: V, provenance: "assumed: fully charged five-cell lithium-ion pack, with margin"}

solver:
  rtol: {value: 5.0e-4, unit: '1', provenance: "assumed: measured (issue 22, with the valve events): every Table 2 design that completes, and the as-is crimp, within the 0.1 % budget of a 1e-9 solve in energy and equal to it in crimp time from 1e-4 to 7e-4; simulation 1 stalls with fluttering valves and scatters at any tolerance (bench/solver_bench.py, crimp_tolerance in bench/results.json; docs/model.md numerics)"}
  atol_scale: {value: 5.0e-4, unit: '1', provenance: "assumed: chosen with rtol, absolute tolerance as a fraction of each state's typical size"}
  max_step_s: {value: 1.0e-3, unit: s, provenance: "assumed: at most one electronics sample"}
  time_limit_s: {value: 60.0, unit: s, provenance: "assumed: a crimp that has not cut off by then is reported as not completed"}
  output_period_s: {value: 1.0e-3, unit: s, provenance: "assumed: 1 kHz recording, as the paper's data"}

connectors:
  no_load:
    model: none
    description: free advance of the ram to its stroke end
  750mcm_cu_splice:
    model: power_law
    description: 750 MCM copper splice, the paper's validation crimp
    contact_position_m: {value: 0.00731107, unit: m, provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
      bounds: [0.0, 0.02], basis: "die contact on the 750 MCM splice: after a free travel of up to half the crimp travel"}
    rated_force_n: {value: 110000.0, unit: N, provenance: "paper: rated force of the tool, reached at the end of the crimp"}
    travel_to_rated_m: {value: 0.0288432, unit: m, provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
      bounds: [0.01, 0.036], basis: "die travel from contact to the rated force: at most the ~36 mm crimp travel of Table 1"}
    exponent: {value: 1.0406, unit: '1', provenance: "fitted: scripts/calibrate.py --battery cp2.0, with that pack in the loop at its paper_state, to the paper as-is crimp, closed-volume and cylinder tests",
      bounds: [1.0, 4.0], basis: "force rising linearly (elastic) to the fourth power (closing dies on a tube) of the die travel"}
    smoothing_m: {value: 1.0e-4, unit: m, provenance: "assumed: smooth die contact"}
