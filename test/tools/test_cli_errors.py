#!/usr/bin/env python3
"""The `hil` command line on bad input: a clear message naming the key/value and a non-zero exit
(2 for configuration errors), never a crash (signal) or a traceback-like abort.

usage: test_cli_errors.py HIL_BINARY SOURCE_DIR WORK_DIR
"""
import os
import subprocess
import sys


def main():
    hil, src, work = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    plant = open(os.path.join(src, "config", "plant.toml")).read()
    steady = os.path.join(src, "config", "scenarios", "steady.toml")

    def write(name, text):
        p = os.path.join(work, name)
        with open(p, "w") as f:
            f.write(text)
        return p

    cases = [
        ("out of range", ["plant", "--config", write("range.toml", plant.replace("tractor_mass_kg = 5400.0", "tractor_mass_kg = -1.0")),
                          "--scenario", steady, "--csv", os.path.join(work, "x.csv")],
         2, "[body] tractor_mass_kg = -1 is out of range"),
        ("missing key", ["plant", "--config", write("missing.toml", plant.replace("tick_s = 1e-3\n", "")),
                         "--scenario", steady, "--csv", os.path.join(work, "x.csv")],
         2, "[integrator] tick_s: missing key"),
        ("unknown key", ["plant", "--config", write("unknown.toml", plant.replace("[valve]", "[valve]\ngain = 1.0")),
                         "--scenario", steady, "--csv", os.path.join(work, "x.csv")],
         2, "[valve] gain: unknown key"),
        ("wrong type", ["plant", "--config", write("type.toml", plant.replace("max_order = 5", "max_order = 2.5")),
                        "--scenario", steady, "--csv", os.path.join(work, "x.csv")],
         2, "[integrator] max_order: expected an integer"),
        ("syntax", ["plant", "--config", write("syntax.toml", plant.replace("[engine]", "[engine")),
                    "--scenario", steady, "--csv", os.path.join(work, "x.csv")],
         2, "TOML syntax error"),
        ("missing scenario", ["plant", "--scenario", os.path.join(work, "nope.toml"), "--csv", os.path.join(work, "x.csv")],
         2, "nope.toml: no such file"),
        ("valve out of range", ["plant", "--scenario", steady, "--valve-voltage", "7", "--csv", os.path.join(work, "x.csv")],
         2, "--valve-voltage 7"),
        ("bad valve profile", ["plant", "--scenario", steady, "--valve-profile", write("v.csv", "t_s,valve_V\n0,2.8\n0,3\n"),
                               "--csv", os.path.join(work, "x.csv")],
         2, "is not after the previous row"),
        ("unwritable csv", ["plant", "--scenario", steady, "--csv", "/nonexistent/dir/x.csv"], 2, "cannot open for writing"),
        ("no subcommand", [], 106, "A subcommand is required"),
    ]
    failed = 0
    for name, args, code, needle in cases:
        p = subprocess.run([hil] + args, capture_output=True, text=True, timeout=60)
        out = p.stdout + p.stderr
        good = p.returncode == code and needle in out
        failed += 0 if good else 1
        print(f"{'ok  ' if good else 'FAIL'} {name}: exit {p.returncode} (want {code}): {out.strip().splitlines()[-1] if out.strip() else ''}")
    print(f"{len(cases) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
