# hil_add_can_codec_library(<target> DBC <file.dbc> HEADER <relative/path.hpp>
#                           [NAMESPACE <ns>] [SOURCES <more.cpp...>] [LINK <libs...>])
#
# Runs tools/dbc/gen_codec.py at build time (DEPENDS on the DBC and the generator) and builds a
# static library <target> from the generated source plus SOURCES. The generated header lands in
# ${CMAKE_CURRENT_BINARY_DIR}/<target>_generated/<HEADER>, which is a PUBLIC include directory
# of <target>; the generated files are never part of the source tree.
cmake_path(SET _hil_generator NORMALIZE "${CMAKE_CURRENT_LIST_DIR}/../../tools/dbc/gen_codec.py")
cmake_path(SET _hil_support_include NORMALIZE "${CMAKE_CURRENT_LIST_DIR}/../include")
set(HIL_CAN_CODEC_GENERATOR "${_hil_generator}" CACHE INTERNAL "DBC -> C++ codec generator")
set(HIL_CAN_CODEC_SUPPORT_INCLUDE "${_hil_support_include}"
    CACHE INTERNAL "include directory of codec_support.hpp")

function(hil_add_can_codec_library target)
  cmake_parse_arguments(ARG "" "DBC;HEADER;NAMESPACE" "SOURCES;LINK" ${ARGN})
  if(NOT ARG_DBC OR NOT ARG_HEADER)
    message(FATAL_ERROR "hil_add_can_codec_library(${target}): DBC and HEADER are required")
  endif()
  if(NOT ARG_NAMESPACE)
    set(ARG_NAMESPACE "hil::bridge::db")
  endif()
  get_filename_component(dbc "${ARG_DBC}" ABSOLUTE)
  set(gen_dir "${CMAKE_CURRENT_BINARY_DIR}/${target}_generated")
  set(header "${gen_dir}/${ARG_HEADER}")
  get_filename_component(stem "${ARG_HEADER}" NAME_WE)
  set(source "${gen_dir}/${stem}.cpp")
  add_custom_command(
    OUTPUT "${header}" "${source}"
    COMMAND "${HIL_PYTHON3}" "${HIL_CAN_CODEC_GENERATOR}"
            --dbc "${dbc}" --header "${header}" --source "${source}"
            --include "${ARG_HEADER}" --namespace "${ARG_NAMESPACE}"
    DEPENDS "${dbc}" "${HIL_CAN_CODEC_GENERATOR}"
    COMMENT "Generating C++ CAN codec ${ARG_HEADER} from ${ARG_DBC}"
    VERBATIM)
  add_library(${target} STATIC "${source}" "${header}" ${ARG_SOURCES})
  target_include_directories(${target} PUBLIC "${gen_dir}" "${HIL_CAN_CODEC_SUPPORT_INCLUDE}")
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PRIVATE hil_warnings PUBLIC ${ARG_LINK})
endfunction()
