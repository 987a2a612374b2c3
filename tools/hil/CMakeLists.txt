add_executable(hil main.cpp cmd_plant.cpp cmd_params.cpp)
target_link_libraries(hil PRIVATE hil_tools CLI11::CLI11 hil_warnings)
