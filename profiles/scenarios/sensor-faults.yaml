# A set of sensor faults, one after the other.
seed: 7
faults:
  - name: pB-bias
    kind: sensor
    signal: p_B
    mode: bias
    start: 20 ms
    duration: 10 ms
    value: 2 bar
  - name: aP-noise
    kind: sensor
    signal: a_P
    mode: noise
    start: 40 ms
    duration: 10 ms
    sigma: 0.5 m/s^2
  - name: xSV-stuck
    kind: sensor
    signal: x_SV
    mode: stuck
    start: 60 ms
    duration: 5 ms
  - name: pS-spikes
    kind: sensor
    signal: p_S
    mode: spikes
    start: 70 ms
    duration: 20 ms
    amplitude: 5 bar
    probability: 0.05
