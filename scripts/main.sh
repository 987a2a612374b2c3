#!/usr/bin/env bash
# The main job: set up and build, then run the paper's two experiments offline with every
# controller, print the Table 1 metrics beside the paper's values, and write the plots
# (Fig. 7-10 style) and the series into the results folder.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/setup.sh"
RESULTS="${RESULTS:-$ROOT/results}"
mkdir -p "$RESULTS"
log "running the paper's experiments (results in $RESULTS)"
"$BUILD_DIR/tools/hil/hil" paper --out "$RESULTS" | tee "$RESULTS/table.txt"
log "plotting"
/usr/bin/python3 "$ROOT/tools/plots/plot_paper.py" "$RESULTS"
log "done: $RESULTS/table.txt, $RESULTS/*.png, $RESULTS/metrics.json"
