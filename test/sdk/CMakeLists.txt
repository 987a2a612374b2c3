# The controller SDK out of tree (test_sdk.py): install it, move the install, build
# examples/controllers/ against the moved copy (CMake and pkg-config), check the plugins against
# the ABI without the bench (plugin_probe.c), and run them through hil offline and hil test.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME sdk_out_of_tree
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_sdk.py $<TARGET_FILE:hil> ${HIL_SOURCE_DIR}
          ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sdk-work)
# HIL_CMAKE: the examples are configured with the cmake that configured this tree.
set_tests_properties(sdk_out_of_tree PROPERTIES LABELS integration TIMEOUT 900
  ENVIRONMENT "HIL_CMAKE=${CMAKE_COMMAND}")
