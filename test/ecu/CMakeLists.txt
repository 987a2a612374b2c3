# ECU controller tests.
add_executable(test_ecu
  output_stage_test.cpp
  pid_test.cpp
  fuzzy_pid_test.cpp
  closed_loop_test.cpp
  realtime_test.cpp
  inputs_test.cpp)
target_link_libraries(test_ecu PRIVATE hil_ecu hil_alloc_counter GTest::gtest_main hil_warnings)
gtest_discover_tests(test_ecu PROPERTIES LABELS unit)

# Controller libraries that misbehave, each in one way (plugins/faulty_controller.c): the ECU's
# reactions to them are tested in test/tools (test_plugins.cpp, test_plugins_cli.py).
foreach(fault NONE NO_GET ABI_VERSION MIN_MAX DEFAULT DUPLICATE CREATE)
  string(TOLOWER "${fault}" name)
  hil_add_controller(faulty_${name} SOURCES plugins/faulty_controller.c)
  target_compile_definitions(faulty_${name} PRIVATE FAULT=FAULT_${fault})
endforeach()
