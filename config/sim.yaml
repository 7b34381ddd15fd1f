# Parameters of the crimp_twin node (ros2 run crimp_twin sim --ros-args --params-file
# config/sim.yaml). The values are the defaults; docs/node.md describes each one.
# params_file (the tool parameter file) defaults to the packaged M18 file; cutoff_pressure_bar
# and initial_voltage_v default to that file's cutoff and the pack's nominal voltage.
# Keyed /** so that the file applies whatever the node's name and namespace (-r __ns:=/tool1,
# or launch/sim.launch.py namespace:=tool1); a key `crimp_twin:` would match only /crimp_twin.
/**:
  ros__parameters:
    connector: 750mcm_cu_splice
    initial_voltage_v: 18.0
    cutoff_pressure_bar: 690.0
    publish_rate_hz: 100.0
    real_time_factor: 1.0
    max_lag_s: 0.1
    record_bag: ''         # a new bag folder to record into; empty: no recording
    record_storage: mcap
    # pack: battery_pack stepped in the loop; topic: battery_voltage is battery_pack's
    # terminal voltage at the tool; ideal: battery_voltage an ideal source (the paper's)
    battery_source: pack
    battery_pack: cp2.0    # the pack of battery_source pack and topic (docs/pack.md)
    ambient_temperature_c: 25.0        # battery_source pack: the room (node/heat.py)
    swap_battery_soc: 1.0              # the pack ~/swap_battery puts in
    swap_battery_temperature_c: 25.0
