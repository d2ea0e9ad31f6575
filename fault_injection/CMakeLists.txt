# SPDX-License-Identifier: Apache-2.0
# hehpa_fault_injection: scenario files (YAML) and the injector that applies them to a run.
add_library(hehpa_fault_injection
  src/scenario.cpp
  src/injector.cpp
  src/campaign_spec.cpp)
add_library(hehpa::fault_injection ALIAS hehpa_fault_injection)
hehpa_cold_sources(src/scenario.cpp src/campaign_spec.cpp)
target_include_directories(hehpa_fault_injection PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
# yaml-cpp's archive, so hehpa-emu stays one static executable (Debian's CMake package names only the
# shared library).
find_library(HEHPA_YAML_CPP_ARCHIVE NAMES libyaml-cpp.a)
if(HEHPA_YAML_CPP_ARCHIVE)
  target_link_libraries(hehpa_fault_injection PUBLIC hehpa::emulator PRIVATE "${HEHPA_YAML_CPP_ARCHIVE}")
else()
  find_package(yaml-cpp 0.7 REQUIRED)
  target_link_libraries(hehpa_fault_injection PUBLIC hehpa::emulator PRIVATE yaml-cpp)
endif()
