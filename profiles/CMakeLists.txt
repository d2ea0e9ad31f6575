# SPDX-License-Identifier: Apache-2.0
# hehpa_profiles: reference profiles, the composite disturbance, recorded valve inputs, and the
# parameter file's section "scenario" (the run's set-up). Example fault scenarios and campaigns live
# beside it (scenarios/, campaigns/).
add_library(hehpa_profiles src/profiles.cpp src/csv_table.cpp src/parameters.cpp)
add_library(hehpa::profiles ALIAS hehpa_profiles)
hehpa_cold_sources(src/parameters.cpp src/csv_table.cpp)
target_include_directories(hehpa_profiles PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                          PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(hehpa_profiles PUBLIC hehpa::emulator)
