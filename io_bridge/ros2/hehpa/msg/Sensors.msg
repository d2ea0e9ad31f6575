# HEHPA-HIL the sensor readings of one sample.
# Generated from io_bridge/bus_schema.json (hehpa-emu idl --ros2-dir). Do not edit.
uint32 counter  # sequence number of the sample, +1 each (a repeated one is rejected)
uint32 step  # the sample the readings belong to (Status_.step)
float64 x_p  # [m] piston position
float64 v_p  # [m/s] piston velocity
float64 p_b  # [Pa] brake chamber pressure
float64 p_s  # [Pa] supply pressure
float64 x_sv  # [m] servo spool position
float64 dx_sv  # [m/s] servo spool velocity
float64 x_pc  # [m] pressure-control spool position
float64 dx_pc  # [m/s] pressure-control spool velocity
float64 a_p  # [m/s^2] piston acceleration
