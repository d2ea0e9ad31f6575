# Cold and hot oil: the oil temperature ramps from 40 degC to each target (Andrade's law, ISO VG32),
# under both controllers.
name: viscosity-sweep
scenario: ../scenarios/viscosity-cold-oil.yaml
vary:
  mode: grid
  axes:
    - {path: "faults[0].temperature_to", range: [-20 degC, 100 degC], steps: 7}
    - {path: controller, values: [ftsmc, smc]}
acceptance:
  settle_after: 20 ms
  a_error_max: 4 m/s^2
  p_S_min: 90 bar
