# The library of the `hil` command line, on top of every other layer (used by no one below it):
# the offline composition of plant executive and ECU task, the paper's experiments, metrics,
# tables and the telemetry-log reader.
add_library(hil_tools STATIC
  src/offline.cpp
  src/stepper.cpp
  src/open_loop.cpp
  src/realtime_run.cpp
  src/metrics.cpp
  src/report.cpp
  src/paper_config.cpp
  src/telemetry_log.cpp
  src/run_recording.cpp
  src/statistics.cpp
  src/test_case.cpp
  src/batch.cpp
  src/batch_report.cpp
  src/kpis.cpp
  src/suite.cpp
  src/score_report.cpp)
target_include_directories(hil_tools PUBLIC include)
target_link_libraries(hil_tools PUBLIC hil_plant hil_ecu_design hil_ecu_node hil_runtime CLI11::CLI11 PRIVATE hil_warnings)
