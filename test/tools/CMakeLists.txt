find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME cli_rejects_bad_input
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_errors.py $<TARGET_FILE:hil>
          ${HIL_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_errors)
set_tests_properties(cli_rejects_bad_input PROPERTIES LABELS unit TIMEOUT 120)
