# GoogleTest suites, one executable per area; ctest runs each test case as its own process.
include(GoogleTest)

add_library(hehpa_test_support STATIC test_support.cpp)
target_link_libraries(hehpa_test_support PUBLIC GTest::gtest GTest::gmock hehpa::build_options)
target_compile_definitions(hehpa_test_support PUBLIC
  HEHPA_EMU_PATH="$<TARGET_FILE:hehpa-emu>"
  HEHPA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

function(hehpa_add_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE hehpa_test_support GTest::gmock_main ${ARGN})
  add_dependencies(${name} hehpa-emu)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

hehpa_add_test(parameters_test hehpa::emulator)
hehpa_add_test(plant_model_test hehpa::emulator)
hehpa_add_test(integrator_test hehpa::apps SUNDIALS::arkode_static SUNDIALS::nvecserial_static)
hehpa_add_test(controller_test hehpa::apps)
hehpa_add_test(profiles_test hehpa::profiles)
hehpa_add_test(cli_test nlohmann_json::nlohmann_json)

hehpa_add_test(sensors_test hehpa::emulator)
