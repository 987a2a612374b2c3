#!/usr/bin/env bash
# The main job: set up and build, then run the paper's two experiments offline with every
# controller over 20 seeds of the bench profile (about 90 s on 2 cores), print the Table 1 metrics
# (mean +- sd) beside the paper's values and the paired comparison of the SMC against the fuzzy
# PID, and write the plots (Fig. 7-10 style, with the band over the seeds), the series and
# metrics.json into the results folder. HIL_PAPER_ARGS passes options to `hil paper`
# (e.g. "--seeds 5", "--profile ideal" or "-j 1").
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/setup.sh"
RESULTS="${RESULTS:-$ROOT/results}"
mkdir -p "$RESULTS"
log "running the paper's experiments (results in $RESULTS)"
# shellcheck disable=SC2086
# hil paper writes table.txt itself (the table alone; the timing goes to stdout after it). Its runs
# go to every core (-j, default the CPUs available); an interrupted job resumes where it stopped.
# It also draws the figures (tools/plots/plot_paper.py).
"$BUILD_DIR/tools/hil/hil" paper --out "$RESULTS" ${HIL_PAPER_ARGS:-}
log "done: $RESULTS/table.txt, $RESULTS/*.png, $RESULTS/metrics.json"
