# SPDX-License-Identifier: Apache-2.0
# GoogleTest suites, one executable per area; ctest runs each test case as its own process.
include(GoogleTest)

add_library(hehpa_test_support STATIC test_support.cpp)
target_link_libraries(hehpa_test_support PUBLIC GTest::gtest GTest::gmock hehpa::build_options)
hehpa_cold_code(hehpa_test_support)
target_compile_definitions(hehpa_test_support PUBLIC
  HEHPA_EMU_PATH="$<TARGET_FILE:hehpa-emu>"
  HEHPA_CTRL_PATH="$<TARGET_FILE:hehpa-ctrl>"
  HEHPA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# hehpa_add_test(name libraries... [SOURCES more.cpp...] [LABELS label...])
function(hehpa_add_test name)
  cmake_parse_arguments(TEST "" "" "LABELS;SOURCES" ${ARGN})
  add_executable(${name} ${name}.cpp ${TEST_SOURCES})
  target_link_libraries(${name} PRIVATE hehpa_test_support GTest::gmock_main ${TEST_UNPARSED_ARGUMENTS})
  hehpa_cold_code(${name})
  add_dependencies(${name} hehpa-emu hehpa-emu-dds hehpa-ctrl)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS "${TEST_LABELS}")
endfunction()

hehpa_add_test(parameters_test hehpa::hil)
hehpa_add_test(plant_model_test hehpa::hil)
hehpa_add_test(integrator_test hehpa::hil SUNDIALS::arkode_static SUNDIALS::nvecserial_static)
hehpa_add_test(controller_test hehpa::hil)
hehpa_add_test(profiles_test hehpa::hil)
hehpa_add_test(cli_test nlohmann_json::nlohmann_json)
hehpa_add_test(golden_test nlohmann_json::nlohmann_json)
hehpa_add_test(codec_test hehpa::io_bridge)
hehpa_add_test(dbc_test hehpa::io_bridge)
hehpa_add_test(protocol_test hehpa::hil SOURCES link_cases.cpp)
hehpa_add_test(idl_test hehpa::io_bridge)
hehpa_add_test(bus_fault_gate_test hehpa::hil)
hehpa_add_test(sensors_test hehpa::hil)
hehpa_add_test(async_sink_test hehpa::hil)
hehpa_add_test(fault_injection_test hehpa::hil)
hehpa_add_test(campaign_test hehpa::campaign)
# On a real kernel CAN stack: vcan0 must exist (scripts/vcan-tests.sh provides it, in UML if need be).
hehpa_add_test(socketcan_test hehpa::io_bridge LABELS vcan)
hehpa_add_test(vcan_cli_test nlohmann_json::nlohmann_json LABELS vcan)
# DDS participants: only in a private network namespace or under the loopback-only configuration
# (scripts/dds-tests.sh runs them so, one at a time).
hehpa_add_test(dds_test hehpa::hil hehpa::io_bridge_dds SOURCES link_cases.cpp LABELS dds)
hehpa_add_test(dds_cli_test nlohmann_json::nlohmann_json LABELS dds)

# The module graph (docs/architecture.md): every include points inward, and the check can fail.
add_test(NAME LayeringTest.EveryIncludePointsInward COMMAND "${PROJECT_SOURCE_DIR}/scripts/check-layering.sh")
add_test(NAME LayeringTest.SiblingAndOutwardIncludesFail COMMAND "${PROJECT_SOURCE_DIR}/scripts/check-layering.sh" --self-test)
