# Controller library and its input processing (firmware-style, single precision, pure: no I/O, no
# plant dependency).
add_library(hil_ecu STATIC
  src/output_stage.cpp
  src/pid.cpp
  src/fuzzy_pid.cpp
  src/smc.cpp
  src/valve_map.cpp
  src/inputs.cpp)
target_include_directories(hil_ecu PUBLIC include)
target_link_libraries(hil_ecu PRIVATE hil_warnings)

# config/ecu.toml: the control period (the bench's one source of it; plantd reads it too) and the
# tuning. Plain structs, no controller code.
add_library(hil_ecu_config STATIC src/config.cpp src/params.cpp)
target_include_directories(hil_ecu_config PUBLIC include)
target_link_libraries(hil_ecu_config PUBLIC hil_runtime PRIVATE hil_warnings)

# Configure time: the control design (eq. 12 coefficients, valve map, controller construction)
# from the ECU's nominal model of the tractor (the pure plant model library: no CVODE, no plant
# process).
add_library(hil_ecu_design STATIC src/design.cpp)
target_link_libraries(hil_ecu_design PUBLIC hil_ecu hil_ecu_config hil_ecu_node hil_plant_config hil_can_codec
  PRIVATE hil_warnings)

# The ECU's CAN application (checks, state machine, safe state) and its task (lockstep / real time).
add_library(hil_ecu_node STATIC src/node.cpp src/task.cpp)
target_link_libraries(hil_ecu_node PUBLIC hil_ecu hil_ecu_config hil_can_bus hil_telemetry hil_runtime PRIVATE hil_warnings)

add_executable(ecud ecud.cpp)
target_link_libraries(ecud PRIVATE hil_ecu_node hil_ecu_design CLI11::CLI11 hil_warnings)
