# The campaign benchmark: 1000 runs of 0.1 s (scripts/campaign-bench.sh). Random disturbance pulses
# and a pad-wear ramp, sampled from one seed.
name: bench-1000
faults:
  - {kind: disturbance, shape: random, start: 20 ms, end: 90 ms, width: 4 ms, count: 3, amplitude: 300 N, amplitude_min: 50 N}
  - {kind: pad_wear, shape: ramp, start: 30 ms, ramp: 30 ms, mu_d: 0.4}
vary:
  mode: random
  samples: 1000
  seed: 2026
  axes:
    - {path: seed, range: [1, 1000000]}
    - {path: "faults[1].mu_d", range: [0.3, 0.45]}
    - {path: controller, values: [ftsmc, smc]}
acceptance:
  settle_after: 20 ms
  a_error_max: 3 m/s^2
