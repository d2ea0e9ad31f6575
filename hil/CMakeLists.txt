# SPDX-License-Identifier: Apache-2.0
# hehpa_hil: what ties the plant to a controller: the run session (the step loop), the plant's bus
# node and the controller node, the binding of a fault scenario to a run, the trace and metrics
# sinks, summary.json, and the output files every front end writes.
add_library(hehpa_hil
  src/session.cpp
  src/parameter_set.cpp
  src/plant_bus_node.cpp
  src/controller_node.cpp
  src/async_sink.cpp
  src/trace_csv.cpp
  src/metrics.cpp
  src/run_summary.cpp
  src/fault_binding.cpp
  src/bus_fault_gate.cpp
  src/junit.cpp
  src/output_files.cpp
  src/interrupt.cpp
  src/log.cpp
  src/live.cpp
  src/live_protocol.cpp)
add_library(hehpa::hil ALIAS hehpa_hil)
hehpa_cold_sources(src/parameter_set.cpp src/run_summary.cpp src/output_files.cpp)
hehpa_unity(hehpa_hil)
# hehpa_hil_hdf5: trace.h5 and trace.mat (--trace-format hdf5|mat), apart because Debian's HDF5 links
# only as a shared library: the dynamic programs (hehpa-emu-dds) carry them, and hehpa-emu hands such
# runs to them.
if(HEHPA_HDF5)
  find_package(HDF5 1.10 REQUIRED COMPONENTS C)
  add_library(hehpa_hil_hdf5 src/trace_hdf5.cpp)
  add_library(hehpa::hil_hdf5 ALIAS hehpa_hil_hdf5)
  target_link_libraries(hehpa_hil_hdf5 PUBLIC hehpa_hil PRIVATE HDF5::HDF5)
  # trace.mat (--trace-format mat), with Debian's libmatio (which links HDF5 itself).
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio>=1.5.17)
  target_sources(hehpa_hil_hdf5 PRIVATE src/trace_mat.cpp)
  target_link_libraries(hehpa_hil_hdf5 PRIVATE PkgConfig::MATIO)
endif()
# hehpa_hil_live: --live, the Foxglove WebSocket server and the web panel (websocketpp on standalone
# asio, header-only: Debian's libwebsocketpp-dev, libasio-dev). The panel's page and script, and
# uPlot from npm (hil/web: the setup script runs npm ci there), are carried inside the binary.
if(HEHPA_LIVE)
  set(_uplot "${CMAKE_CURRENT_SOURCE_DIR}/web/node_modules/uplot/dist")
  if(NOT EXISTS "${_uplot}/uPlot.iife.min.js")
    message(FATAL_ERROR "HEHPA_LIVE: ${_uplot}/uPlot.iife.min.js is missing: run scripts/setup.sh (npm ci in hil/web), "
                        "or configure with -DHEHPA_LIVE=OFF")
  endif()
  find_path(WEBSOCKETPP_INCLUDE_DIR websocketpp/server.hpp REQUIRED)
  find_path(ASIO_INCLUDE_DIR asio.hpp REQUIRED)
  set(_embedded hehpa::hil::embedded)
  hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/live_panel_html.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/web/index.html"
                   LivePanelHtml NAMESPACE ${_embedded})
  hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/live_panel_script.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/web/panel.js"
                   LivePanelScript NAMESPACE ${_embedded})
  hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/uplot_script.cpp" "${_uplot}/uPlot.iife.min.js" UplotScript
                   NAMESPACE ${_embedded})
  hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/uplot_style.cpp" "${_uplot}/uPlot.min.css" UplotStyle
                   NAMESPACE ${_embedded})
  add_library(hehpa_hil_live src/live_server.cpp "${CMAKE_CURRENT_BINARY_DIR}/live_panel_html.cpp"
                             "${CMAKE_CURRENT_BINARY_DIR}/live_panel_script.cpp" "${CMAKE_CURRENT_BINARY_DIR}/uplot_script.cpp"
                             "${CMAKE_CURRENT_BINARY_DIR}/uplot_style.cpp")
  add_library(hehpa::hil_live ALIAS hehpa_hil_live)
  target_link_libraries(hehpa_hil_live PUBLIC hehpa_hil PRIVATE hehpa_hil_websocket)
  # websocketpp 0.8's headers are not valid C++20 (template-id constructors): its one file is C++17.
  add_library(hehpa_hil_websocket OBJECT src/websocket_server.cpp)
  set_target_properties(hehpa_hil_websocket PROPERTIES CXX_STANDARD 17 POSITION_INDEPENDENT_CODE ON)
  target_include_directories(hehpa_hil_websocket SYSTEM PRIVATE "${WEBSOCKETPP_INCLUDE_DIR}" "${ASIO_INCLUDE_DIR}")
  target_compile_definitions(hehpa_hil_websocket PRIVATE ASIO_STANDALONE _WEBSOCKETPP_CPP11_STL_)
  target_link_libraries(hehpa_hil_websocket PRIVATE Threads::Threads)
endif()
# The logger uses spdlog (Debian's libspdlog-dev) header-only; its defines stay in its own file.
find_package(spdlog 1.10 REQUIRED)
set_source_files_properties(src/log.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(hehpa_hil PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
find_package(Threads REQUIRED)
target_link_libraries(hehpa_hil PUBLIC hehpa::controller_ref hehpa::profiles hehpa::io_bridge hehpa::fault_injection
                                       Threads::Threads)
