# CAN layer: the CAN database (config/can/hil.dbc), the codec generated from it, end-to-end
# protection, bus-load estimate, and the transports (SocketCAN, in-memory).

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

# Transports.
add_library(hil_can_bus STATIC src/can_bus.cpp src/socket_can_bus.cpp src/in_memory_can_bus.cpp)
target_include_directories(hil_can_bus PUBLIC include)
target_link_libraries(hil_can_bus PUBLIC hil_can_codec PRIVATE hil_warnings)

