# CAN layer: the CAN database (config/can/hil.dbc), the codec generated from it, end-to-end
# protection, bus-load estimate, and the transports (SocketCAN, UDP multicast, in-memory).

# The generator is standard-library Python; prefer Debian's interpreter over a pyenv shim.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python 3 that runs tools/dbc/gen_codec.py")
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter)
set(HIL_PYTHON3 "${Python3_EXECUTABLE}" CACHE INTERNAL "Python 3 for the CAN codec generator")

include(cmake/HilCanCodec.cmake)

set(HIL_CAN_DBC "${HIL_SOURCE_DIR}/config/can/hil.dbc" CACHE INTERNAL "the bench's CAN database")

# The codec generated from the DBC, E2E protection and the bus-load estimate: pure, no I/O.
# PUBLIC includes: the generated directory (hil/bridge/can_db.hpp) and bridge/include.
hil_add_can_codec_library(hil_can_codec
  DBC "${HIL_CAN_DBC}"
  HEADER hil/bridge/can_db.hpp
  NAMESPACE hil::bridge::db
  SOURCES src/e2e.cpp)

# The fault model: the schedule's reader and the bus-fault injector (pure: no I/O).
add_library(hil_faults STATIC src/faults.cpp)
target_include_directories(hil_faults PUBLIC include)
target_link_libraries(hil_faults PUBLIC hil_can_codec hil_runtime PRIVATE hil_warnings)

# Transports, and the operator's node (HostCommand) with the controller name table.
add_library(hil_can_bus STATIC src/can_bus.cpp src/socket_can_bus.cpp src/udp_can_bus.cpp src/open_bus.cpp
  src/in_memory_can_bus.cpp src/host_node.cpp src/controllers.cpp src/fault_bus.cpp src/candump.cpp)
target_include_directories(hil_can_bus PUBLIC include)
target_link_libraries(hil_can_bus PUBLIC hil_can_codec hil_faults hil_runtime PRIVATE msgpackc-cxx hil_warnings)


# Telemetry: LCM message types compiled by lcm-gen at build time (into the build tree), and the
# real-time hand-off / publisher thread / sinks.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(LCM_GEN lcm-gen REQUIRED)
set(HIL_LCM_TYPES plant_state_t ecu_state_t rt_stats_t run_event_t)
set(HIL_LCM_GEN_DIR "${CMAKE_CURRENT_BINARY_DIR}/lcm_generated")
set(hil_lcm_sources "")
set(hil_lcm_headers "")
foreach(t IN LISTS HIL_LCM_TYPES)
  list(APPEND hil_lcm_sources "${CMAKE_CURRENT_SOURCE_DIR}/lcm/${t}.lcm")
  list(APPEND hil_lcm_headers "${HIL_LCM_GEN_DIR}/hil_lcm/${t}.hpp")
endforeach()
add_custom_command(
  OUTPUT ${hil_lcm_headers}
  COMMAND ${LCM_GEN} --cpp --cpp-hpath "${HIL_LCM_GEN_DIR}" ${hil_lcm_sources}
  DEPENDS ${hil_lcm_sources}
  COMMENT "lcm-gen: telemetry message types"
  VERBATIM)
add_custom_target(hil_lcm_types DEPENDS ${hil_lcm_headers})
# The same types in Python (decoders with the fingerprint check, standard library only), for
# `hil export`'s MCAP writer (tools/export/to_mcap.py).
set(HIL_LCM_PYTHON_DIR "${HIL_LCM_GEN_DIR}/python" CACHE INTERNAL "lcm-gen's Python telemetry types")
set(hil_lcm_python "")
foreach(t IN LISTS HIL_LCM_TYPES)
  list(APPEND hil_lcm_python "${HIL_LCM_PYTHON_DIR}/hil_lcm/${t}.py")
endforeach()
add_custom_command(
  OUTPUT ${hil_lcm_python}
  COMMAND ${LCM_GEN} --python --ppath "${HIL_LCM_PYTHON_DIR}" ${hil_lcm_sources}
  DEPENDS ${hil_lcm_sources}
  COMMENT "lcm-gen: telemetry message types (Python)"
  VERBATIM)
add_custom_target(hil_lcm_python_types DEPENDS ${hil_lcm_python})

add_library(hil_telemetry STATIC src/telemetry.cpp src/records.cpp src/run_record.cpp ${hil_lcm_headers})
add_dependencies(hil_telemetry hil_lcm_types)
target_include_directories(hil_telemetry PUBLIC include)
target_include_directories(hil_telemetry SYSTEM PUBLIC "${HIL_LCM_GEN_DIR}")
target_link_libraries(hil_telemetry PUBLIC PkgConfig::LCM Threads::Threads hil_runtime PRIVATE hil_warnings)
# LCM 1.3's lcm_coretypes.h encodes and decodes doubles through int64_t pointers, which breaks the
# strict-aliasing rule: at -O2 GCC then reads stale values after decode() (seen: every decoded
# double read back as 0). Every user of the generated types compiles without that assumption.
target_compile_options(hil_telemetry PUBLIC -fno-strict-aliasing)
