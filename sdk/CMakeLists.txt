# The controller SDK: the C ABI header (include/hil/controller_abi.h), the CMake package
# HilControllerSdk (target hil::controller_sdk, function hil_add_controller) and a pkg-config file,
# so that a controller can be built out of tree, against an installed SDK only, in any language
# that can export two C functions (examples/controllers/).
#
# In this build tree the same target and function are available to the bench's own plugins:
#   hil_add_controller(my_test_plugin SOURCES my_test_plugin.c)
#
# Everything installed here is relocatable: the package's files find the prefix from their own
# location (CMAKE_CURRENT_LIST_DIR, pkg-config's ${pcfiledir}), no absolute path is written into
# them, so the prefix can be moved or unpacked anywhere (test/sdk/test_sdk.py moves it and checks).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(HIL_SDK_PACKAGE HilControllerSdk)
# One install component, so that `cmake --install <build> --component hil_controller_sdk` installs
# the SDK alone whatever else the project installs.
set(HIL_SDK_COMPONENT hil_controller_sdk)
set(HIL_SDK_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/${HIL_SDK_PACKAGE}")
set(HIL_SDK_PKGCONFIG_DIR "${CMAKE_INSTALL_LIBDIR}/pkgconfig")

# The ABI is C99 by contract (the header says so): consumers in C get at least C99; C++ consumers
# are unaffected (the feature applies to C sources only).
add_library(hil_controller_sdk INTERFACE)
add_library(hil::controller_sdk ALIAS hil_controller_sdk)
target_sources(hil_controller_sdk INTERFACE
  FILE_SET HEADERS BASE_DIRS "${CMAKE_CURRENT_SOURCE_DIR}/include" FILES
  "${CMAKE_CURRENT_SOURCE_DIR}/include/hil/controller_abi.h")
target_compile_features(hil_controller_sdk INTERFACE c_std_99)
set_target_properties(hil_controller_sdk PROPERTIES EXPORT_NAME controller_sdk)

# hil_add_controller() for the bench's own build (functions are global in CMake: callable from
# every directory processed after this one).
include("${CMAKE_CURRENT_SOURCE_DIR}/cmake/HilControllerSdkFunctions.cmake")

# --- install -------------------------------------------------------------------------------------
install(TARGETS hil_controller_sdk EXPORT HilControllerSdkTargets
  FILE_SET HEADERS DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}" COMPONENT ${HIL_SDK_COMPONENT})
install(EXPORT HilControllerSdkTargets NAMESPACE hil:: DESTINATION "${HIL_SDK_CMAKE_DIR}"
  COMPONENT ${HIL_SDK_COMPONENT})

configure_package_config_file(
  "${CMAKE_CURRENT_SOURCE_DIR}/cmake/HilControllerSdkConfig.cmake.in"
  "${CMAKE_CURRENT_BINARY_DIR}/HilControllerSdkConfig.cmake"
  INSTALL_DESTINATION "${HIL_SDK_CMAKE_DIR}"
  PATH_VARS CMAKE_INSTALL_INCLUDEDIR
  NO_SET_AND_CHECK_MACRO)
# The SDK is a header and CMake code, nothing compiled: ARCH_INDEPENDENT lets a 32-bit or
# cross-compiling consumer use the same install. The ABI's own compatibility is checked at load
# time by hil_controller_abi_version(); the package version follows the bench's.
write_basic_package_version_file(
  "${CMAKE_CURRENT_BINARY_DIR}/HilControllerSdkConfigVersion.cmake"
  VERSION "${PROJECT_VERSION}"
  COMPATIBILITY SameMajorVersion
  ARCH_INDEPENDENT)
install(FILES
  "${CMAKE_CURRENT_BINARY_DIR}/HilControllerSdkConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/HilControllerSdkConfigVersion.cmake"
  "${CMAKE_CURRENT_SOURCE_DIR}/cmake/HilControllerSdkFunctions.cmake"
  DESTINATION "${HIL_SDK_CMAKE_DIR}" COMPONENT ${HIL_SDK_COMPONENT})

# pkg-config: the include dir relative to the .pc file's own folder (${pcfiledir}), computed from
# the two install dirs (lib, lib64 or lib/<multiarch> all work). An absolute CMAKE_INSTALL_LIBDIR
# or INCLUDEDIR cannot be relocated: then the absolute path is written, with a warning.
if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}" OR IS_ABSOLUTE "${HIL_SDK_PKGCONFIG_DIR}")
  message(WARNING "hil controller SDK: CMAKE_INSTALL_LIBDIR or CMAKE_INSTALL_INCLUDEDIR is absolute "
                  "(${CMAKE_INSTALL_LIBDIR}, ${CMAKE_INSTALL_INCLUDEDIR}): its pkg-config file will not be relocatable")
  set(HIL_SDK_PC_INCLUDEDIR "${CMAKE_INSTALL_FULL_INCLUDEDIR}")
else()
  # A dummy root: RELATIVE_PATH only needs the two paths' shapes below the same prefix.
  file(RELATIVE_PATH HIL_SDK_PC_TO_INCLUDEDIR "/prefix/${HIL_SDK_PKGCONFIG_DIR}" "/prefix/${CMAKE_INSTALL_INCLUDEDIR}")
  set(HIL_SDK_PC_INCLUDEDIR "\${pcfiledir}/${HIL_SDK_PC_TO_INCLUDEDIR}")
endif()
configure_file("${CMAKE_CURRENT_SOURCE_DIR}/hil-controller-sdk.pc.in"
               "${CMAKE_CURRENT_BINARY_DIR}/hil-controller-sdk.pc" @ONLY)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/hil-controller-sdk.pc"
  DESTINATION "${HIL_SDK_PKGCONFIG_DIR}" COMPONENT ${HIL_SDK_COMPONENT})
