# Pure plant model: parameters, derivative function, valve map, scenario signals, steady state.
add_library(hil_plant_model
  src/model.cpp
  src/valve.cpp
  src/signal.cpp
  src/steady_state.cpp)
target_include_directories(hil_plant_model PUBLIC include)
target_link_libraries(hil_plant_model PUBLIC Eigen3::Eigen PRIVATE hil_warnings)

# The CVODE wrapper: the only target that links SUNDIALS.
add_library(hil_plant_integrator src/integrator.cpp)
target_link_libraries(hil_plant_integrator
  PUBLIC hil_plant_model
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared hil_warnings)

# The plant's CAN node (used by the offline mode and plantd).
add_library(hil_plant_node src/node.cpp)
target_link_libraries(hil_plant_node PUBLIC hil_plant_integrator hil_can_bus hil_telemetry PRIVATE hil_warnings)

add_executable(plantd plantd.cpp)
target_link_libraries(plantd PRIVATE hil_tools CLI11::CLI11 hil_warnings)
