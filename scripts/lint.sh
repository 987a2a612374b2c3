#!/usr/bin/env bash
# Lint of the C++ sources (run by scripts/test.sh; CI fails on any finding):
#   1. clang-format: every tracked .cpp/.hpp formatted as .clang-format says (includes sorted);
#   2. clang-tidy: the checks of .clang-tidy (bugprone, performance, naming, ...) on every source
#      of the product and its tests, with no warning. It reads the compile commands of a lint
#      configuration (no unity build) whose generated headers (CAN codec, LCM types) it builds.
# Needs the packages of scripts/setup.sh (clang-format, clang-tidy). Usage: scripts/lint.sh
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
LINT_DIR="${LINT_DIR:-$ROOT/build-lint}"
JOBS="$(nproc)"
log() { printf '\033[1m[lint]\033[0m %s\n' "$*" >&2; }
cd "$ROOT"

mapfile -t files < <(git ls-files '*.cpp' '*.hpp')
log "clang-format: ${#files[@]} files"
clang-format --dry-run --Werror "${files[@]}"

log "clang-tidy: configuring $LINT_DIR (no unity build) and generating the codec and LCM headers"
cmake -S "$ROOT" -B "$LINT_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DHIL_UNITY_BUILD=OFF \
  -DPython3_EXECUTABLE=/usr/bin/python3 >/dev/null
cmake --build "$LINT_DIR" --target hil_lcm_types hil_can_codec bridge_selftest_codec >/dev/null
start=$(date +%s)
# Every C++ translation unit of ours in the compile database (not the generated codec sources;
# not the C test plugins, test/ecu/plugins/*.c, which follow C's conventions, not .clang-tidy's).
run-clang-tidy -p "$LINT_DIR" -j "$JOBS" -quiet "^$ROOT/(runtime|bridge|plant|ecu|tools|test)/.*\.cpp$" \
  > "$LINT_DIR/clang-tidy.log" 2>&1 || true
findings=$(grep -cE '(warning|error): ' "$LINT_DIR/clang-tidy.log" || true)
log "clang-tidy: $findings findings in $(( $(date +%s) - start )) s (log: $LINT_DIR/clang-tidy.log)"
if [ "$findings" != 0 ]; then
  grep -E '(warning|error): ' "$LINT_DIR/clang-tidy.log" | sort -u | head -100 >&2
  exit 1
fi
