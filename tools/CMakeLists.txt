add_subdirectory(lib)
add_subdirectory(console)
add_subdirectory(hil)
add_subdirectory(bench)

# The fault gateway daemon (hil run --ecu-can starts it between the two buses).
add_executable(hil-gatewayd gateway/gatewayd.cpp)
target_link_libraries(hil-gatewayd PRIVATE hil_plant_config hil_can_bus hil_runtime CLI11::CLI11 hil_warnings)
