add_subdirectory(plant)
add_subdirectory(ecu)
add_subdirectory(bridge)
add_subdirectory(tools)
