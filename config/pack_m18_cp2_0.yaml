# M18 CP2.0 (48-11-1820): 5S1P, 2.0 Ah 18650 cells.  Read by crimp_twin.config.load_pack;
# the model is crimp_twin/model/pack.py (docs/model.md, the pack).  Every value: unit,
# provenance (paper / derived / fitted / assumed) and, where a value is uncertain, bounds
# with their basis.  The maker publishes no cell data, no resistance and no cutoff for the
# pack: where a value is assumed it says so and how it is bounded.
pack_name: M18 CP2.0 (5S1P, 2.0 Ah 18650)

cell:
  capacity_ah: {value: 2.0, unit: A h, provenance: "paper: M18 CP2.0, 2.0 Ah; a Samsung INR18650-20R class cell (2.0 Ah nominal)",
    bounds: [1.8, 2.1], basis: "the 20R datasheet's 1.9-2.0 Ah at 0.2C; 80 % at 10 A and 0 degC for the 15L of the same family, an aged pack lower"}
  soc_grid: {value: [0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0], unit: list 1, provenance: "assumed: grid of the OCV and R0 tables"}
  ocv_v: {value: [3.00, 3.30, 3.42, 3.53, 3.60, 3.65, 3.71, 3.79, 3.88, 3.97, 4.07, 4.20], unit: list V, provenance: "assumed: a typical NMC / graphite 18650 open-circuit curve (Samsung publishes none for the 20R); 4.2 V full (21 V pack), 3.0 V empty; each point within +-40 mV of cells of that class"}
  r0_ohm: {value: [0.040, 0.032, 0.028, 0.025, 0.023, 0.022, 0.022, 0.021, 0.021, 0.021, 0.022, 0.023], unit: list ohm, provenance: "assumed: DC series resistance at 25 degC, 21-25 mOhm over most of the charge rising to 40 mOhm empty; the 20R datasheet gives none, measured cells of that class 12-42 mOhm (MODEL_NOTES 5); bounded by that range"}
  r1_ohm: {value: 0.012, unit: ohm, provenance: "assumed: RC pair resistance at 25 degC, about half of R0, the share of a 10-30 s DC resistance above the instantaneous one in power 18650 cells",
    bounds: [0.005, 0.03], basis: "10 s DC resistance of power 18650 cells 1.2-2.2 times their 1 ms resistance; PyBaMM's ECM_Example takes R1 = 1.5 R0"}
  tau1_s: {value: 30.0, unit: s, provenance: "derived: PyBaMM ECM_Example, C1 = tau / R1 with tau = 30 s",
    bounds: [5.0, 120.0], basis: "the slow polarisation of 18650 cells relaxes over 10-100 s (pulse tests)"}
  reference_temperature_c: {value: 25.0, unit: degC, provenance: "assumed: the tables' temperature, the datasheets' standard 25 degC"}
  temperature_min_c: {value: -20.0, unit: degC, provenance: "derived: the 20R datasheet's discharge range starts at -20 degC; the Arrhenius law is not used beyond the data"}
  temperature_max_c: {value: 60.0, unit: degC, provenance: "assumed: M18 packs stop above about 60 degC (overheat events in the pack log, MODEL_NOTES 5); the datasheet's 75 degC is not reached in a tool"}
  activation_temperature_r0_k: {value: 2405.0, unit: K, provenance: "derived: PyBaMM ECM_Example E_a = 20 kJ/mol over R = 8.314 J/(mol K)",
    bounds: [1500.0, 4500.0], basis: "cold roughly doubles the resistance from 20 to 0 degC (2770 K); 12-37 kJ/mol reported for 18650 cells"}
  activation_temperature_r1_k: {value: 2405.0, unit: K, provenance: "derived: as activation_temperature_r0_k (PyBaMM ECM_Example uses one E_a)",
    bounds: [1500.0, 6000.0], basis: "charge-transfer polarisation is more temperature dependent than the ohmic part: up to 50 kJ/mol"}
  ocv_temperature_coefficient_v_per_k: {value: 0.0, unit: V/K, provenance: "assumed: the entropic coefficient of NMC cells is a few 0.1 mV/K and changes sign over the charge; 0 within it",
    bounds: [-0.0005, 0.0005], basis: "NMC / graphite entropic coefficients -0.4 to +0.3 mV/K"}
  discharge_cutoff_v: {value: 2.5, unit: V, provenance: "derived: the 20R datasheet's discharge cut-off voltage (MODEL_NOTES 5)"}

pack:
  series: {value: 5, unit: '1', provenance: "derived: every M18 pack has five cells in series (18 V nominal, 21 V full)"}
  parallel: {value: 1, unit: '1', provenance: "derived: a CP pack has one string of five cells (5S1P)"}
  contact_resistance_ohm: {value: 0.015, unit: ohm, provenance: "assumed: pack-to-tool contacts, the four nickel links between cells, the tool's wiring and the drive's switch in the path; not published",
    bounds: [0.005, 0.04], basis: "blade contacts 1-3 mOhm per pole, a spot-welded nickel link 1-2 mOhm, a power MOSFET 1-5 mOhm, 10 cm of 2.5 mm^2 wire 0.7 mOhm per pole"}
  drive_draw_a: {value: 0.1, unit: A, provenance: "assumed: the electronics' own draw while the drive runs (controller, gate drivers, LED, sensor); not published",
    bounds: [0.02, 0.5], basis: "a microcontroller with gate drivers and a pressure sensor takes 20-200 mA at 18 V; an LED adds 20 mA"}
  cutoff_cell_voltage_v: {value: 2.5, unit: V, provenance: "assumed: the maker publishes no pack cutoff; the cells' datasheet discharge cut-off, read under load",
    bounds: [2.5, 3.0], basis: "power-tool packs end the discharge at 2.5-3.0 V per cell under load to protect the cells"}
  cutoff_debounce_s: {value: 0.1, unit: s, provenance: "assumed: how long a cell must stay below the cutoff; not published (a short dip at start-up must not end a crimp)",
    bounds: [0.01, 1.0], basis: "battery monitors filter cell voltage over 10 ms to 1 s against current spikes"}
  capacity_factor: {value: [1.0, 1.0, 1.0, 1.0, 1.0], unit: list 1, provenance: "assumed: five equal cells (a weak cell is a value below 1)"}
  resistance_factor: {value: [1.0, 1.0, 1.0, 1.0, 1.0], unit: list 1, provenance: "assumed: five equal cells (an aged cell is a value above 1)"}

# where a run starts (the CLI's --soc and --temperature set it)
state:
  soc: {value: 0.3, unit: '1', provenance: "assumed: the paper state (paper_state), so that the as-is crimp with this pack is the paper's measurement"}
  temperature_c: {value: 25.0, unit: degC, provenance: "assumed: a room-temperature pack"}

# the pack state read for the paper's measurement with its 18 V
paper_state:
  soc: {value: 0.3, unit: '1', provenance: "derived: the SoC at which ocv_v gives 3.60 V per cell, i.e. 18.0 V for the pack: the paper's 18 V read as the open-circuit voltage behind the lumped resistance of the fit; the paper states neither charge nor temperature"}
  temperature_c: {value: 25.0, unit: degC, provenance: "assumed: a room-temperature laboratory measurement"}
