# HEHPA-HIL spool position setpoints, sent instead of ValveCommand to valves with on-board electronics (--valve-electronics on): the plant's valves close their spool loops at its step and hold the setpoints from the step they are applied at.
# Generated from io_bridge/bus_schema.json (hehpa-emu idl --ros2-dir). Do not edit.
uint32 counter  # sequence number of the sample, +1 each (a repeated one is rejected)
float64 chi_svt  # [m] servo valve spool position setpoint
float64 chi_pct  # [m] pressure-control valve spool position setpoint
