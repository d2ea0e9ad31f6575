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
  src/log.cpp)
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
# The logger uses spdlog (Debian's libspdlog-dev) header-only; its defines stay in its own file.
find_package(spdlog 1.10 REQUIRED)
set_source_files_properties(src/log.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(hehpa_hil PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
find_package(Threads REQUIRED)
target_link_libraries(hehpa_hil PUBLIC hehpa::controller_ref hehpa::profiles hehpa::io_bridge hehpa::fault_injection
                                       Threads::Threads)
