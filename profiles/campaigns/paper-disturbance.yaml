# The paper's disturbance case, scaled: the trapezoid of force on the piston at each amplitude and
# onset, FTSMC against SMC.
name: paper-disturbance
scenario: ../scenarios/paper-disturbance.yaml
vary:
  mode: grid
  axes:
    - {path: "faults[0].amplitude", range: [100 N, 700 N], steps: 7}
    - {path: "faults[0].start", values: [30 ms, 45 ms, 60 ms]}
    - {path: controller, values: [ftsmc, smc]}
acceptance:
  settle_after: 20 ms
  a_error_max: 0.2 m/s^2
