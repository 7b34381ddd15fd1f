# The design points of the paper's parameter investigation (Table 2): gear ratio,
# gear-train efficiency and pump piston diameter. Every row holds d_pp^2 / R_GT ~ 4.23 mm^2,
# i.e. the peak motor torque of Eq. 22 at p_pmax = 690 bar. Read by `sweep` (crimp_twin.cli.sweep).
connector: 750mcm_cu_splice
paper_points:
  as_is: {gear_ratio: 10.587, energy_j: 2625.0, crimp_time_s: 11.4}
  recommended: {gear_ratio: 25.0, energy_j: 1850.0, crimp_time_s: 10.4}
designs:
  - {name: simulation 1, gear_ratio: 0.5, efficiency: 0.98, piston_diameter_mm: 1.448}
  - {name: simulation 2, gear_ratio: 5.0, efficiency: 0.98, piston_diameter_mm: 4.597}
  - {name: simulation 3, gear_ratio: 7.5, efficiency: 0.98, piston_diameter_mm: 5.639}
  - {name: simulation 4, gear_ratio: 10.0, efficiency: 0.96, piston_diameter_mm: 6.502}
  - {name: tool as is, gear_ratio: 10.587, efficiency: 0.96, piston_diameter_mm: 6.693}
  - {name: simulation 5, gear_ratio: 12.5, efficiency: 0.96, piston_diameter_mm: 7.264}
  - {name: simulation 6, gear_ratio: 15.0, efficiency: 0.94, piston_diameter_mm: 7.976}
  - {name: simulation 7, gear_ratio: 17.5, efficiency: 0.94, piston_diameter_mm: 8.611}
  - {name: simulation 8, gear_ratio: 20.0, efficiency: 0.92, piston_diameter_mm: 9.195}
  - {name: simulation 9, gear_ratio: 25.0, efficiency: 0.90, piston_diameter_mm: 10.287}
  - {name: simulation 10, gear_ratio: 30.0, efficiency: 0.89, piston_diameter_mm: 11.278}
