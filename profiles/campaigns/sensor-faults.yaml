# Random sampling of faults on sensors the reference controller reads (README: Sensors): a bias on
# the brake-pressure sensor p_B while the acceleration is shaped, and noise on the piston-velocity
# sensor v_P, each noise draw seeded by the run. 200 runs, each reproducible from its index.
name: sensor-faults
faults:
  - {name: pB-bias, kind: sensor, signal: p_B, mode: bias, start: 30 ms, duration: 40 ms, value: 0}
  - {name: vP-noise, kind: sensor, signal: v_P, mode: noise, start: 0, sigma: 0.00002}
seed: 3
vary:
  mode: random
  samples: 200
  seed: 11
  axes:
    - {path: "faults[0].value", range: [-5 bar, 5 bar]}
    - {path: "faults[1].sigma", range: [0.00002 m/s, 0.002 m/s]}
    - {path: seed, values: [1, 2, 3, 4]}
acceptance:
  settle_after: 20 ms
  a_error_max: 2.5 m/s^2
