# SPDX-License-Identifier: Apache-2.0
# hehpa_controller_ref: the paper's multiphase FTSMC/ISMC controller, the conventional SMC baseline,
# and the parameter file's section "controller".
add_library(hehpa_controller_ref src/sliding_mode.cpp src/reference_controller.cpp src/parameters.cpp)
add_library(hehpa::controller_ref ALIAS hehpa_controller_ref)
hehpa_cold_sources(src/parameters.cpp)
target_include_directories(hehpa_controller_ref PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(hehpa_controller_ref PUBLIC hehpa::emulator PRIVATE nlohmann_json::nlohmann_json)
