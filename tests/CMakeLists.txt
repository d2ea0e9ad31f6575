# SPDX-License-Identifier: Apache-2.0
# The tests mirror the modules: tests/<module>/ holds the tests of <module>, built into one GoogleTest
# binary <module>_test; tests that need a kernel CAN stack or DDS participants are in <module>_vcan_test
# and <module>_dds_test, labelled so that the test presets can run them where they can run. ctest runs
# each test case as its own process. A module's tests may use hil (the reference parameter set, a
# closed-loop run) as a fixture to produce realistic inputs; what they check is their module's fact.
include(GoogleTest)

add_library(hehpa_test_support STATIC support/test_support.cpp)
target_include_directories(hehpa_test_support PUBLIC support)
target_link_libraries(hehpa_test_support PUBLIC GTest::gtest GTest::gmock hehpa::build_options)
hehpa_cold_code(hehpa_test_support)
target_compile_definitions(hehpa_test_support PUBLIC
  HEHPA_EMU_PATH="$<TARGET_FILE:hehpa-emu>"
  HEHPA_CTRL_PATH="$<TARGET_FILE:hehpa-ctrl>"
  HEHPA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# hehpa_add_test(name SOURCES file.cpp... [LIBRARIES lib...] [LABELS label...])
function(hehpa_add_test name)
  cmake_parse_arguments(TEST "" "" "SOURCES;LIBRARIES;LABELS" ${ARGN})
  add_executable(${name} ${TEST_SOURCES})
  target_link_libraries(${name} PRIVATE hehpa_test_support GTest::gmock_main ${TEST_LIBRARIES})
  hehpa_cold_code(${name})
  hehpa_unity(${name})  # a binary's test files share GoogleTest's headers: parsed once
  add_dependencies(${name} hehpa-emu hehpa-emu-dds hehpa-ctrl)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS "${TEST_LABELS}")
endfunction()

hehpa_add_test(emulator_test LIBRARIES hehpa::hil SUNDIALS::arkode_static SUNDIALS::nvecserial_static SOURCES
  emulator/plant_model_test.cpp emulator/integrator_test.cpp emulator/sensors_test.cpp)
# The integrator's own kernels (the 8x8 inversion) are tested where they are, behind the public API.
target_include_directories(emulator_test PRIVATE "${PROJECT_SOURCE_DIR}/emulator/src")
hehpa_add_test(io_bridge_test LIBRARIES hehpa::io_bridge SOURCES
  io_bridge/codec_test.cpp io_bridge/dbc_test.cpp io_bridge/idl_test.cpp)
hehpa_add_test(fault_injection_test LIBRARIES hehpa::hil SOURCES fault_injection/fault_injection_test.cpp)
hehpa_add_test(controller_ref_test LIBRARIES hehpa::hil SOURCES controller_ref/controller_test.cpp)
hehpa_add_test(profiles_test LIBRARIES hehpa::hil SOURCES profiles/profiles_test.cpp)
hehpa_add_test(hil_test LIBRARIES hehpa::hil SOURCES
  hil/parameter_set_test.cpp hil/bus_fault_gate_test.cpp hil/async_sink_test.cpp hil/protocol_test.cpp hil/link_cases.cpp
  hil/session_test.cpp hil/trace_csv_test.cpp hil/metrics_test.cpp)
if(HEHPA_LIVE)
  hehpa_add_test(hil_live_test LIBRARIES hehpa::hil_live SOURCES hil/live_server_test.cpp)
endif()
hehpa_add_test(campaign_test LIBRARIES hehpa::campaign SOURCES campaign/campaign_test.cpp)
hehpa_add_test(apps_test LIBRARIES nlohmann_json::nlohmann_json SOURCES apps/cli_test.cpp apps/golden_test.cpp)

# On a real kernel CAN stack: vcan0 must exist (scripts/vcan-tests.sh provides it, in UML if need be).
hehpa_add_test(io_bridge_vcan_test LIBRARIES hehpa::io_bridge LABELS vcan SOURCES io_bridge/socketcan_test.cpp)
hehpa_add_test(apps_vcan_test LIBRARIES nlohmann_json::nlohmann_json LABELS vcan SOURCES
  apps/vcan_cli_test.cpp apps/vcan_campaign_test.cpp)
# DDS participants: only in a private network namespace or under the loopback-only configuration
# (scripts/dds-tests.sh runs them so, one at a time).
hehpa_add_test(hil_dds_test LIBRARIES hehpa::hil hehpa::io_bridge_dds LABELS dds SOURCES hil/dds_test.cpp hil/link_cases.cpp)
hehpa_add_test(apps_dds_test LIBRARIES nlohmann_json::nlohmann_json LABELS dds SOURCES apps/dds_cli_test.cpp)

# hehpa-vcan-run as a user's CI runs it (natively where the kernel has vcan, else in User Mode Linux).
add_test(NAME VcanRunTest.GivesTheInterfacesTheCallersDirectoryAndEnvironmentAndReturnsTheStatus
         COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/apps/vcan_run_test.sh" "${PROJECT_SOURCE_DIR}/scripts/hehpa-vcan-run")
set_tests_properties(VcanRunTest.GivesTheInterfacesTheCallersDirectoryAndEnvironmentAndReturnsTheStatus
                     PROPERTIES TIMEOUT 300)

# About 2800 bad inputs by class (flags, --set, parameter files, scenarios, CSV, campaign specs, result
# files, output paths): each must be a clean error (its exit code, a message naming what was wrong)
# that leaves an earlier run's outputs as they were; under ASan a crash is a sanitizer report.
# Under the sanitizers a process start costs about 0.2 s: every 8th case of each large class there.
if(HEHPA_SANITIZE)
  set(hostile_sample --every 8)
endif()
add_test(NAME HostileInputTest.EveryBadInputIsACleanErrorThatLosesNothing
         COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/apps/hostile_inputs.py" "$<TARGET_FILE:hehpa-emu>"
                 "$<TARGET_FILE:hehpa-ctrl>" "${PROJECT_SOURCE_DIR}" --jobs 2 ${hostile_sample})
set_tests_properties(HostileInputTest.EveryBadInputIsACleanErrorThatLosesNothing PROPERTIES TIMEOUT 900)

# A campaign's report in headless Chromium (one file, every image decoded, its tables rendered; the
# screenshot kept in test-artifacts/), report.md, and results.jsonl in pandas with numeric columns.
add_test(NAME ReportTest.RendersInChromiumAsOneFileWithItsImagesAndReadsInPandas
         COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/campaign/report_in_browser.py" "$<TARGET_FILE:hehpa-emu>"
                 "${CMAKE_BINARY_DIR}/test-artifacts")
set_tests_properties(ReportTest.RendersInChromiumAsOneFileWithItsImagesAndReadsInPandas PROPERTIES TIMEOUT 600)

# The ROS 2 messages through ROS 2's own rosidl_adapter and rosidl_parser (python3-rosidl), member for
# member against the structs of io_bridge/hehpa.idl that the DDS transport registers under --ros2-names.
add_test(NAME Ros2MessagesTest.RosidlReadsTheMessagesAndTheyMatchTheDdsTypesMemberForMember
         COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/io_bridge/ros2_messages.py" "${PROJECT_SOURCE_DIR}")

# trace.h5 and trace.mat read by h5py, scipy.io.loadmat and pandas against trace.csv of the same run, bit for bit; --trace-every; a
# kill -9 in a real-time run leaves a file that opens with every flushed row.
if(HEHPA_HDF5)
  add_test(NAME TraceFormatTest.Hdf5AndMatHoldTheCsvBitForBitDecimationKeepsFaultEdgesHdf5SurvivesAKill
           COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/hil/trace_formats.py" "$<TARGET_FILE:hehpa-emu>"
                   "${PROJECT_SOURCE_DIR}")
  set_tests_properties(TraceFormatTest.Hdf5AndMatHoldTheCsvBitForBitDecimationKeepsFaultEdgesHdf5SurvivesAKill
                       PROPERTIES TIMEOUT 300)
endif()

# The live view (--live) through clients no one here wrote: Foxglove's @foxglove/ws-protocol client
# and Chromium driven by puppeteer-core (npm, tests/live: scripts/setup.sh runs npm ci there). Real
# time, and the first compares execution percentiles with and without a stalled client: run alone.
if(HEHPA_LIVE)
  find_program(HEHPA_NODE node REQUIRED)
  add_test(NAME LiveTest.FoxgloveClientGetsTheTracesValuesCommandsNeedTheTokenAStalledClientCostsNothing
           COMMAND "${HEHPA_NODE}" "${CMAKE_CURRENT_SOURCE_DIR}/live/foxglove_client.mjs" "$<TARGET_FILE:hehpa-emu>"
                   "${PROJECT_SOURCE_DIR}")
  add_test(NAME LivePanelTest.ChromiumPlotsTheRunLiveAndAFaultButtonNeedsTheToken
           COMMAND "${HEHPA_NODE}" "${CMAKE_CURRENT_SOURCE_DIR}/live/panel_in_chromium.mjs" "$<TARGET_FILE:hehpa-emu>"
                   "${PROJECT_SOURCE_DIR}" "${CMAKE_BINARY_DIR}/test-artifacts")
  set_tests_properties(LiveTest.FoxgloveClientGetsTheTracesValuesCommandsNeedTheTokenAStalledClientCostsNothing
                       LivePanelTest.ChromiumPlotsTheRunLiveAndAFaultButtonNeedsTheToken
                       PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
endif()

# README true to every flag: each --help flag documented in its program's section, each flag the README
# names taken by a program (or quoted from a tool it names).
add_test(NAME ReadmeTest.EveryHelpFlagIsDocumentedAndEveryDocumentedFlagExists
         COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/apps/readme_flags.py" "$<TARGET_FILE:hehpa-emu>"
                 "$<TARGET_FILE:hehpa-ctrl>" "${PROJECT_SOURCE_DIR}/README.md")

# The module graph (docs/architecture.md): every include points inward, and the check can fail.
add_test(NAME LayeringTest.EveryIncludePointsInward COMMAND "${PROJECT_SOURCE_DIR}/scripts/check-layering.sh")
add_test(NAME LayeringTest.SiblingAndOutwardIncludesFail COMMAND "${PROJECT_SOURCE_DIR}/scripts/check-layering.sh" --self-test)
