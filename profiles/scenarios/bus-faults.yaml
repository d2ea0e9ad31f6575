# A set of bus faults for `hehpa-emu run --scenario` (CAN or DDS; error frames on CAN only):
# corrupted sensor frames, repeated Status frames, a 1 ms loss of valve commands (longer than the
# 2.5-period watchdog: the plant goes to its safe state), a burst of error frames, and a brake-pressure
# sensor dropout (its frame is not sent).
seed: 5
faults:
  - {name: sensor-corruption, kind: bus, message: sensors, mode: corrupt, start: 5 ms, duration: 5 ms, probability: 0.5}
  - {name: status-repeats, kind: bus, message: status, mode: duplicate, start: 12 ms, duration: 3 ms}
  - {name: command-loss, kind: bus, message: command, mode: drop, start: 20 ms, duration: 1 ms}
  - {name: error-frames, kind: bus, mode: error_frames, start: 25 ms, duration: 5 ms, rate: 1 kHz}
  - {name: pB-dropout, kind: sensor, signal: p_B, mode: dropout, start: 32 ms, duration: 2 ms}
