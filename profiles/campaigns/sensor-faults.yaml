# Random sampling of a brake-pressure sensor bias and an accelerometer noise level: 200 runs, each
# reproducible from its index.
name: sensor-faults
faults:
  - {name: pB-bias, kind: sensor, signal: p_B, mode: bias, start: 30 ms, duration: 40 ms, value: 0}
  - {name: aP-noise, kind: sensor, signal: a_P, mode: noise, start: 0, sigma: 0.01}
seed: 3
vary:
  mode: random
  samples: 200
  seed: 11
  axes:
    - {path: "faults[0].value", range: [-5 bar, 5 bar]}
    - {path: "faults[1].sigma", range: [0.01, 2]}
    - {path: seed, values: [1, 2, 3, 4]}
acceptance:
  settle_after: 20 ms
  a_error_max: 2.5 m/s^2
