#!/usr/bin/env bash
# Installs what the project needs on Debian 12 (idempotent, no questions), then configures and
# builds. Sourced by scripts/main.sh and scripts/test.sh; also runnable alone.
#   BUILD_DIR   build folder (default: build)     HIL_WERROR  ON in CI (default: ON if CI=true)
# `scripts/setup.sh --venv` makes only the Python venv (for a build folder configured by hand);
# `scripts/setup.sh --packages` installs only the Debian packages (e.g. before `pip install`).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"

APT_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libsundials-dev libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev clang-tidy clang-format clang libclang-rt-14-dev libomp-14-dev
  liblcm-dev liblcm-bin libglib2.0-dev
  can-utils iproute2
  libbenchmark-dev libmsgpack-cxx-dev
  slurm-wlm munge
  libboost-dev libjs-dygraphs chromium chromium-driver python3-selenium
  python3 python3-venv python3-matplotlib python3-numpy python3-scipy python3-can python3-msgpack
)

log() { printf '\033[1m[setup]\033[0m %s\n' "$*" >&2; }

install_apt_packages() {
  local missing=()
  for p in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'ok installed' || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" != 0 ]; then
    log "missing Debian packages: ${missing[*]}"
    log "run this command as root (or: sudo apt-get install ${missing[*]})"
    exit 1
  fi
  log "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# Python tooling that Debian does not package lives in a virtual environment inside the build
# folder: cantools (the independent DBC check, the CAN signals of `hil export`) and Foxglove's
# mcap (`hil export --mcap`: Debian has no MCAP library, C++ or Python). Plots use Debian's
# python3-matplotlib.
setup_venv() {
  local venv="$BUILD_DIR/venv"
  if [ ! -x "$venv/bin/python" ]; then
    log "creating $venv"
    /usr/bin/python3 -m venv "$venv"
  fi
  if ! "$venv/bin/python" -c 'import cantools' 2>/dev/null; then
    log "installing cantools into $venv"
    "$venv/bin/pip" install -q --disable-pip-version-check cantools || log "cantools could not be installed: the DBC cross-check will be skipped"
  fi
  if ! "$venv/bin/python" -c 'import mcap' 2>/dev/null; then
    log "installing mcap into $venv"
    "$venv/bin/pip" install -q --disable-pip-version-check mcap || log "mcap could not be installed: hil export --mcap will not work"
  fi
}

# The Python package (docs/python.md) as a user installs it: a fresh virtual environment and
# `pip install ".[test]"` (scikit-build-core and pybind11 in pip's build environment; numpy,
# gymnasium and pytest from PyPI). Its CMake build folder is build/python/<wheel tag>: a second
# install rebuilds only what changed. scripts/test.sh calls this.
setup_python_package() {
  local venv="$BUILD_DIR/venv-package"
  rm -rf "$venv"
  /usr/bin/python3 -m venv "$venv"
  log "installing the Python package into $venv (pip install \".[test]\")"
  (cd "$ROOT" && CMAKE_BUILD_PARALLEL_LEVEL="$(nproc)" "$venv/bin/pip" install -q --disable-pip-version-check ".[test]")
}

configure_and_build() {
  local werror="${HIL_WERROR:-$([ "${CI:-}" = true ] && echo ON || echo OFF)}"
  log "configuring $BUILD_DIR (HIL_WERROR=$werror ${HIL_EXTRA_CMAKE_ARGS:-})"
  cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHIL_WERROR="$werror" \
    -DPython3_EXECUTABLE=/usr/bin/python3 ${HIL_EXTRA_CMAKE_ARGS:-} >/dev/null
  log "building"
  cmake --build "$BUILD_DIR" -j "$(nproc)"
}

if [ "${BASH_SOURCE[0]}" = "$0" ] && [ "${1:-}" = --packages ]; then
  install_apt_packages
  exit 0
fi
if [ "${BASH_SOURCE[0]}" = "$0" ] && [ "${1:-}" = --venv ]; then
  mkdir -p "$BUILD_DIR"
  setup_venv
  exit 0
fi
install_apt_packages
mkdir -p "$BUILD_DIR"
setup_venv
configure_and_build
