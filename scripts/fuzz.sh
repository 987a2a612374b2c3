#!/usr/bin/env bash
# Fuzzes every reader of untrusted bytes with libFuzzer (test/fuzz/): the CAN receive path of both
# nodes (decoder + E2E + controllers), the UDP bus's datagram decoder, the TOML config loaders, the
# scenario / test-case loader, the CSV readers and the LCM log reader. Each target starts from its
# seed corpus (test/fuzz/corpus/<target>/, every input that ever failed included) and runs for
# HIL_FUZZ_SECONDS (default 60) with AddressSanitizer + UBSan.
#
#   scripts/fuzz.sh                 all targets, 60 s each
#   scripts/fuzz.sh csv lcm_log     some of them
#   HIL_FUZZ_SECONDS=600 scripts/fuzz.sh can_frames
#   HIL_FUZZ_JOBS=1 scripts/fuzz.sh  one target at a time (default: as many as cores)
#
# A failing input is copied to test/fuzz/corpus/<target>/crash-<sha1> (commit it with the fix) and
# the script exits 1 after the other targets ran. Needs clang, libclang-rt-14-dev, libomp-14-dev
# (scripts/setup.sh installs them). Build folder: build-fuzz (FUZZ_BUILD_DIR).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FUZZ_DIR="${FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
SECONDS_EACH="${HIL_FUZZ_SECONDS:-60}"
ALL=(can_frames udp_datagram config_toml scenario_toml csv lcm_log)
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=("${ALL[@]}")
log() { printf '\033[1m[fuzz]\033[0m %s\n' "$*" >&2; }

for t in "${TARGETS[@]}"; do
  [[ " ${ALL[*]} " == *" $t "* ]] || { log "unknown target '$t' (targets: ${ALL[*]})"; exit 2; }
done
command -v clang++ >/dev/null || { log "clang++ not found: apt-get install clang libclang-rt-14-dev libomp-14-dev"; exit 2; }

cmake -S "$ROOT" -B "$FUZZ_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ -DHIL_FUZZ=ON -DHIL_BUILD_TESTS=OFF -DPython3_EXECUTABLE=/usr/bin/python3 >/dev/null
cmake --build "$FUZZ_DIR" --target $(printf 'fuzz_%s ' "${TARGETS[@]}") -j "$(nproc)"

# One target: its log line, and the target's name in $FUZZ_DIR/failed-<target> if it failed.
fuzz_one() {
  local t="$1" seeds="$ROOT/test/fuzz/corpus/$1" work="$FUZZ_DIR/corpus/$1" artifacts="$FUZZ_DIR/artifacts/$1/"
  # work: the seeds plus what this machine's runs found (not committed)
  mkdir -p "$work" "$artifacts"
  rm -f "$artifacts"/* "$FUZZ_DIR/failed-$t"
  local out="$FUZZ_DIR/fuzz_$t.log" start rc=0 took runs cov
  start=$(date +%s)
  # -timeout: one input taking 10 s is a hang; -rss_limit_mb: 2 GiB is a leak or a huge allocation.
  ( cd "$artifacts" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
      "$FUZZ_DIR/test/fuzz/fuzz_$t" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$artifacts" "$work" "$seeds" ) >"$out" 2>&1 || rc=$?
  took=$(( $(date +%s) - start ))
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out" | tail -1)
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$out" | tail -1 || true)
  if [ "$rc" -ne 0 ]; then
    touch "$FUZZ_DIR/failed-$t"
    log "fuzz_$t FAILED after ${took} s (exit $rc); its log: $out"
    grep -E 'ERROR|runtime error|SUMMARY|Test unit written' "$out" | head -8 >&2 || true
    for a in "$artifacts"*; do
      [ -f "$a" ] || continue
      name="crash-$(sha1sum "$a" | cut -c1-40)"
      cp "$a" "$seeds/$name"
      log "  the input is now test/fuzz/corpus/$t/$name: fix the cause and commit both"
    done
  else
    log "fuzz_$t: ran ${took} s, ${runs:-?} inputs, ${cov:-}, corpus $(ls "$work" | wc -l) + $(ls "$seeds" | wc -l) seeds: no failure"
  fi
}

# HIL_FUZZ_JOBS targets at a time (default: one per core); each libFuzzer process is single-threaded.
JOBS="${HIL_FUZZ_JOBS:-$(nproc)}"
total_start=$(date +%s)
running=0
for t in "${TARGETS[@]}"; do
  if [ "$running" -ge "$JOBS" ]; then
    wait -n || true
    running=$((running - 1))
  fi
  fuzz_one "$t" &
  running=$((running + 1))
done
wait
failed=()
for t in "${TARGETS[@]}"; do
  [ -e "$FUZZ_DIR/failed-$t" ] && failed+=("$t")
done
log "fuzzing took $(( $(date +%s) - total_start )) s for ${#TARGETS[@]} targets (${SECONDS_EACH} s each, $JOBS at a time)"
if [ ${#failed[@]} -gt 0 ]; then
  log "failing targets: ${failed[*]}"
  exit 1
fi
