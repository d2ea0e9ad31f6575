# Does the controller hold the acceleration while the brake pads fade? mu_d0 of the plant falls to
# each value of the grid, at three speeds, under FTSMC and SMC (the controllers keep their nominal 0.45).
name: pad-wear-sweep
scenario: ../scenarios/pad-wear.yaml
vary:
  mode: grid
  axes:
    - {path: "faults[0].mu_d", values: [0.2, 0.25, 0.3, 0.35, 0.4]}
    - {path: "faults[0].ramp", values: [5 ms, 20 ms, 60 ms]}
    - {path: controller, values: [ftsmc, smc]}
acceptance:
  settle_after: 20 ms
  a_error_max: 4 m/s^2
  p_B_max: 95 bar
