#!/usr/bin/env bash
# The whole test suite: set up and build, then
#   1. unit + integration tests (ctest labels unit, integration) on the host,
#   2. the lint: clang-format and clang-tidy with no finding (scripts/lint.sh),
#   3. the same unit tests in an AddressSanitizer + UBSan build,
#   4. the fuzzers (scripts/fuzz.sh): each libFuzzer target for HIL_FUZZ_SECONDS (60) from its corpus,
#   5. the Python package: a fresh virtual environment, pip install ".[test]", pytest (python/tests),
#   6. the hil tests on the UDP multicast bus, on this host's kernel, inside a private network
#      namespace (test/netns_run.sh; root), with real-time figures at the 1 ms tick,
#   7. the hil tests (real SocketCAN on vcan0): on the host if it has vcan0, else inside the CAN
#      guest (../shared/tools/canvm), else reported as SKIPPED.
# HIL_TEST_STAGES="unit lint asan fuzz python udp can" (default: all, as CI runs them) selects
# stages for a developer's quicker look; CI never sets it.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
STAGES="${HIL_TEST_STAGES:-unit lint asan fuzz python udp can}"
for s in $STAGES; do
  case " unit lint asan fuzz python udp can " in
    *" $s "*) ;;
    *) echo "test.sh: HIL_TEST_STAGES: unknown stage '$s' (unit lint asan fuzz python udp can)" >&2; exit 2 ;;
  esac
done
want() { case " $STAGES " in *" $1 "*) return 0 ;; esac; return 1; }
source "$ROOT/scripts/setup.sh"
JOBS="$(nproc)"
# Each stage's wall time, so that a CI log shows where the budget goes.
STAGE_NAME="set-up and build"
STAGE_START=0
stage() {
  log "  ($STAGE_NAME: $((SECONDS - STAGE_START)) s; $((SECONDS / 60)) min since the start)"
  STAGE_NAME="$1"
  STAGE_START=$SECONDS
  log "$1"
}

if want unit; then
  stage "unit and integration tests"
  ctest --test-dir "$BUILD_DIR" -L 'unit|integration' --output-on-failure -j "$JOBS"
fi

if want lint; then
  stage "lint: clang-format and clang-tidy"
  "$ROOT/scripts/lint.sh"
fi

if want asan; then
  stage "sanitizer build (address + undefined) and its unit tests"
  ASAN_DIR="$ROOT/build-asan"
  cmake -S "$ROOT" -B "$ASAN_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DHIL_SANITIZE=ON \
    -DHIL_WERROR="${HIL_WERROR:-$([ "${CI:-}" = true ] && echo ON || echo OFF)}" \
    -DPython3_EXECUTABLE=/usr/bin/python3 -DHIL_CANTOOLS_PYTHON="$BUILD_DIR/venv/bin/python" >/dev/null
  cmake --build "$ASAN_DIR" -j "$JOBS"
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir "$ASAN_DIR" -L unit --output-on-failure -j "$JOBS"
fi

if want fuzz; then
  stage "fuzzing (libFuzzer, ${HIL_FUZZ_SECONDS:-60} s per target)"
  "$ROOT/scripts/fuzz.sh"
fi

if want python; then
  stage "the Python package: a fresh venv, pip install \".[test]\", pytest"
  setup_python_package
  HIL_BIN="$BUILD_DIR/tools/hil/hil" "$BUILD_DIR/venv-package/bin/python" -m pytest -q -p no:cacheprovider "$ROOT/python/tests"
fi

if want udp; then
  stage "hil tests on the UDP bus (a private network namespace on this host)"
  ctest --test-dir "$BUILD_DIR" -L hil-udp -V
fi

CANVM="$ROOT/../shared/tools/canvm/run-in-can-vm.sh"
if ! want can; then
  :
elif ip link show vcan0 >/dev/null 2>&1; then
  stage "hil tests on this host's vcan0"
  ctest --test-dir "$BUILD_DIR" -L '^hil$' -V
elif [ -x "$CANVM" ] && [ "$(id -u)" = 0 ]; then
  stage "hil tests inside the CAN guest ($CANVM)"
  # Emulated CPUs: the real-time HIL runs use a 5 ms plant tick there (test/hil/run_hil_tests.py).
  # -V: the HIL checks and the real-time timing summaries appear in the log.
  # vcan0 and vcan1: the fault gateway joins them (the fault catalogue in lockstep, live faults).
  (cd "$ROOT" && CANVM_IFACES="vcan0 vcan1" "$CANVM" env HIL_RT_TICK_S=0.005 HIL_IN_CAN_GUEST=1 \
    ctest --test-dir "$BUILD_DIR" -L '^hil$' -V)
else
  log "hil tests SKIPPED: no vcan0 here and no CAN guest runner (as root) at $CANVM"
  log "  to run them: sudo modprobe vcan; sudo ip link add dev vcan0 type vcan; sudo ip link set up vcan0"
fi
stage "all test stages passed ($STAGES)"
