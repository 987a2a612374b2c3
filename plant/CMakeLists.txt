# Pure plant model: parameters, derivative function, valve map, scenario signals, steady state.
add_library(hil_plant_model STATIC
  src/model.cpp
  src/field.cpp
  src/valve.cpp
  src/signal.cpp
  src/steady_state.cpp)
target_include_directories(hil_plant_model PUBLIC include)
target_link_libraries(hil_plant_model PUBLIC Eigen3::Eigen PRIVATE hil_warnings)

# The CVODE wrapper: the only target that links SUNDIALS.
add_library(hil_plant_integrator STATIC src/integrator.cpp)
target_link_libraries(hil_plant_integrator
  PUBLIC hil_plant_model
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared hil_warnings)

# config/plant.toml and scenario files: plain structs (no SUNDIALS); the ECU's calibration reads
# the tractor's nominal parameters through it too.
add_library(hil_plant_config STATIC src/config.cpp src/scenario.cpp src/profile.cpp)
target_link_libraries(hil_plant_config PUBLIC hil_plant_model hil_runtime hil_faults PRIVATE hil_warnings)

# The plant side of a run: the assembly (calibrated parameters, initial state, integrator), the
# plant record, the CAN node and the executive of the period.
add_library(hil_plant STATIC
  src/assembly.cpp
  src/io.cpp
  src/io_faults.cpp
  src/live_faults.cpp
  src/record.cpp
  src/node.cpp
  src/executive.cpp)
target_link_libraries(hil_plant PUBLIC hil_plant_integrator hil_plant_config hil_can_bus hil_telemetry hil_runtime PRIVATE hil_warnings)

add_executable(plantd plantd.cpp)
# The control period comes from the ECU's config (ecu.toml), read by its loader (no controller code).
target_link_libraries(plantd PRIVATE hil_plant hil_ecu_config CLI11::CLI11 hil_warnings)
