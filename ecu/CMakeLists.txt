# Controller library (firmware-style, single precision, pure: no I/O, no plant dependency).
add_library(hil_ecu STATIC
  src/output_stage.cpp
  src/pid.cpp
  src/fuzzy_pid.cpp
  src/smc.cpp
  src/valve_map.cpp)
target_include_directories(hil_ecu PUBLIC include)
target_link_libraries(hil_ecu PRIVATE hil_warnings)

# The ECU's CAN node (used by the offline mode and ecud).
add_library(hil_ecu_node src/node.cpp)
target_link_libraries(hil_ecu_node PUBLIC hil_ecu hil_can_bus hil_telemetry PRIVATE hil_warnings)

add_executable(ecud ecud.cpp)
target_link_libraries(ecud PRIVATE hil_tools CLI11::CLI11 hil_warnings)
