# HEHPA-HIL valve voltages, held by the plant from the step it is applied at.
# Generated from io_bridge/bus_schema.json (hehpa-emu idl --ros2-dir). Do not edit.
uint32 counter  # sequence number of the sample, +1 each (a repeated one is rejected)
float64 u_s  # [V] servo valve voltage
float64 u_pc  # [V] pressure-control valve voltage
