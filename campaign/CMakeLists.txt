# SPDX-License-Identifier: Apache-2.0
# hehpa_campaign: the fault-campaign runner (forked workers, results file, resume, shards, merge)
# and its report (text, JSON, HTML); plots are drawn through a port the front end implements.
add_library(hehpa_campaign src/runner.cpp src/results_file.cpp src/report.cpp src/controller_process.cpp
                           src/axis_values.cpp)
add_library(hehpa::campaign ALIAS hehpa_campaign)
target_include_directories(hehpa_campaign PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                          PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(hehpa_campaign PUBLIC hehpa::hil)
hehpa_cold_code(hehpa_campaign)
hehpa_unity(hehpa_campaign)
