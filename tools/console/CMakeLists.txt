# The operator's tools: ParamSet from a script or the page (param_client), live faults into a
# running bench (live_fault), operator actions into its telemetry (operator_log), and the console
# that serves the page (web_server: HTTP and WebSocket on Boost.Beast and Asio, header-only, from
# Debian's libboost-dev; docs/dependencies.md says why not CivetWeb any more).
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
add_library(hil_console STATIC src/param_client.cpp src/live_fault.cpp src/operator_log.cpp src/web_server.cpp
  src/console.cpp)
target_include_directories(hil_console PUBLIC include)
target_compile_definitions(hil_console PRIVATE BOOST_ASIO_NO_DEPRECATED BOOST_BEAST_USE_STD_STRING_VIEW)
target_link_libraries(hil_console PUBLIC hil_ecu_config hil_can_bus hil_telemetry hil_runtime
  PRIVATE Boost::headers Threads::Threads tomlplusplus::tomlplusplus hil_warnings)

# The page, with the plotting library it uses (dygraphs, from Debian's libjs-dygraphs) copied next
# to it at build time: the console serves only these files, nothing comes from a CDN.
set(HIL_DYGRAPHS_DIR "/usr/share/javascript/dygraphs" CACHE PATH "dygraphs (libjs-dygraphs): dygraph.js, dygraph.css")
foreach(f dygraph.js dygraph.css)
  if(NOT EXISTS "${HIL_DYGRAPHS_DIR}/${f}")
    message(FATAL_ERROR "${HIL_DYGRAPHS_DIR}/${f} missing: apt-get install libjs-dygraphs (scripts/setup.sh does)")
  endif()
endforeach()
set(HIL_CONSOLE_ASSETS "${CMAKE_CURRENT_BINARY_DIR}/web" CACHE INTERNAL "")
set(console_sources "${CMAKE_CURRENT_SOURCE_DIR}/web/index.html" "${CMAKE_CURRENT_SOURCE_DIR}/web/console.js"
  "${CMAKE_CURRENT_SOURCE_DIR}/web/console.css" "${HIL_DYGRAPHS_DIR}/dygraph.js" "${HIL_DYGRAPHS_DIR}/dygraph.css")
set(console_outputs "")
foreach(src IN LISTS console_sources)
  get_filename_component(name "${src}" NAME)
  list(APPEND console_outputs "${HIL_CONSOLE_ASSETS}/${name}")
  add_custom_command(OUTPUT "${HIL_CONSOLE_ASSETS}/${name}"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${src}" "${HIL_CONSOLE_ASSETS}/${name}"
    DEPENDS "${src}" COMMENT "console page: ${name}")
endforeach()
add_custom_target(hil_console_page DEPENDS ${console_outputs})
add_dependencies(hil_console hil_console_page)
