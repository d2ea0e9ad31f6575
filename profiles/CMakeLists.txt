# hehpa_profiles: reference profiles, the disturbance and recorded valve inputs; the reference
# parameter set and example data files live beside it (params/, examples/).
add_library(hehpa_profiles src/profiles.cpp src/csv_table.cpp)
add_library(hehpa::profiles ALIAS hehpa_profiles)
target_include_directories(hehpa_profiles PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                          PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(hehpa_profiles PUBLIC hehpa::emulator)
