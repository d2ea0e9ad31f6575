# HEHPA-HIL start or stop fault `fault` of the plant's scenario (one with trigger: bus); sent on events (cycle 0).
# Generated from io_bridge/bus_schema.json (hehpa-emu idl --ros2-dir). Do not edit.
uint32 counter  # sequence number of the sample, +1 each (a repeated one is rejected)
uint8 action  # 1 start, 2 stop
uint8 fault  # index of the fault in the scenario's list, from 0
