# hehpa_controller_ref: the paper's multiphase FTSMC/ISMC controller and the conventional SMC baseline.
add_library(hehpa_controller_ref src/sliding_mode.cpp src/reference_controller.cpp)
add_library(hehpa::controller_ref ALIAS hehpa_controller_ref)
target_include_directories(hehpa_controller_ref PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(hehpa_controller_ref PUBLIC hehpa::emulator)
