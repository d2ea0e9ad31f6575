# SPDX-License-Identifier: Apache-2.0
# Warnings and sanitizers for every target of the project, through one interface target.
add_library(hehpa_build_options INTERFACE)
add_library(hehpa::build_options ALIAS hehpa_build_options)
target_compile_options(hehpa_build_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow $<$<COMPILE_LANGUAGE:CXX>:-Wnon-virtual-dtor -Wold-style-cast>)
# GCC 12 reports a false -Wrestrict on "literal" + std::string&& at -O2 (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12
   AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(hehpa_build_options INTERFACE -Wno-restrict)
endif()
if(HEHPA_WERROR)
  target_compile_options(hehpa_build_options INTERFACE -Werror)
endif()

if(HEHPA_SANITIZE AND HEHPA_TSAN)
  message(FATAL_ERROR "HEHPA_SANITIZE and HEHPA_TSAN cannot be combined: build them in separate trees")
endif()
if(HEHPA_SANITIZE)
  # -fno-sanitize-recover makes every UBSan finding fatal, so a finding fails the test that hit it.
  set(_hehpa_san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_compile_options(hehpa_build_options INTERFACE ${_hehpa_san})
  target_link_options(hehpa_build_options INTERFACE ${_hehpa_san})
endif()
if(HEHPA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HEHPA_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  target_compile_options(hehpa_build_options INTERFACE -fsanitize=fuzzer-no-link)
endif()
if(HEHPA_TSAN)
  set(_hehpa_tsan -fsanitize=thread -fno-omit-frame-pointer)
  target_compile_options(hehpa_build_options INTERFACE ${_hehpa_tsan})
  target_link_options(hehpa_build_options INTERFACE ${_hehpa_tsan})
endif()

# hehpa_cold_code(<target>): code off the simulation's hot path (command lines, reports, test bodies),
# built at -O1 in a Release build: the header-only libraries it uses (CLI11, nlohmann/json, GoogleTest)
# compile in about half the time, and nothing it does is measured. The libraries that step the plant
# keep the build type's optimization.
function(hehpa_cold_code target)
  target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-O1>)
endfunction()
# hehpa_cold_sources(<file>...): the same for single files of a library: set-up code that reads JSON
# or YAML (parameter and scenario files, the bus schema) and writes reports. Call it in the
# CMakeLists.txt that adds the files. The golden test proves the outputs do not change with it.
function(hehpa_cold_sources)
  set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Release>:-O1>")
endfunction()


# hehpa_unity(<target>): the target's files compiled in batches as single translation units, so the
# header-only libraries they share (CLI11, nlohmann/json, Eigen through the plant's state) are parsed
# and instantiated once per batch instead of once per file: the modules above the emulator are many
# small files over the same heavy headers.
function(hehpa_unity target)
  set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 16)
endfunction()
