# SPDX-License-Identifier: Apache-2.0
# The live view's tests: a fault a client starts (trigger: bus), and one that acts on its own.
seed: 3
faults:
  - name: push
    kind: disturbance
    shape: step
    trigger: bus
    duration: 0.5 s
    amplitude: 300 N
  - name: p_B offset
    kind: sensor
    signal: p_B
    mode: bias
    start: 0.5 s
    duration: 0.5 s
    value: 1 bar
