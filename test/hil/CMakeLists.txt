# Closed-loop HIL tests on real SocketCAN: need vcan0 (run them inside ../shared/tools/canvm on a
# host without CAN). They SKIP, visibly, where vcan0 is missing.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME hil_closed_loop_on_vcan
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/run_hil_tests.py ${CMAKE_BINARY_DIR} ${HIL_SOURCE_DIR}
          ${HIL_CANTOOLS_PYTHON})
set_tests_properties(hil_closed_loop_on_vcan PROPERTIES LABELS hil SKIP_RETURN_CODE 77 TIMEOUT 1800)

# The same tests on the UDP multicast bus, on this host's kernel, inside a private network
# namespace (root; skipped with the reason otherwise): real-time figures at the 1 ms tick.
add_test(NAME hil_closed_loop_on_udp
  COMMAND ${HIL_SOURCE_DIR}/test/netns_run.sh env HIL_CAN_IFACE=udp ${Python3_EXECUTABLE}
          ${CMAKE_CURRENT_SOURCE_DIR}/run_hil_tests.py ${CMAKE_BINARY_DIR} ${HIL_SOURCE_DIR} ${HIL_CANTOOLS_PYTHON})
set_tests_properties(hil_closed_loop_on_udp PROPERTIES LABELS hil-udp SKIP_RETURN_CODE 77 TIMEOUT 1800)

# The fault catalogue (test/hil/faults/) through `hil test`: offline here (every case passes, a
# case that must fail fails with its JUnit failure); in lockstep through the fault gateway on the
# UDP bus in a private namespace, and on vcan0 + vcan1 in the CAN guest (the same verdicts); in real
# time (the cases that list it) on the UDP bus on this host's kernel.
add_test(NAME hil_fault_catalogue_offline
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_fault_catalogue.py --hil $<TARGET_FILE:hil>
          --source ${HIL_SOURCE_DIR} --out ${CMAKE_BINARY_DIR}/hil-tests/faults-offline)
set_tests_properties(hil_fault_catalogue_offline PROPERTIES LABELS integration TIMEOUT 600)
add_test(NAME hil_fault_catalogue_lockstep_udp
  COMMAND ${HIL_SOURCE_DIR}/test/netns_run.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_fault_catalogue.py
          --hil $<TARGET_FILE:hil> --source ${HIL_SOURCE_DIR} --out ${CMAKE_BINARY_DIR}/hil-tests/faults-udp
          --lockstep-can udp udp://239.74.163.3:43113 --realtime-can udp udp://239.74.163.3:43113)
set_tests_properties(hil_fault_catalogue_lockstep_udp PROPERTIES LABELS hil-udp SKIP_RETURN_CODE 77 TIMEOUT 1800)
add_test(NAME hil_fault_catalogue_lockstep_vcan
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fault_catalogue_vcan.sh ${Python3_EXECUTABLE}
          ${CMAKE_CURRENT_SOURCE_DIR}/run_fault_catalogue.py --hil $<TARGET_FILE:hil> --source ${HIL_SOURCE_DIR}
          --out ${CMAKE_BINARY_DIR}/hil-tests/faults-vcan --lockstep-can vcan0 vcan1)
set_tests_properties(hil_fault_catalogue_lockstep_vcan PROPERTIES LABELS hil SKIP_RETURN_CODE 77 TIMEOUT 2400)

# The built-in SMC and the same code loaded as a plugin (controller ABI) in lockstep on the UDP bus,
# plantd and ecud as processes: the same plant series byte for byte, and hil offline's.
add_test(NAME plugin_lockstep_on_udp
  COMMAND ${HIL_SOURCE_DIR}/test/netns_run.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_plugin_lockstep.py
          $<TARGET_FILE:hil> ${HIL_SOURCE_DIR} $<TARGET_FILE:hil_builtins> ${CMAKE_BINARY_DIR}/hil-tests/plugin-lockstep)
set_tests_properties(plugin_lockstep_on_udp PROPERTIES LABELS hil-udp SKIP_RETURN_CODE 77 TIMEOUT 600)
# Live faults of every layer (hil fault) into a real-time run on the UDP bus without a gateway.
add_test(NAME hil_live_faults_udp
  COMMAND ${HIL_SOURCE_DIR}/test/netns_run.sh ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_live_faults.py
          $<TARGET_FILE:hil> ${CMAKE_BINARY_DIR}/hil-tests/live-faults)
set_tests_properties(hil_live_faults_udp PROPERTIES LABELS hil-udp SKIP_RETURN_CODE 77 TIMEOUT 180)
