# Parameters of the Milwaukee M18 FORCE LOGIC 12-ton utility crimper, the tool of the
# paper (shared/seed/000_baf4be442da15a55.txt). Every value is SI; each carries its unit and
# provenance: "paper" (a number the paper prints), "derived" (computed from which number),
# "fitted" (by scripts/calibrate.py, to which targets) or "assumed" (not in the paper: why
# the value is plausible). Loaded by crimp_twin.config, which rejects missing, unknown,
# mistyped, mis-united and non-physical entries.
tool:
  name: M18 FORCE LOGIC 12 t utility crimper

motor:
  inductance_h: {value: 6.0e-5, unit: H, provenance: "assumed: phase inductance of an 18 V power-tool BLDC motor, 20-100 uH"}
  resistance_ohm: {value: 0.217248, unit: ohm, provenance: "fitted: scripts/calibrate.py, to the paper 2625 J / 11.4 s (as is), 1850 J / 10.4 s (recommended) and 4 s transition"}
  back_emf_v_s_per_rad: {value: 0.009, unit: V s/rad, provenance: "assumed: no-load speed 18 V / K_b = 2000 rad/s (19,000 rpm), typical of M18 tools"}
  torque_constant_n_m_per_a: {value: 0.009, unit: N m/A, provenance: "assumed: equal to K_b in SI (ideal DC machine)"}
  inertia_kg_m2: {value: 1.5e-5, unit: kg m^2, provenance: "assumed: rotor, pinion and first gear stage reflected to the motor"}
  damping_n_m_s_per_rad: {value: 2.0e-6, unit: N m s/rad, provenance: "assumed: bearing and windage drag, 4 mN m at 2000 rad/s"}
  current_slope_a_per_n_m: {value: 120.0, unit: A/(N m), provenance: "assumed: c_is >= 1/K_b = 111 so electrical power >= shaft power"}
  current_offset_a: {value: 0.313178, unit: A, provenance: "fitted: scripts/calibrate.py, to the paper 2625 J / 11.4 s (as is), 1850 J / 10.4 s (recommended) and 4 s transition"}

gear:
  ratio: {value: 10.587, unit: '1', provenance: "paper: Table 2, tool as is"}
  efficiency: {value: 0.96, unit: '1', provenance: "paper: Table 2, tool as is"}
  torque_smoothing_n_m: {value: 1.0e-3, unit: N m, provenance: "assumed: numerical smoothing of |T_s| in the loss term, 1e-4 of the peak cam torque"}

pump:
  piston_diameter_m: {value: 6.693e-3, unit: m, provenance: "paper: Table 2, tool as is"}
  eccentric_m: {value: 0.00264692, unit: m, provenance: "fitted: scripts/calibrate.py, to the paper 2625 J / 11.4 s (as is), 1850 J / 10.4 s (recommended) and 4 s transition"}
  piston_mass_kg: {value: 6.0e-3, unit: kg, provenance: "assumed: steel piston 6.7 mm x 20 mm with retainer"}
  piston_damping_per_circumference_n_s_per_m2: {value: 43620.5, unit: N s/m^2, provenance: "fitted: scripts/calibrate.py, to the paper 2625 J / 11.4 s (as is), 1850 J / 10.4 s (recommended) and 4 s transition"}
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
  contact_stiffness_n_per_m: {value: 1.0e+7, unit: N/m, provenance: "assumed: ball on seat including seat-edge compliance, 30 um under the 300 N of 690 bar (5 % of lift)"}
  contact_damping_n_s_per_m: {value: 70.0, unit: N s/m, provenance: "assumed: near critical for the contact (2 sqrt(k m) = 73): no bouncing"}
  contact_smoothing_m: {value: 2.0e-7, unit: m, provenance: "assumed: numerical smoothing of the contact onset, 3e-4 of the lift"}

outlet_valve:
  ball_diameter_m: {value: 3.175e-3, unit: m, provenance: "assumed: 1/8 in steel ball"}
  seat_diameter_m: {value: 2.4e-3, unit: m, provenance: "assumed: seat bore under a 1/8 in ball"}
  ball_mass_kg: {value: 1.32e-4, unit: kg, provenance: "derived: steel (7850 kg/m^3) ball of 3.175 mm"}
  damping_n_s_per_m: {value: 1.0, unit: N s/m, provenance: "assumed: squeeze flow past a ball in a close cage, as the inlet ball"}
  spring_rate_n_per_m: {value: 300.0, unit: N/m, provenance: "assumed: delivery-valve spring"}
  spring_preload_m: {value: 1.0e-3, unit: m, provenance: "assumed: 0.3 N preload, cracking pressure about 0.7 bar"}
  lift_max_m: {value: 6.0e-4, unit: m, provenance: "assumed: lift stop"}
  leakage_area_m2: {value: 1.0e-11, unit: m^2, provenance: "assumed: seat leakage"}
  contact_stiffness_n_per_m: {value: 1.0e+7, unit: N/m, provenance: "assumed: as the inlet valve"}
  contact_damping_n_s_per_m: {value: 70.0, unit: N s/m, provenance: "assumed: near critical for the contact"}
  contact_smoothing_m: {value: 2.0e-7, unit: m, provenance: "assumed: numerical smoothing of the contact onset"}

fluid:
  density_kg_per_m3: {value: 870.0, unit: kg/m^3, provenance: "assumed: mineral hydraulic oil"}
  liquid_bulk_modulus_pa: {value: 1.5e+9, unit: Pa, provenance: "assumed: mineral oil, 1.4-1.8 GPa"}
  air_fraction: {value: 0.05, unit: '1', provenance: "paper: oil contains 5-10 % air (Eq. 11 text), lower end"}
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
  stroke_m: {value: 0.042, unit: m, provenance: "assumed: above the ~36 mm full scale implied by Table 1 (1.717 mm = 4.77 %)"}
  end_stop_stiffness_n_per_m: {value: 2.0e+9, unit: N/m, provenance: "assumed: steel stop, 55 um under the full 110 kN"}
  end_stop_damping_n_s_per_m: {value: 80000.0, unit: N s/m, provenance: "assumed: near critical for the stop (2 sqrt(k m) = 80,000)"}
  end_stop_smoothing_m: {value: 1.0e-6, unit: m, provenance: "assumed: numerical smoothing of the stop onset"}
  return_valve_area_m2: {value: 3.0e-6, unit: m^2, provenance: "assumed: return valve, ram returns 36 mm in about 2 s on its spring"}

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
  rtol: {value: 1.0e-4, unit: '1', provenance: "assumed: crimp time and energy within 0.5 % of a 1e-9 solve (bench/run.py)"}
  atol_scale: {value: 1.0e-4, unit: '1', provenance: "assumed: absolute tolerance as a fraction of each state's typical size"}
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
    contact_position_m: {value: 0.00668872, unit: m, provenance: "fitted: scripts/calibrate.py, to the paper 2625 J / 11.4 s (as is), 1850 J / 10.4 s (recommended) and 4 s transition"}
    rated_force_n: {value: 110000.0, unit: N, provenance: "paper: rated force of the tool, reached at the end of the crimp"}
    travel_to_rated_m: {value: 0.022, unit: m, provenance: "assumed: crimp travel from die contact to rated force"}
    exponent: {value: 2.0, unit: '1', provenance: "assumed: force rising with the square of die travel"}
    smoothing_m: {value: 1.0e-4, unit: m, provenance: "assumed: smooth die contact"}
