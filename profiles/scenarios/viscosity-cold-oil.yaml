# Oil cooling from 40 degC to 10 degC over the run: the viscosity rises (Andrade's law, ISO VG32),
# the pipe loss to the servo valve grows with it (Blasius: loss ~ mu^0.25).
seed: 1
faults:
  - name: cold-oil
    kind: viscosity
    shape: ramp
    start: 10 ms
    ramp: 60 ms
    temperature_from: 40 degC
    temperature_to: 10 degC
