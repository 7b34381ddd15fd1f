# Thermal model of the M18 crimper and its pack (crimp_twin/model/thermal.py, docs/charge.md):
# the motor winding and housing as two nodes, the oil as one, each cell as one.  Read by
# crimp_twin.charge.load_thermal.  Every value: unit, provenance (paper / derived / fitted /
# assumed) and, where it is uncertain, bounds with their basis.  The maker publishes no
# thermal data for the tool: every capacity and conductance is assumed and bounded.
motor:
  winding_heat_capacity_j_per_k: {value: 25.0, unit: J/K, provenance: "assumed: the copper of an 18 V power-tool BLDC stator, about 65 g at 385 J/(kg K)",
    bounds: [12.0, 45.0], basis: "30-110 g of copper in 18 V tool motors of 0.3-0.5 kg, 385 J/(kg K)"}
  housing_heat_capacity_j_per_k: {value: 350.0, unit: J/K, provenance: "assumed: stator iron, motor can and the gear train's steel that the winding heats through, about 0.7 kg at 500 J/(kg K)",
    bounds: [150.0, 700.0], basis: "0.3-1.2 kg of steel and aluminium at 450-900 J/(kg K) around the motor and gears"}
  winding_to_housing_w_per_k: {value: 0.8, unit: W/K, provenance: "assumed: winding-to-case thermal resistance 1.25 K/W, a time constant C_w / G of about 30 s",
    bounds: [0.3, 2.0], basis: "small BLDC motors' winding-to-case resistances of 0.5-3 K/W (datasheets of 40-60 mm motors)"}
  housing_to_ambient_w_per_k: {value: 1.0, unit: W/K, provenance: "assumed: natural and fan-assisted convection of the motor and gear housing to the air, h about 12 W/(m^2 K) on 0.08 m^2",
    bounds: [0.3, 3.0], basis: "h 5-25 W/(m^2 K) (still air to a shaft fan's flow) on 0.05-0.12 m^2"}
  resistance_coefficient_per_k: {value: 0.00393, unit: 1/K, provenance: "derived: temperature coefficient of annealed copper at 20 degC (IEC 60028), applied to the motor's own resistance (winding and bridge; the MOSFETs' on-resistance rises as fast or faster)"}
  calibration_temperature_c: {value: 25.0, unit: degC, provenance: "assumed: the winding of the paper's laboratory measurement at room temperature; motor resistances are quoted at 20-25 degC and nothing says the tool was warm"}

oil:
  heat_capacity_j_per_k: {value: 600.0, unit: J/K, provenance: "assumed: about 0.15 L of oil (250 J/K) and the pump body and cylinder steel it wets (0.8 kg), which follow it within minutes",
    bounds: [200.0, 1500.0], basis: "0.1-0.2 L of oil at 1.9 kJ/(kg K) alone up to oil and 2.5 kg of wetted steel at 460 J/(kg K)"}
  to_ambient_w_per_k: {value: 1.2, unit: W/K, provenance: "assumed: convection of the cylinder and head (about 0.1 m^2) to still air",
    bounds: [0.4, 3.0], basis: "h 5-25 W/(m^2 K) on 0.07-0.12 m^2"}
  density_kg_per_m3: {value: 870.0, unit: kg/m^3, provenance: "derived: fluid.density_kg_per_m3 of the tool file (mineral oil), held constant (it changes 3 % over 40 K)"}
  table_temperature_c: {value: [0.0, 20.0, 40.0, 60.0], unit: list degC, provenance: "derived: the temperatures of the grade's viscosity table"}
  table_viscosity_cst: {value: [336.0, 86.0, 32.0, 15.0], unit: list cSt, provenance: "derived: ISO VG 32 mineral hydraulic oil, 32 cSt at 40 degC by definition (ISO 3448), 336 / 86 / 15 cSt at 0 / 20 / 60 degC from a viscosity index near 100; Walther's equation (ASTM D341) fitted through them within 1 %"}
  temperature_min_c: {value: -20.0, unit: degC, provenance: "assumed: the pour point of VG 32 oils is -30 degC or lower; Walther's equation holds down to about there, and the cells' data stop at -20 degC"}
  temperature_max_c: {value: 80.0, unit: degC, provenance: "assumed: the seals' and the cells' limits are reached first (the pack stops at 60 degC)"}
  calibration_temperature_c: {value: 40.0, unit: degC, provenance: "assumed: the oil temperature the packaged calibration holds for: its leakage bound's basis takes 0.02-0.05 Pa s, which is this oil at 27-48 degC; 40 degC (0.028 Pa s) is the grade's own reference temperature, near that range's log-middle (37 degC), and the seal-friction and damping bounds take 0.01-0.05 Pa s, which it also satisfies"}

cell:
  heat_capacity_j_per_k: {value: 45.0, unit: J/K, provenance: "assumed: an 18650 cell of 45 g at 1.0 kJ/(kg K)",
    bounds: [38.0, 52.0], basis: "18650 cells of 42-48 g, specific heat 0.9-1.1 kJ/(kg K) (calorimetry of NMC cells)"}
  to_ambient_w_per_k: {value: 0.1, unit: W/K, provenance: "assumed: each cell through its holder, the pack's air gap and plastic housing to the air; a time constant of 7.5 min",
    bounds: [0.05, 0.25], basis: "18650 cells in closed tool packs cool with time constants of 3-15 min"}
