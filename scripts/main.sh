#!/usr/bin/env bash
# The main job: set up, build, then run the paper's experiments offline and write the results.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/setup.sh"
RESULTS="${RESULTS:-$ROOT/results}"
mkdir -p "$RESULTS"
"$BUILD_DIR/tools/hil/hil" plant --scenario "$ROOT/config/scenarios/refsim_open_loop.toml" \
  --csv "$RESULTS/open_loop.csv"
echo "results in $RESULTS"
