# SPDX-License-Identifier: Apache-2.0
# libFuzzer targets (clang only; scripts/fuzz.sh builds them with ASan + UBSan and runs each for a
# bounded time). The libraries they link are instrumented for coverage by HEHPA_FUZZ.
function(hehpa_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

hehpa_add_fuzzer(can_frame_fuzzer hehpa::io_bridge)
hehpa_add_fuzzer(schema_fuzzer hehpa::io_bridge)
hehpa_add_fuzzer(scenario_fuzzer hehpa::hil)
hehpa_add_fuzzer(parameter_fuzzer hehpa::hil)
hehpa_add_fuzzer(csv_fuzzer hehpa::profiles)
hehpa_add_fuzzer(campaign_axis_fuzzer hehpa::hil)
hehpa_add_fuzzer(live_client_fuzzer hehpa::hil)
