# SPDX-License-Identifier: Apache-2.0
# hehpa_io_bridge: the bus contract (bus_schema.json, compiled in), codecs, the DBC and IDL generators,
# the HEHPA protocol endpoints, the CAN transports (SocketCAN, in-memory loopback, candump logging) and
# the DDS transport (Cyclone DDS, C types from hehpa.idl by idlc).
hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/bus_schema_json.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/bus_schema.json"
                 BusSchemaJson NAMESPACE hehpa::io_bridge::embedded)
hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/dds_loopback_config.cpp"
                 "${CMAKE_CURRENT_SOURCE_DIR}/dds/cyclonedds-loopback.xml" LoopbackDdsConfigXml
                 NAMESPACE hehpa::io_bridge::embedded)


add_library(hehpa_io_bridge
  src/bus_schema.cpp
  src/codec.cpp
  src/dbc.cpp
  src/idl.cpp
  src/links.cpp
  src/protocol.cpp
  src/loopback_bus.cpp
  src/socketcan.cpp
  src/can_log.cpp
  src/bus_load.cpp
  src/message_gate.cpp
  src/dds_options.cpp
  "${CMAKE_CURRENT_BINARY_DIR}/bus_schema_json.cpp"
  "${CMAKE_CURRENT_BINARY_DIR}/dds_loopback_config.cpp")
add_library(hehpa::io_bridge ALIAS hehpa_io_bridge)
hehpa_cold_sources(src/bus_schema.cpp src/dbc.cpp src/idl.cpp src/bus_load.cpp src/dds_options.cpp)
target_include_directories(hehpa_io_bridge PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(hehpa_io_bridge PUBLIC hehpa::emulator)

# hehpa_io_bridge_dds: the DDS transport, apart because Cyclone DDS is a shared library (see
# dds_options.h). hehpa.idl is generated from the schema (hehpa-emu idl); a test keeps the two in step.
if(HEHPA_DDS)
  idlc_generate(TARGET hehpa_dds_types FILES "${CMAKE_CURRENT_SOURCE_DIR}/hehpa.idl")
  add_library(hehpa_io_bridge_dds src/dds_links.cpp)
  add_library(hehpa::io_bridge_dds ALIAS hehpa_io_bridge_dds)
  target_link_libraries(hehpa_io_bridge_dds PUBLIC hehpa::io_bridge CycloneDDS::ddsc PRIVATE hehpa_dds_types)
endif()
