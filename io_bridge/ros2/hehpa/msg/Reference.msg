# HEHPA-HIL the reference of the coming control sample from the run's profile, sent every control period before its sensors.
# Generated from io_bridge/bus_schema.json (hehpa-emu idl --ros2-dir). Do not edit.
uint32 counter  # sequence number of the sample, +1 each (a repeated one is rejected)
uint32 step  # the sample it is the reference of (Status_.step, whose reference_sent is set)
float64 x_t  # [m] target position
float64 v_t  # [m/s] target velocity
float64 a_t  # [m/s^2] target acceleration
