#!/usr/bin/env python3
"""The main job end to end, shortened: `hil paper` on every experiment and controller row, then the
plot script. Checks what a user gets: the table with every row, metrics.json with every run, one
CSV and one LCM log per run, the PNG figures, and that the logs report the same metrics.

usage: test_main_job.py HIL_BINARY SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys


def main():
    hil, src, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    p = subprocess.run([hil, "paper", "--out", work, "--duration", "12"], capture_output=True, text=True, timeout=600)
    checks = [("hil paper exits 0", p.returncode == 0, p.stderr.strip().splitlines()[-1:] if p.returncode else "")]
    rows = ["smc", "fuzzy_pid", "pid", "smc_paper_tuning", "fuzzy_pid_paper_tuning"]
    checks.append(("the table has every row and the paper's values",
                   all(f"ours: {r} " in p.stdout for r in rows) and "paper: smc" in p.stdout, ""))
    metrics = json.load(open(os.path.join(work, "metrics.json")))
    checks.append(("metrics.json has every run", len(metrics) == 2 * len(rows), f"{len(metrics)} entries"))
    files = set(os.listdir(work))
    missing = [f"{e}_{r}.{x}" for e in "ab" for r in rows for x in ("csv", "lcm") if f"{e}_{r}.{x}" not in files]
    checks.append(("one CSV and one LCM log per run", not missing, f"missing {missing}"))
    q = subprocess.run(["/usr/bin/python3", os.path.join(src, "tools", "plots", "plot_paper.py"), work],
                       capture_output=True, text=True, timeout=300)
    pngs = sorted(f for f in os.listdir(work) if f.endswith(".png"))
    checks.append(("the plots are written", q.returncode == 0 and len(pngs) == 4, f"{pngs} {q.stderr.strip()[-200:]}"))
    r = subprocess.run([hil, "report", os.path.join(work, "a_smc.lcm"), "--json", "--no-plots"],
                       capture_output=True, text=True, timeout=300)
    rep = json.loads(r.stdout.strip().splitlines()[-1]) if r.stdout.strip() else {}
    mine = next(m for m in metrics if m["controller"] == "smc" and m["scenario"].startswith("paper_a"))
    keys = ["mad", "variance", "max_dev", "response_time_s", "depth_cm_min", "depth_cm_max", "draft_N_min", "draft_N_max"]
    checks.append(("hil report on a run's LCM log gives that run's metrics",
                   r.returncode == 0 and all(rep.get(k) == mine[k] for k in keys), ""))
    failed = 0
    for name, ok, detail in checks:
        failed += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} {name} {detail}")
    print(f"{len(checks) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
