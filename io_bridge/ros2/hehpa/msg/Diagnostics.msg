# HEHPA-HIL receive-side rejection counters of the plant, by reason (saturate at 255).
# Generated from io_bridge/bus_schema.json (hehpa-emu idl --ros2-dir). Do not edit.
uint32 counter  # sequence number of the sample, +1 each (a repeated one is rejected)
uint8 rejected_length  # frames of a known id with the wrong length
uint8 rejected_crc  # frames whose CRC-8 does not match
uint8 rejected_counter  # frames with a repeated, skipped or invalid alive counter
uint8 rejected_range  # frames with a signal outside its min..max
uint8 rejected_unknown_id  # frames of an id the schema does not define
uint8 overruns  # realtime steps that missed their deadline
