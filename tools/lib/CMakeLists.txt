# Support library of the `hil` command line: strict config/scenario loading, run set-up, output.
add_library(hil_tools
  src/toml_reader.cpp
  src/plant_config.cpp
  src/scenario.cpp
  src/plant_session.cpp
  src/ecu_config.cpp
  src/metrics.cpp
  src/closed_loop.cpp
  src/report.cpp
  src/paper_config.cpp
  src/host_node.cpp
  src/realtime.cpp
  src/telemetry_log.cpp
  src/daemon.cpp)
target_include_directories(hil_tools PUBLIC include)
target_compile_definitions(hil_tools PRIVATE HIL_SOURCE_DIR="${HIL_SOURCE_DIR}")
target_link_libraries(hil_tools PUBLIC hil_plant_node hil_ecu_node CLI11::CLI11 PRIVATE tomlplusplus::tomlplusplus hil_warnings)
