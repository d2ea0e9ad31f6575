# Brake-pad fade: the plant's friction coefficient falls from mu_d0 = 0.45 to 0.35 within 40 ms and
# the chamber's effective volume grows by 5 %; the controller keeps its nominal mu_d0.
seed: 1
faults:
  - name: pad-fade
    kind: pad_wear
    shape: ramp
    start: 20 ms
    ramp: 40 ms
    mu_d: 0.35
    volume_factor: 1.05
