#!/usr/bin/env bash
# Lint of the C++ sources (run by scripts/test.sh; CI fails on any finding):
#   1. clang-format: every tracked .cpp/.hpp formatted as .clang-format says (includes sorted);
#   2. clang-tidy: the checks of .clang-tidy (bugprone, performance, naming, ...) on every source
#      of the product and its tests, with no warning. It reads the compile commands of a lint
#      configuration (no unity build) whose generated headers (CAN codec, LCM types) it builds.
#      Sources linted clean in exactly their present form (.ci/clang-tidy-clean.txt, keyed by
#      scripts/lint_cache.py) are not linted again; HIL_LINT_ALL=1 lints them all.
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
# clang-tidy runs on those whose key (scripts/lint_cache.py: the tool, .clang-tidy, the compile
# command and the preprocessed text) is not in .ci/clang-tidy-clean.txt: the others were linted
# clean in exactly this form. HIL_LINT_ALL=1 lints every one.
MANIFEST="$ROOT/.ci/clang-tidy-clean.txt"
KEYS="$LINT_DIR/clang-tidy-keys.txt"
ROOT_RE=$(python3 -c 'import re, sys; print(re.escape(sys.argv[1]))' "$ROOT")
TU_RE="^$ROOT_RE/(runtime|bridge|plant|ecu|tools|test)/.*\.cpp$"
count=$(python3 "$ROOT/scripts/lint_cache.py" keys "$LINT_DIR" "$ROOT" "$TU_RE" "$KEYS")
if [ "${HIL_LINT_ALL:-0}" = 1 ]; then
  mapfile -t todo < <(cut -d' ' -f2- "$KEYS")
else
  mapfile -t todo < <(python3 "$ROOT/scripts/lint_cache.py" todo "$KEYS" "$MANIFEST")
fi
log "clang-tidy: ${#todo[@]} of $count translation units to lint (the others' keys are in .ci/clang-tidy-clean.txt)"
: > "$LINT_DIR/clang-tidy.log"
if [ ${#todo[@]} -gt 0 ]; then
  mapfile -t patterns < <(for f in "${todo[@]}"; do python3 -c 'import re, sys; print("^" + re.escape(sys.argv[1]) + "$")' "$ROOT/$f"; done)
  run-clang-tidy -p "$LINT_DIR" -j "$JOBS" -quiet "${patterns[@]}" > "$LINT_DIR/clang-tidy.log" 2>&1 || true
fi
findings=$(grep -cE '(warning|error): ' "$LINT_DIR/clang-tidy.log" || true)
log "clang-tidy: $findings findings in $(( $(date +%s) - start )) s (log: $LINT_DIR/clang-tidy.log)"
if [ "$findings" != 0 ]; then
  grep -E '(warning|error): ' "$LINT_DIR/clang-tidy.log" | sort -u | head -100 >&2
  exit 1
fi
if [ ${#todo[@]} -gt 0 ]; then
  python3 "$ROOT/scripts/lint_cache.py" write "$KEYS" "$MANIFEST"
  git -C "$ROOT" diff --quiet -- .ci/clang-tidy-clean.txt 2>/dev/null ||
    log "clang-tidy: .ci/clang-tidy-clean.txt updated: commit it with the change (CI then lints only what differs)"
fi
