cmake_minimum_required(VERSION 3.25)
project(tractor_slip_hil VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(HIL_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(HIL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(HIL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(HIL_FUZZ "Build the libFuzzer targets of test/fuzz (clang; scripts/fuzz.sh)" OFF)
option(HIL_UNITY_BUILD "Compile the hil command line as one translation unit (faster on 2 cores)" ON)
option(HIL_PYTHON "Build the Python package's extension module (pip install . turns it on)" OFF)
if(HIL_PYTHON)
  # The libraries go into a shared module.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

include(cmake/Warnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
# msgpack-c (header-only) packs the UDP CAN bus's datagrams; its CMake target asks for Boost's headers.
find_package(Boost REQUIRED)
find_package(msgpack CONFIG REQUIRED)

# Absolute path of the source tree, so that programs and tests find config/ wherever they run.
set(HIL_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")

# The Python of the build folder's venv (scripts/setup.sh makes it): cantools and mcap, which
# Debian does not package. `hil export` runs its MCAP writer with it; bridge_codec_vs_cantools
# checks the CAN codec with it. Nothing is downloaded by the build.
set(HIL_CANTOOLS_PYTHON "${CMAKE_BINARY_DIR}/venv/bin/python" CACHE FILEPATH
    "Python of the build's venv (scripts/setup.sh: cantools, mcap)")

# Layers, each using only those above it in this list (docs/architecture.md).
add_subdirectory(runtime)
add_subdirectory(sdk)
add_subdirectory(bridge)
add_subdirectory(plant)
add_subdirectory(ecu)
add_subdirectory(tools)
if(HIL_PYTHON)
  add_subdirectory(python)
endif()

if(HIL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(test)
endif()
if(HIL_BUILD_TESTS OR HIL_FUZZ)
  add_subdirectory(test/fuzz)
endif()
