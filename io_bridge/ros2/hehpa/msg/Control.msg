# HEHPA-HIL start, stop or reset the run; sent on events (cycle 0).
# Generated from io_bridge/bus_schema.json (hehpa-emu idl --ros2-dir). Do not edit.
uint32 counter  # sequence number of the sample, +1 each (a repeated one is rejected)
uint8 command  # 1 start, 2 stop, 3 reset (leave the safe state)
