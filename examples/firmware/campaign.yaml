# SPDX-License-Identifier: Apache-2.0
# The example firmware (hehpa_fw.py) in a campaign: two profiles it is never told (it tracks the
# plant's Reference) against a disturbance pulse of two sizes. Run it where vcan0 and vcan1 exist:
#   hehpa-vcan-run -n 2 -- hehpa-emu campaign examples/firmware/campaign.yaml --can vcan0,vcan1 \
#     --out out/fw --junit out/fw/junit.xml
name: python-firmware
duration: 70 ms
controller:
  command: python3 {spec_dir}/hehpa_fw.py --can {iface} --dbc {spec_dir}/../../io_bridge/hehpa.dbc --period-us {step_us}
  transport: can
faults:
  - {kind: disturbance, shape: trapezoid, start: 40 ms, duration: 10 ms, rise: 2 ms, amplitude: 100 N}
vary:
  axes:
    - {path: profile, values: [sine, pulse]}
    - {path: "faults[0].amplitude", values: [100 N, 300 N]}
acceptance:
  settle_after: 30 ms          # after the pulse's rise (20..22 ms), which a PI loop cannot follow
  a_error_max: 3 m/s^2
  a_error_rms_max: 1 m/s^2
