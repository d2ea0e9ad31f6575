cmake_minimum_required(VERSION 3.20)
project(hehpa_hil VERSION 0.1.0 DESCRIPTION "HEHPA hardware-in-the-loop plant emulator" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HEHPA_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HEHPA_TSAN "Build everything with ThreadSanitizer" OFF)
option(HEHPA_WERROR "Treat compiler warnings as errors" OFF)
option(HEHPA_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HEHPA_BUILD_BENCHMARKS "Build the benchmarks" ON)

include(cmake/HehpaBuildOptions.cmake)
include(cmake/HehpaEmbedFile.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvode arkode nvecserial sunmatrixdense sunlinsoldense)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 REQUIRED)

# Dependencies point inward: apps -> {controller_ref, profiles} -> emulator.
add_subdirectory(emulator)
add_subdirectory(profiles)
add_subdirectory(controller_ref)
add_subdirectory(apps)

