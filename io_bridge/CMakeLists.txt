# hehpa_io_bridge: the bus contract (bus_schema.json, compiled in), codecs, the DBC generator, the
# HEHPA protocol endpoints, and the CAN transports (SocketCAN, in-memory loopback, candump logging).
hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/bus_schema_json.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/bus_schema.json"
                 BusSchemaJson NAMESPACE hehpa::bus::embedded)

add_library(hehpa_io_bridge
  src/bus_schema.cpp
  src/codec.cpp
  src/dbc.cpp
  src/protocol.cpp
  src/loopback_bus.cpp
  src/socketcan.cpp
  src/can_log.cpp
  src/bus_load.cpp
  "${CMAKE_CURRENT_BINARY_DIR}/bus_schema_json.cpp")
add_library(hehpa::io_bridge ALIAS hehpa_io_bridge)
target_include_directories(hehpa_io_bridge PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(hehpa_io_bridge PUBLIC hehpa::emulator)
