# SPDX-License-Identifier: Apache-2.0
# hehpa_apps: the front door: one file per subcommand of hehpa-emu, hehpa-ctrl's command line, the
# run outputs (trace, summary, terminal report) and the plots; hehpa-emu is a thin main over it.
hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/plot_trace_script.cpp"
                 "${CMAKE_CURRENT_SOURCE_DIR}/plot/plot_trace.py" PlotTraceScript NAMESPACE hehpa::apps::embedded)
hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/plot_campaign_script.cpp"
                 "${CMAKE_CURRENT_SOURCE_DIR}/plot/plot_campaign.py" PlotCampaignScript NAMESPACE hehpa::apps::embedded)

add_library(hehpa_apps
  src/cli_common.cpp
  src/run_outputs.cpp
  src/hehpa_emu.cpp
  src/sim_command.cpp
  src/run_command.cpp
  src/params_command.cpp
  src/bench_command.cpp
  src/bus_load_command.cpp
  src/contract_commands.cpp
  src/campaign_commands.cpp
  src/hehpa_ctrl.cpp
  src/plots.cpp
  "${CMAKE_CURRENT_BINARY_DIR}/plot_trace_script.cpp"
  "${CMAKE_CURRENT_BINARY_DIR}/plot_campaign_script.cpp")
add_library(hehpa::apps ALIAS hehpa_apps)
target_include_directories(hehpa_apps PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                      PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(hehpa_apps PUBLIC hehpa::campaign PRIVATE CLI11::CLI11)
hehpa_cold_code(hehpa_apps)
hehpa_unity(hehpa_apps)

# hehpa-emu is static: it starts in a third of the time of a dynamic executable that loads Cyclone
# DDS and its dependencies (7 ms against 20 ms for a one-step run), which counts when campaigns start
# thousands of runs. Its twin hehpa-emu-dds carries the DDS transport; hehpa-emu hands --dds runs to
# it. Sanitizers need the dynamic runtime.
add_executable(hehpa-emu hehpa_emu/main.cpp)
target_link_libraries(hehpa-emu PRIVATE hehpa::apps)
if(HEHPA_STATIC_CLI AND NOT HEHPA_SANITIZE AND NOT HEHPA_TSAN)
  target_link_options(hehpa-emu PRIVATE -static)
endif()
set(hehpa_programs hehpa-emu)
if(HEHPA_LIVE)
  target_compile_definitions(hehpa-emu PRIVATE HEHPA_WITH_LIVE=1)
  target_link_libraries(hehpa-emu PRIVATE hehpa::hil_live)
endif()
if(HEHPA_DDS)  # off in the main job's build (CMakePresets.json "main"): no Cyclone DDS to install
  add_executable(hehpa-emu-dds hehpa_emu/main.cpp)
  target_compile_definitions(hehpa-emu-dds PRIVATE HEHPA_WITH_DDS=1)
  target_link_libraries(hehpa-emu-dds PRIVATE hehpa::apps hehpa::io_bridge_dds)
  if(HEHPA_LIVE)
    target_compile_definitions(hehpa-emu-dds PRIVATE HEHPA_WITH_LIVE=1)
    target_link_libraries(hehpa-emu-dds PRIVATE hehpa::hil_live)
  endif()
  if(HEHPA_HDF5)
    target_compile_definitions(hehpa-emu-dds PRIVATE HEHPA_WITH_HDF5=1)
    target_link_libraries(hehpa-emu-dds PRIVATE hehpa::hil_hdf5)
  endif()
  add_executable(hehpa-ctrl hehpa_ctrl/main.cpp)
  target_link_libraries(hehpa-ctrl PRIVATE hehpa::apps hehpa::io_bridge_dds)
  list(APPEND hehpa_programs hehpa-emu-dds hehpa-ctrl)
endif()

# cmake --install: the programs and hehpa-vcan-run (a user's CI runs campaigns under it).
include(GNUInstallDirs)
install(TARGETS ${hehpa_programs} RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
install(PROGRAMS "${PROJECT_SOURCE_DIR}/scripts/hehpa-vcan-run" DESTINATION "${CMAKE_INSTALL_BINDIR}")
