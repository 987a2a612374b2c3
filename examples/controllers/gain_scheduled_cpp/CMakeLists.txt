# A gain-scheduled PI / PID slip controller in C++17, built against an installed controller SDK:
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=<sdk prefix> && cmake --build build
#   hil offline ... --controller plugin:build/gain_scheduled.so                       (gain-scheduled)
#   hil offline ... --controller "plugin:build/gain_scheduled.so#gain-scheduled-pid"  (the PID variant)
cmake_minimum_required(VERSION 3.25)
project(hil_example_gain_scheduled VERSION 0.1.0 LANGUAGES CXX)

find_package(HilControllerSdk 0.1 REQUIRED)

hil_add_controller(gain_scheduled SOURCES gain_scheduled.cpp)
set_target_properties(gain_scheduled PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(gain_scheduled PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion)
endif()
