#!/usr/bin/env bash
# Stress runs of the HIL tests: repetitions that find flakiness, too long for CI (scripts/test.sh
# runs each once). Needs a built tree (scripts/setup.sh) and root (private network namespaces; the
# CAN guest). Prints counts; exits 1 if any repetition failed.
#
#   scripts/stress_hil.sh [N]        N repetitions of each stage (default 5)
#
# Stages:
#   1. loaded lockstep: N lockstep runs of the paper's soil-pulse experiment on the UDP bus while
#      both cores are busy with another job (two busy loops): the run's records complete in every
#      run (counted), whatever the live capture lost (stated);
#   2. the fault catalogue in lockstep N times on the UDP bus: every assertion with its offline
#      verdict, every time (test/hil/run_fault_catalogue.py --repeat);
#   3. every hil-udp ctest test N times (ctest --repeat until-fail);
#   4. the fault catalogue in lockstep N times in the CAN guest (vcan0 + vcan1), where it exists.
# HIL_STRESS_STAGES="1 2 3 4" selects stages.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
N="${1:-5}"
STAGES="${HIL_STRESS_STAGES:-1 2 3 4}"
HIL="$BUILD_DIR/tools/hil/hil"
OUT="$BUILD_DIR/stress"
[ -x "$HIL" ] || { echo "stress_hil: no $HIL: build first (scripts/setup.sh)" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "stress_hil: needs root (private network namespaces, the CAN guest)" >&2; exit 2; }
case "$N" in '' | *[!0-9]* | 0) echo "stress_hil: N must be a whole number >= 1, not '$N'" >&2; exit 2 ;; esac
mkdir -p "$OUT"
failed=0
note() { printf '\033[1m[stress]\033[0m %s\n' "$*"; }
want() { case " $STAGES " in *" $1 "*) return 0 ;; esac; return 1; }

if want 1; then
  note "1. $N loaded lockstep runs of paper_a_soil_pulse_30s on the UDP bus (two busy loops beside them)"
  busy=()
  for _ in 1 2; do (while :; do :; done) & busy+=($!); done
  complete=0
  for i in $(seq 1 "$N"); do
    run="$OUT/loaded-$i"
    rm -rf "$run"
    "$ROOT/test/netns_run.sh" "$HIL" run --can udp --lockstep --scenario "$ROOT/config/scenarios/paper_a_soil_pulse_30s.toml" \
      --out "$run" --json >"$run.stdout" 2>"$run.stderr"
    rc=$?
    counts=$(python3 - "$run/recording.json" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
own = {s["who"]: s for s in r["sources"]}
live = r["live_capture"] or {}
lost = {ch: v["recorded"] - v["live"] for ch, v in live.items() if v["recorded"] > v["live"]}
print(f'plant {own["plantd"]["plant_records"]} ECU {own["ecud"]["ecu_records"]} records, '
      f'complete {r["complete"]}; the live capture lost {lost if lost else "nothing"}')
EOF
)
    note "  run $i: exit $rc; $counts"
    if [ "$rc" = 0 ] && grep -q "complete True" <<<"$counts" && grep -q "plant 3000 ECU 3000" <<<"$counts"; then
      complete=$((complete + 1))
    else
      failed=1
    fi
  done
  kill "${busy[@]}" 2>/dev/null
  wait "${busy[@]}" 2>/dev/null
  note "1. loaded lockstep: $complete of $N runs with every record (3000 plant, 3000 ECU)"
fi

if want 2; then
  note "2. the fault catalogue in lockstep on the UDP bus, $N times"
  "$ROOT/test/netns_run.sh" python3 "$ROOT/test/hil/run_fault_catalogue.py" --hil "$HIL" --source "$ROOT" \
    --out "$OUT/catalogue-udp" --lockstep-can udp udp://239.74.163.3:43113 --repeat "$N" >"$OUT/catalogue-udp.log" 2>&1
  rc=$?
  grep -E "assertions with the offline verdict|^FAIL .*verdict|fault catalogue:" "$OUT/catalogue-udp.log"
  [ "$rc" = 0 ] || failed=1
fi

if want 3; then
  note "3. every hil-udp ctest test, $N times each (until a failure)"
  ctest --test-dir "$BUILD_DIR" -L hil-udp --repeat "until-fail:$N" --output-on-failure >"$OUT/hil-udp.log" 2>&1
  rc=$?
  grep -E "tests passed|tests failed|\*\*\*Failed|Failed  " "$OUT/hil-udp.log"
  [ "$rc" = 0 ] || failed=1
fi

if want 4; then
  CANVM="$ROOT/../shared/tools/canvm/run-in-can-vm.sh"
  if [ -x "$CANVM" ]; then
    note "4. the fault catalogue in lockstep in the CAN guest (vcan0 + vcan1), $N times"
    # The guest runs all N repetitions: allow each 30 minutes (the runner's default is one hour).
    (cd "$ROOT" && CANVM_TIMEOUT="${CANVM_TIMEOUT:-$((N * 1800 + 600))}" CANVM_IFACES="vcan0 vcan1" "$CANVM" python3 "$ROOT/test/hil/run_fault_catalogue.py" --hil "$HIL" \
      --source "$ROOT" --out "$OUT/catalogue-vcan" --lockstep-can vcan0 vcan1 --repeat "$N") >"$OUT/catalogue-vcan.log" 2>&1
    rc=$?
    grep -E "assertions with the offline verdict|^FAIL .*verdict|fault catalogue:" "$OUT/catalogue-vcan.log"
    [ "$rc" = 0 ] || failed=1
  else
    note "4. SKIPPED: no CAN guest runner at $CANVM"
  fi
fi

note "logs in $OUT; $([ "$failed" = 0 ] && echo "every stage passed" || echo "A STAGE FAILED")"
exit "$failed"
