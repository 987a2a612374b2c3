# Bridge tests: codec (generated from config/can/hil.dbc), E2E, bus load, in-memory bus (unit);
# SocketCAN on vcan0 (hil: run inside the CAN guest, skipped where vcan0 is absent); the
# generator itself (unit, Python); the codec against cantools (unit, Python, skipped without the
# build/venv that has cantools).

# A second codec from a small DBC that exercises what hil.dbc does not use: signed and
# Motorola signals, offsets, float64, a message without signals, one without E2E.
hil_add_can_codec_library(bridge_selftest_codec
  DBC "${CMAKE_CURRENT_SOURCE_DIR}/selftest.dbc"
  HEADER hil/bridge/selftest_db.hpp
  NAMESPACE hil::bridge::selftest)

add_executable(bridge_unit_tests
  codec_test.cpp
  codec_selftest_test.cpp
  e2e_test.cpp
  bus_load_test.cpp
  in_memory_can_bus_test.cpp)
target_link_libraries(bridge_unit_tests PRIVATE hil_can_bus bridge_selftest_codec GTest::gtest_main hil_warnings)
gtest_discover_tests(bridge_unit_tests PROPERTIES LABELS unit)

# Counts allocations (hil_alloc_counter interposes malloc): its own executable.
add_executable(bridge_rt_alloc_tests rt_alloc_test.cpp)
target_link_libraries(bridge_rt_alloc_tests PRIVATE hil_can_bus hil_faults hil_alloc_counter GTest::gtest_main
  hil_warnings)
gtest_discover_tests(bridge_rt_alloc_tests PROPERTIES LABELS unit)

# Needs vcan0 (SocketCAN): GTEST_SKIP with the reason where it is absent.
add_executable(bridge_socketcan_tests socket_can_bus_test.cpp)
target_link_libraries(bridge_socketcan_tests PRIVATE hil_can_bus GTest::gtest_main hil_warnings)
gtest_discover_tests(bridge_socketcan_tests PROPERTIES LABELS hil)

# The generator rejects malformed DBCs with a clear message and accepts ours.
add_test(NAME bridge_gen_codec_py
  COMMAND "${HIL_PYTHON3}" "${HIL_SOURCE_DIR}/tools/dbc/test_gen_codec.py")
set_tests_properties(bridge_gen_codec_py PROPERTIES LABELS unit)

# Independent check of the C++ encoder against cantools. cantools lives in
# ${CMAKE_BINARY_DIR}/venv (made by the setup script: python3 -m venv build/venv &&
# build/venv/bin/pip install cantools); the script re-runs itself with that interpreter and
# exits 77 (skip) with the reason when it or cantools is missing. Nothing is downloaded here.
# (HIL_CANTOOLS_PYTHON: the top-level CMakeLists.txt.)
add_executable(can_codec_samples codec_samples_main.cpp)
target_link_libraries(can_codec_samples PRIVATE hil_can_codec hil_warnings)
add_test(NAME bridge_codec_vs_cantools
  COMMAND "${HIL_PYTHON3}" "${HIL_SOURCE_DIR}/tools/dbc/check_against_cantools.py"
          --python "${HIL_CANTOOLS_PYTHON}"
          --dbc "${HIL_CAN_DBC}"
          --samples-exe "$<TARGET_FILE:can_codec_samples>")
set_tests_properties(bridge_codec_vs_cantools PROPERTIES LABELS unit SKIP_RETURN_CODE 77)

add_executable(bridge_telemetry_tests telemetry_test.cpp records_test.cpp)
target_compile_definitions(bridge_telemetry_tests PRIVATE HIL_SOURCE_DIR="${HIL_SOURCE_DIR}")
target_link_libraries(bridge_telemetry_tests PRIVATE hil_telemetry GTest::gtest_main hil_warnings)
gtest_discover_tests(bridge_telemetry_tests PROPERTIES LABELS unit)

# The daemons' own records of a run (counts allocations: its own executable).
add_executable(bridge_run_record_tests run_record_test.cpp)
target_link_libraries(bridge_run_record_tests PRIVATE hil_telemetry hil_alloc_counter GTest::gtest_main hil_warnings)
gtest_discover_tests(bridge_run_record_tests PROPERTIES LABELS unit)

# The UDP CAN bus: codec and specification (unit); the bus on real sockets inside a private network
# namespace (integration; test/netns_run.sh, root; skipped with the reason otherwise).
add_executable(bridge_udp_codec_tests udp_codec_test.cpp)
target_link_libraries(bridge_udp_codec_tests PRIVATE hil_can_bus hil_alloc_counter msgpackc-cxx GTest::gtest_main
  hil_warnings)
gtest_discover_tests(bridge_udp_codec_tests PROPERTIES LABELS unit)
add_executable(bridge_udp_bus_tests udp_bus_test.cpp)
target_link_libraries(bridge_udp_bus_tests PRIVATE hil_can_bus hil_alloc_counter GTest::gtest_main hil_warnings)
add_test(NAME bridge_udp_bus_in_netns
  COMMAND "${HIL_SOURCE_DIR}/test/netns_run.sh" $<TARGET_FILE:bridge_udp_bus_tests>)
set_tests_properties(bridge_udp_bus_in_netns PROPERTIES LABELS integration SKIP_RETURN_CODE 77 TIMEOUT 120
  FAIL_REGULAR_EXPRESSION "SKIPPED \\[")

# The bus fault injector, frame by frame (faults read from [[faults]] tables), and its invariants
# over random schedules.
add_executable(bridge_fault_tests faults_test.cpp faults_property_test.cpp)
target_link_libraries(bridge_fault_tests PRIVATE hil_faults GTest::gtest_main hil_warnings)
gtest_discover_tests(bridge_fault_tests PROPERTIES LABELS unit)
