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
