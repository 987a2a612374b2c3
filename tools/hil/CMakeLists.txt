add_executable(hil main.cpp cmd_plant.cpp cmd_params.cpp cmd_offline.cpp cmd_paper.cpp cmd_sweep.cpp cmd_smc.cpp)
target_link_libraries(hil PRIVATE hil_tools CLI11::CLI11 hil_warnings)
