# hehpa_apps: runs, traces, summaries, plots and the command line; hehpa-emu is a thin main over it.
hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/plot_trace_script.cpp"
                 "${CMAKE_CURRENT_SOURCE_DIR}/plot/plot_trace.py" PlotTraceScript)
hehpa_embed_file("${CMAKE_CURRENT_BINARY_DIR}/plot_campaign_script.cpp"
                 "${CMAKE_CURRENT_SOURCE_DIR}/plot/plot_campaign.py" PlotCampaignScript)

add_library(hehpa_apps
  src/session.cpp
  src/async_sink.cpp
  src/bus_driver.cpp
  src/controller_node.cpp
  src/trace.cpp
  src/plots.cpp
  src/cli_common.cpp
  src/cli.cpp
  src/ctrl_cli.cpp
  src/campaign.cpp
  "${CMAKE_CURRENT_BINARY_DIR}/plot_trace_script.cpp"
  "${CMAKE_CURRENT_BINARY_DIR}/plot_campaign_script.cpp")
add_library(hehpa::apps ALIAS hehpa_apps)
target_include_directories(hehpa_apps PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
find_package(Threads REQUIRED)
target_link_libraries(hehpa_apps PUBLIC hehpa::controller_ref hehpa::profiles hehpa::io_bridge hehpa::fault_injection
                                 Threads::Threads
                                 PRIVATE CLI11::CLI11)

# hehpa-emu is static: it starts in a third of the time of a dynamic executable that loads Cyclone
# DDS and its dependencies (7 ms against 20 ms for a one-step run), which counts when campaigns start
# thousands of runs. Its twin hehpa-emu-dds carries the DDS transport; hehpa-emu hands --dds runs to
# it. Sanitizers need the dynamic runtime.
add_executable(hehpa-emu hehpa_emu/main.cpp)
target_link_libraries(hehpa-emu PRIVATE hehpa::apps)
if(HEHPA_STATIC_CLI AND NOT HEHPA_SANITIZE AND NOT HEHPA_TSAN)
  target_link_options(hehpa-emu PRIVATE -static)
endif()
add_executable(hehpa-emu-dds hehpa_emu/main.cpp)
target_compile_definitions(hehpa-emu-dds PRIVATE HEHPA_WITH_DDS=1)
target_link_libraries(hehpa-emu-dds PRIVATE hehpa::apps hehpa::io_bridge_dds)
add_executable(hehpa-ctrl hehpa_ctrl/main.cpp)
target_link_libraries(hehpa-ctrl PRIVATE hehpa::apps hehpa::io_bridge_dds)
