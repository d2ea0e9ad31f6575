# The paper's disturbance case as a fault: a 0.02 s trapezoid of force on the piston (eq. 1's Phi_D),
# on top of the plant as run with --disturbance off. Compare with the built-in composite disturbance.
seed: 1
faults:
  - name: paper-pulse
    kind: disturbance
    shape: trapezoid
    start: 40 ms
    duration: 20 ms
    rise: 4 ms
    amplitude: 300 N
