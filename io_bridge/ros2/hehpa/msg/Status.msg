# HEHPA-HIL sent after the sensor frames of every step: they (and the Reference frames before them, when reference_sent) belong to sample `step`.
# Generated from io_bridge/bus_schema.json (hehpa-emu idl --ros2-dir). Do not edit.
uint32 counter  # sequence number of the sample, +1 each (a repeated one is rejected)
uint32 step  # index of the sample the sensor frames before this one carry
uint8 mode  # 0 free, 1 realtime, 2 lockstep
uint8 state  # 0 waiting for start, 1 running, 2 safe state (valves de-energised), 3 stopped
bool watchdog_tripped  # the command watchdog put the plant in its safe state
bool overrun  # the last realtime step missed its deadline
bool fault_active  # an injected fault is acting
bool reference_sent  # a Reference for this sample went out before its sensor frames (every control period)
bool accuracy_warning  # a plant step since the last sample had an integration error estimate above solver.accuracy_limit
bool corner_crossed  # a plant step since the last sample crossed a model corner the error estimate under-reads (a spool through zero or its stroke, the piston reversing)
