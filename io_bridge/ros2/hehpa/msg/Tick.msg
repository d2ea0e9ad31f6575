# HEHPA-HIL lockstep: the controller is done with sample `step`; the plant applies the last command and integrates one step.
# Generated from io_bridge/bus_schema.json (hehpa-emu idl --ros2-dir). Do not edit.
uint32 counter  # sequence number of the sample, +1 each (a repeated one is rejected)
uint32 step  # index of the sample the command answers
