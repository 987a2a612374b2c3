# A PI slip controller in C99, built against an installed controller SDK:
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=<sdk prefix> && cmake --build build
#   hil offline --scenario config/scenarios/paper_a_soil_pulse_50s.toml --controller plugin:build/pi_c.so
cmake_minimum_required(VERSION 3.25)
project(hil_example_pi_c VERSION 0.1.0 LANGUAGES C)

find_package(HilControllerSdk 0.1 REQUIRED)

hil_add_controller(pi_c SOURCES pi.c)
set_target_properties(pi_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(pi_c PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion)
endif()
