#!/usr/bin/env python3
"""Batches of offline runs on this machine (docs/scale.md), as a user meets them:

- the merged table of a sweep and of the paper's experiments is the same bytes with -j 1 and -j 2;
- a batch interrupted with SIGINT exits 130, keeps what was done, and the same command resumes it
  (reusing the runs done) to the same table;
- a changed input makes its runs stale: they run again, and hil merge refuses until they have;
- a run that fails is that run only: named with its cause, the others are committed, exit 1;
- a batch file with a bad key or a grid key that ecu.toml does not know: exit 2 naming it;
- --slurm-print writes the array job (a folder with a space and a quote) without submitting;
- hil batch run --shard k of n, over every k, merges to the same table as one local run.

usage: test_batch.py HIL_BINARY SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

from checklist import check, report


def run(argv, **kw):
    return subprocess.run(argv, capture_output=True, text=True, timeout=kw.pop("timeout", 600), **kw)


def read(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


def main():
    hil, src, work = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    scen = os.path.join(src, "config", "scenarios")
    sweep = [hil, "sweep", "--controller", "smc", "--controller", "fuzzy-pid",
             "--scenario", os.path.join(scen, "paper_a_soil_pulse_30s.toml"),
             "--scenario", os.path.join(scen, "paper_b_target_pulse_30s.toml"),
             "--duration", "12", "--seeds", "3", "--set", "smc.boundary_layer_psi=0.15,0.25", "--progress", "lines"]

    # -j 1 against -j 2: the same bytes.
    p1 = run(sweep + ["--out", os.path.join(work, "j1"), "-j", "1"])
    p2 = run(sweep + ["--out", os.path.join(work, "j2"), "-j", "2"])
    check("hil sweep -j 1 and -j 2 exit 0", p1.returncode == 0 and p2.returncode == 0,
          (p1.stderr + p2.stderr).strip()[-300:])
    same = all(read(os.path.join(work, "j1", f), "rb") == read(os.path.join(work, "j2", f), "rb")
               for f in ("sweep.txt", "sweep.json")) if p1.returncode == 0 and p2.returncode == 0 else False
    check("the sweep's merged table and JSON are the same bytes with -j 1 and -j 2", same)
    runs = len(os.listdir(os.path.join(work, "j1", "runs"))) if p1.returncode == 0 else 0
    check("the batch expands to scenarios x (smc: 2 grid points, fuzzy-pid: 1) x seeds = 18 runs, one folder each",
          runs == 18, f"{runs}")
    check("the table names every row and the best point of the row the grid tunes (only)",
          "# best for smc by the criterion" in p1.stdout and "fuzzy-pid" in p1.stdout
          and "# best for fuzzy-pid" not in p1.stdout, p1.stdout[-400:])
    check("the progress is reported", "runs done" in p2.stderr, p2.stderr[-200:])
    ids = sorted(os.listdir(os.path.join(work, "j1", "runs"))) if runs else []
    check("run ids are stable names: scenario.row[.gNNN].sSEED (no grid point for a row the grid does not tune)",
          "paper_a_soil_pulse_30s.smc.g001.s3" in ids and "paper_b_target_pulse_30s.fuzzy-pid.s1" in ids,
          f"{ids[:3]}")

    # The paper's experiments (series, bands, first-seed files) with -j 1 and -j 2.
    paper = [hil, "paper", "--duration", "8", "--seeds", "2", "--progress", "none", "--no-plots"]
    q1 = run(paper + ["--out", os.path.join(work, "paper1"), "-j", "1"])
    q2 = run(paper + ["--out", os.path.join(work, "paper2"), "-j", "2"])
    files = ["table.txt", "metrics.json", "a_smc_band.csv", "b_fuzzy_pid_band.csv", "a_smc.csv"]
    same = q1.returncode == 0 and q2.returncode == 0 and all(
        read(os.path.join(work, "paper1", f), "rb") == read(os.path.join(work, "paper2", f), "rb") for f in files)
    check("hil paper: table.txt, metrics.json, bands and series the same bytes with -j 1 and -j 2", same,
          (q1.stderr + q2.stderr).strip()[-300:])
    check("hil paper's stdout is the table, then the timing",
          q1.returncode == 0 and q1.stdout.startswith(read(os.path.join(work, "paper1", "table.txt")))
          and "runs per core-hour" in q1.stdout, q1.stdout[-300:])
    m = run([hil, "merge", os.path.join(work, "paper2")])
    check("hil merge on the paper's folder prints the same table",
          m.returncode == 0 and m.stdout == read(os.path.join(work, "paper1", "table.txt")), m.stderr[-300:])

    # Interrupted, then resumed by the same command.
    out = os.path.join(work, "resume")
    longer = [a if a != "12" else "30" for a in sweep]
    ref = run(longer + ["--out", os.path.join(work, "resume_ref"), "-j", "2"])
    proc = subprocess.Popen(longer + ["--out", out, "-j", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    t0 = time.time()
    committed = 0
    while time.time() - t0 < 120 and proc.poll() is None:
        rdir = os.path.join(out, "runs")
        committed = sum(os.path.exists(os.path.join(rdir, d, "result.json"))
                        for d in (os.listdir(rdir) if os.path.isdir(rdir) else []))
        if committed >= 4:
            proc.send_signal(signal.SIGINT)
            break
        time.sleep(0.01)
    so, se = proc.communicate(timeout=120)
    check("SIGINT stops the batch with exit 130 and says the same command resumes",
          proc.returncode == 130 and "resumes where it stopped" in se, f"rc {proc.returncode}: {se[-300:]}")
    st = run([hil, "batch", "status", out])
    done = int(st.stdout.split(" done")[0].split()[-1]) if " done" in st.stdout else -1
    check("hil batch status: some runs done, the others to do (exit 1)",
          st.returncode == 1 and 4 <= done < 18, st.stdout.strip())
    again = run(longer + ["--out", out, "-j", "2"])
    check("the same command resumes: the runs done are reused",
          again.returncode == 0 and f"{done} reused" in again.stdout, again.stdout[-300:] + again.stderr[-300:])
    short = []
    for d in sorted(os.listdir(os.path.join(out, "runs"))):
        res = os.path.join(out, "runs", d, "result.json")
        if os.path.exists(res) and abs(json.load(open(res))["simulated_s"] - 30.0) > 0.02:
            short.append(d)
    check("no run cut short by the stop was committed (every result simulated the 30 s)", not short, f"{short}")
    check("the resumed batch's table equals the uninterrupted one's",
          ref.returncode == 0 and again.returncode == 0
          and read(os.path.join(out, "sweep.txt"), "rb") == read(os.path.join(work, "resume_ref", "sweep.txt"), "rb"))

    # A changed input: its runs are stale.
    ecu = os.path.join(work, "my ecu.toml")
    with open(ecu, "w") as fh:  # a copy of the tuning, its tractor file named absolutely
        fh.write(read(os.path.join(src, "config", "ecu.toml")).replace(
            'tractor = "plant.toml"', 'tractor = "%s"' % os.path.join(src, "config", "plant.toml")))
    mc = [hil, "sweep", "--controller", "smc", "--scenario", os.path.join(scen, "steady.toml"), "--duration", "3",
          "--seeds", "2", "--ecu-config", ecu, "--out", os.path.join(work, "stale"), "--progress", "none"]
    first = run(mc)
    with open(ecu, "a") as f:
        f.write("\n# a comment: the file's bytes changed\n")
    mg = run([hil, "merge", os.path.join(work, "stale")])
    check("after a config file changed, hil merge refuses: the results are stale (exit 1)",
          first.returncode == 0 and mg.returncode == 1 and "other inputs" in mg.stderr,
          first.stderr[-300:] + mg.stderr[-300:])
    rerun = run(mc)
    check("and the batch runs them again (0 reused)", rerun.returncode == 0 and "0 reused" in rerun.stdout,
          rerun.stdout[-200:])

    # One failing run does not take the batch down.
    bad = [hil, "sweep", "--controller", "smc", "--scenario", os.path.join(scen, "steady.toml"),
           "--scenario", os.path.join(src, "test", "hil", "faults", "kill_plantd.toml"), "--duration", "4",
           "--seeds", "2", "--out", os.path.join(work, "failing"), "--progress", "none"]
    f = run(bad)
    check("a run that fails: exit 1, the run named with its cause",
          f.returncode == 1 and "run failed: kill_plantd.smc.s1" in f.stderr and "separate processes" in f.stderr,
          f.stderr[-400:])
    st = run([hil, "batch", "status", os.path.join(work, "failing"), "--list"])
    check("the other runs are committed (hil batch status --list)",
          "steady.smc.s1" in st.stdout and "2 done" in st.stdout and "failed: " in st.stdout, st.stdout[-400:])

    # Batch files: a bad key and an unknown grid key.
    bf = os.path.join(work, "bad batch.toml")
    with open(bf, "w") as fh:
        fh.write('report = "sweep"\nseeds = 2\nsedes = 3\n[scenarios]\nsteady = "%s"\n[controllers.smc]\n'
                 'controller = "smc"\n' % os.path.join(scen, "steady.toml"))
    b = run([hil, "sweep", "--batch", bf, "--out", os.path.join(work, "bf")])
    check("a batch file with an unknown key: exit 2 naming the file and the key",
          b.returncode == 2 and "bad batch.toml" in b.stderr and "sedes" in b.stderr, b.stderr.strip())
    with open(bf, "w") as fh:
        fh.write('report = "sweep"\n[scenarios]\nsteady = "%s"\n[controllers.smc]\ncontroller = "smc"\n'
                 '[grid]\n"smc.no_such_gain" = [1, 2]\n' % os.path.join(scen, "steady.toml"))
    b = run([hil, "sweep", "--batch", bf, "--out", os.path.join(work, "bf")])
    check("a grid key that ecu.toml does not have: exit 2 naming it, before any run",
          b.returncode == 2 and "no_such_gain" in b.stderr and not os.path.exists(os.path.join(work, "bf", "runs")),
          b.stderr.strip())
    with open(bf, "w") as fh:
        fh.write('report = "sweep"\nseeds = 2\nduration_s = 3\n[scenarios]\nsteady = "%s"\n'
                 '[controllers.smc]\ncontroller = "smc"\n[controllers.pid]\ncontroller = "pid"\n'
                 '[grid]\n"inputs.slip_filter_time_constant_s" = [0.05, 0.1]\n' % os.path.join(scen, "steady.toml"))
    good = run([hil, "sweep", "--batch", bf, "--out", os.path.join(work, "from file"), "--progress", "none"])
    check("a batch file runs (2 rows x 2 points x 2 seeds)",
          good.returncode == 0 and len(os.listdir(os.path.join(work, "from file", "runs"))) == 8, good.stderr[-300:])

    # Shards: every shard of the batch run on its own merges to the same table.
    shard_dir = os.path.join(work, "it's sharded")
    pr = run(sweep + ["--out", shard_dir, "--slurm-print", "--slurm-shards", "3"])
    script = os.path.join(shard_dir, "slurm", "array.sbatch")
    text = read(script) if os.path.exists(script) else ""
    check("--slurm-print writes the array job and prints it (3 tasks), submitting nothing",
          pr.returncode == 0 and "#SBATCH --array=0-2" in text and pr.stdout == text
          and "batch run '" in text and "'\\''s sharded" in text, pr.stderr[-300:])
    rcs = [run([hil, "batch", "run", shard_dir, "--shard", str(k), "--shards", "3", "-j", "1",
                "--progress", "none"]).returncode for k in range(3)]
    mg = run([hil, "merge", shard_dir])
    check("hil batch run over 3 shards, then hil merge: the -j 1 table",
          rcs == [0, 0, 0] and mg.returncode == 0 and mg.stdout == read(os.path.join(work, "j1", "sweep.txt")),
          f"{rcs} {mg.stderr[-300:]}")
    js = run([hil, "merge", shard_dir, "--json"])
    doc = json.loads(js.stdout) if js.returncode == 0 else {}
    check("hil merge --json: every row, grid point and scenario", len(doc.get("rows", [])) == (2 + 1) * 2,
          js.stderr[-200:])
    nb = run([hil, "merge", work])
    check("hil merge on a folder that is no batch: exit 2 saying so",
          nb.returncode == 2 and "not a batch folder" in nb.stderr, nb.stderr.strip())

    return report()


if __name__ == "__main__":
    sys.exit(main())
