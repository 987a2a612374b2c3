# The bench's runtime layer, below plant/, ecu/, bridge/ and tools/ (docs/architecture.md):
# strict config reading and ConfigError, the one monotonic clock and deadline pacing with the
# overrun policy, timing statistics, real-time set-up, stop signals, daemon options, checked
# output files, CSV tables, JSON summaries and child processes. No plant, ECU or CAN knowledge.
find_package(nlohmann_json 3.10 REQUIRED)

add_library(hil_runtime STATIC
  src/cli.cpp
  src/clock.cpp
  src/control_socket.cpp
  src/csv.cpp
  src/daemon.cpp
  src/json.cpp
  src/output.cpp
  src/process.cpp
  src/realtime.cpp
  src/stop.cpp
  src/timing.cpp
  src/toml_reader.cpp)
target_include_directories(hil_runtime PUBLIC include)
target_compile_definitions(hil_runtime PRIVATE HIL_SOURCE_DIR="${HIL_SOURCE_DIR}")
target_link_libraries(hil_runtime
  PUBLIC CLI11::CLI11 nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus hil_warnings)

# The process-wide allocation counter (interposes malloc): an object library, linked only into
# the executables that count (the tests' real-time checks, `hil bench`), never into the daemons.
add_library(hil_alloc_counter OBJECT src/alloc_counter.cpp)
target_include_directories(hil_alloc_counter PUBLIC include)
target_link_libraries(hil_alloc_counter PRIVATE hil_warnings)
