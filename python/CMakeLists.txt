# The Python package's extension module (pip install .: pyproject.toml, scikit-build-core).
# pybind11 comes from the build's isolated environment (PyPI) or Debian's pybind11-dev.
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(_core MODULE src/module.cpp)
target_link_libraries(_core PRIVATE hil_tools hil_warnings)
install(TARGETS _core LIBRARY DESTINATION tractor_slip_hil COMPONENT python)
# The configs the bench reads by name (profiles, scenarios), inside the package.
install(DIRECTORY ${HIL_SOURCE_DIR}/config/ DESTINATION tractor_slip_hil/config COMPONENT python)
