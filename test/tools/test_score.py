#!/usr/bin/env python3
"""hil score as a user runs it (docs/benchmark.md): a plugin controller scored beside the reference
(the in-tree builtins library: no rebuild of the bench), the same command resumed (every run
reused, the same score.json bytes), -j 1 and -j 2 give the same bytes, `hil score compare`, and
the errors: a changed released suite, a label count that does not match, a row named like the
reference, a file that is not a scorecard, suites that differ. (The Slurm array job: test_slurm.py;
the SDK's C example scored: test_sdk.py.)

usage: test_score.py HIL_BINARY SOURCE_DIR BUILD_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys

from checklist import check, report


def run(argv, **kw):
    return subprocess.run([str(a) for a in argv], capture_output=True, text=True, timeout=600, **kw)


def read(path, mode="rb"):
    with open(path, mode) as f:
        return f.read()


def main():
    hil, src, build, work = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3]), os.path.abspath(sys.argv[4])
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    lib = os.path.join(build, "ecu", "hil_builtins.so")
    base = [hil, "score", "--controller", f"plugin:{lib}#pid", "--label", "pid_plugin", "--controller", "fuzzy-pid",
            "--ecu-config", "config/ecu.toml",  # relative to the working directory (the source tree)
            "--label", "fuzzy_pid",
            "--seeds", "2", "--progress", "none"]
    a = os.path.join(work, "score 'a'")  # a space and a quote in the path
    p = run(base + ["--out", a, "-j", "2"], cwd=src)
    check("hil score with a plugin row and a built-in row exits 0 and prints the scorecard",
          p.returncode == 0 and "| pid_plugin |" in p.stdout and "| reference_smc | 100.0" in p.stdout,
          p.stderr[-400:])
    first = read(os.path.join(a, "score.json")) if p.returncode == 0 else b"{}"
    score = json.loads(first)
    check("score.json: schema hil-score/1, suite v1, test split, 3 rows, 7 families, every pair",
          score.get("schema") == "hil-score/1" and score.get("suite", {}).get("version") == 1
          and score.get("suite", {}).get("split") == "test" and len(score.get("rows", [])) == 3
          and len(score.get("families", [])) == 7 and len(score.get("pairs", [])) == 3, str(score)[:300])
    check("the reference scores 100 in every family; the others have an interval around their score",
          all(f["scores"]["reference_smc"]["score"] == 100.0 for f in score.get("families", []))
          and all(o["low"] <= o["score"] <= o["high"] for o in score.get("overall", {}).values()))
    check("score.json names no path of this machine (portable): a plugin by its name and fingerprint",
          work not in read(os.path.join(a, "score.json"), "r") and build not in read(os.path.join(a, "score.json"), "r"))
    again = run(base + ["--out", a, "-j", "2"], cwd=src)
    check("the same command again reuses every run and writes the same score.json bytes",
          again.returncode == 0 and "(0 run now" in again.stdout and read(os.path.join(a, "score.json")) == first,
          again.stdout[-300:])
    b = os.path.join(work, "j1")
    q = run(base + ["--out", b, "-j", "1"], cwd=src)
    check("-j 1 and -j 2: score.json, score.md and score.html the same bytes",
          q.returncode == 0 and all(read(os.path.join(a, f)) == read(os.path.join(b, f))
                                    for f in ("score.json", "score.md", "score.html")))
    os.remove(os.path.join(a, "score.json"))
    mg = run([hil, "merge", a], cwd=work)  # elsewhere: batch.toml holds absolute paths
    check("hil merge of the folder from another directory writes the same score.json",
          mg.returncode == 0 and os.path.exists(os.path.join(a, "score.json"))
          and read(os.path.join(a, "score.json")) == first, mg.stderr[-300:])
    dev = os.path.join(work, "dev")
    d = run([hil, "score", "--controller", "pid", "--split", "dev", "--seeds", "2", "--out", dev, "--progress", "none"])
    c = run([hil, "score", "compare", os.path.join(a, "score.json"), os.path.join(dev, "score.json")])
    check("hil score compare: the rows both have, overall and per family, and that the seeds differ",
          d.returncode == 0 and c.returncode == 0 and "reference_smc:" in c.stdout and "roughness" in c.stdout
          and "not paired" in c.stdout, c.stdout[-400:] + c.stderr[-300:])

    # Errors: exit 2 and a message naming what is wrong.
    suite = os.path.join(work, "suite copy")
    shutil.copytree(os.path.join(src, "config", "benchmark", "v1"), suite)
    with open(os.path.join(suite, "profiles", "road_e.toml"), "a") as f:
        f.write("\n# tuned a little\n")
    e = run([hil, "score", "--suite", suite, "--seeds", "1", "--out", os.path.join(work, "x")])
    check("a released suite with a changed file: exit 2, naming the file and asking for a new version",
          e.returncode == 2 and "road_e.toml: changed since suite v1 was released" in e.stderr and "v2" in e.stderr,
          e.stderr[-300:])
    m = run([hil, "score", "manifest", suite])
    check("hil score manifest refuses to rewrite a released suite's MANIFEST", m.returncode == 2, m.stderr[-300:])
    e = run([hil, "score", "--controller", "pid", "--controller", "smc", "--label", "one", "--out", os.path.join(work, "x")])
    check("two --controller rows with one --label: exit 2", e.returncode == 2 and "--label" in e.stderr, e.stderr[-300:])
    e = run([hil, "score", "--controller", "pid", "--label", "reference_smc", "--out", os.path.join(work, "x")])
    check("a row labelled like the reference: exit 2", e.returncode == 2 and "reference" in e.stderr, e.stderr[-300:])
    e = run([hil, "score", "compare", os.path.join(a, "score.json"), os.path.join(a, "batch.toml")])
    check("compare with a file that is not a scorecard: exit 2", e.returncode == 2, e.stderr[-300:])
    other = json.loads(read(os.path.join(a, "score.json"), "r"))
    other["suite"]["version"] = 2
    with open(os.path.join(work, "v2.json"), "w") as f:
        json.dump(other, f)
    e = run([hil, "score", "compare", os.path.join(a, "score.json"), os.path.join(work, "v2.json")])
    check("compare across suite versions: exit 2 (scores of different suites do not compare)",
          e.returncode == 2 and "do not compare" in e.stderr, e.stderr[-300:])
    return report()


if __name__ == "__main__":
    sys.exit(main())
