# SPDX-License-Identifier: Apache-2.0
# hehpa_embed_file(<output.cpp> <input file> <C++ function name> NAMESPACE <ns>)
# Generates a translation unit defining `std::string_view <ns>::<name>()` that returns the file's
# bytes, so the binaries carry their data (reference parameters, bus schema, plot scripts) and need
# no source tree at run time. <ns> is the embedding module's, e.g. hehpa::emulator::embedded.
# configure_file() makes CMake re-run, and the file regenerate, whenever the input changes.
function(hehpa_embed_file output input function_name)
  cmake_parse_arguments(EMBED "" "NAMESPACE" "" ${ARGN})
  if(NOT EMBED_NAMESPACE)
    message(FATAL_ERROR "hehpa_embed_file(${function_name}): NAMESPACE is required")
  endif()
  set(HEHPA_EMBED_NAMESPACE "${EMBED_NAMESPACE}")
  file(READ "${input}" HEHPA_EMBED_CONTENT HEX)
  string(LENGTH "${HEHPA_EMBED_CONTENT}" _hex_length)
  math(EXPR _byte_count "${_hex_length} / 2")
  string(REGEX REPLACE "([0-9a-f][0-9a-f])" "'\\\\x\\1'," HEHPA_EMBED_BYTES "${HEHPA_EMBED_CONTENT}")
  set(HEHPA_EMBED_FUNCTION "${function_name}")
  set(HEHPA_EMBED_SIZE "${_byte_count}")
  configure_file("${PROJECT_SOURCE_DIR}/cmake/embedded_file.cpp.in" "${output}" @ONLY)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${input}")
endfunction()
