# SPDX-License-Identifier: Apache-2.0
# hehpa_emulator: the pure plant model, its parameters, the integrators (ROS34PW2, CVODE) and the fixed-step runtime.
hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/reference_parameters_json.cpp"
                 "${PROJECT_SOURCE_DIR}/params/hehpa_reference.json" ReferenceParametersJson
                 NAMESPACE hehpa::emulator::embedded)

# The version and source commit (emulator/build_info.h), regenerated at every build.
add_custom_target(hehpa_build_info
  COMMAND "${CMAKE_COMMAND}" -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp
          -DVERSION=${PROJECT_VERSION} -DBUILD_TYPE=${CMAKE_BUILD_TYPE} -P "${PROJECT_SOURCE_DIR}/cmake/HehpaBuildInfo.cmake"
  BYPRODUCTS "${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp"
  COMMENT "build info (version, commit)")

add_library(hehpa_emulator
  src/parameters.cpp
  src/parameter_schema.cpp
  src/input_file.cpp
  src/plant_model.cpp
  src/plant_integrator.cpp
  src/rosenbrock_w.cpp
  src/plant_runtime.cpp
  src/sensors.cpp
  src/step_clock.cpp
  src/waveforms.cpp
  src/realtime.cpp
  src/eigen_dense_solver.cpp
  src/fast_serial_vector.cpp
  "${CMAKE_CURRENT_BINARY_DIR}/reference_parameters_json.cpp"
  "${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp")
add_library(hehpa::emulator ALIAS hehpa_emulator)
add_dependencies(hehpa_emulator hehpa_build_info)
hehpa_cold_sources(src/parameters.cpp src/parameter_schema.cpp src/input_file.cpp)
# The model and the integrator never read errno: sqrt becomes one instruction without a call for the
# errno branch. Results are unchanged bit for bit (only errno is not set).
set_source_files_properties(src/plant_model.cpp src/rosenbrock_w.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
target_include_directories(hehpa_emulator PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                          PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
# SUNDIALS' static archives, so hehpa-emu can be one static executable. Debian's
# SUNDIALS::sunlinsoldense_static names the *shared* sunmatrixdense as its dependency, which a static
# link cannot take: that archive is linked by path, ahead of the matrix module it needs.
target_link_libraries(hehpa_emulator
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json hehpa::build_options
  PRIVATE SUNDIALS::cvode_static SUNDIALS::nvecserial_static
          "$<TARGET_FILE:SUNDIALS::sunlinsoldense_static>" SUNDIALS::sunmatrixdense_static)
