#!/usr/bin/env python3
"""The `hil` command line on bad input: a clear message naming the key/value and a non-zero exit
(2 for configuration errors), never a crash (signal) or a traceback-like abort.

The daemons too: plantd refuses a control period other than the ECU config's, or one that is not
a whole number of plant ticks, naming both values, before it opens the bus.

usage: test_cli_errors.py HIL_BINARY SOURCE_DIR WORK_DIR PLANTD ECUD
"""
import os
import subprocess
import sys


def sub(text, old, new):
    """text with old replaced by new; old must be there (else the case would test nothing)."""
    if old not in text:
        raise SystemExit(f"test set-up: {old!r} is not in the config any more")
    return text.replace(old, new)


def main():
    global PLANTD, ECUD
    hil, src, work = sys.argv[1:4]
    PLANTD, ECUD = sys.argv[4:6]
    os.makedirs(work, exist_ok=True)
    plant = open(os.path.join(src, "config", "plant.toml")).read()
    ecu = open(os.path.join(src, "config", "ecu.toml")).read()
    assert "period_s = 0.01 " in ecu and 'tractor = "plant.toml"' in ecu
    ecu = sub(ecu, 'tractor = "plant.toml"', 'tractor = "' + os.path.join(src, "config", "plant.toml") + '"')
    steady = os.path.join(src, "config", "scenarios", "steady.toml")

    def write(name, text):
        p = os.path.join(work, name)
        with open(p, "w") as f:
            f.write(text)
        return p

    cases = [
        ("out of range", ["plant", "--config", write("range.toml", sub(plant, "tractor_mass_kg = 5400.0", "tractor_mass_kg = -1.0")),
                          "--scenario", steady, "--csv", os.path.join(work, "x.csv")],
         2, "[body] tractor_mass_kg = -1 is out of range"),
        ("missing key", ["plant", "--config", write("missing.toml", sub(plant, "tick_s = 1e-3\n", "")),
                         "--scenario", steady, "--csv", os.path.join(work, "x.csv")],
         2, "[integrator] tick_s: missing key"),
        ("unknown key", ["plant", "--config", write("unknown.toml", sub(plant, "[valve]", "[valve]\ngain = 1.0")),
                         "--scenario", steady, "--csv", os.path.join(work, "x.csv")],
         2, "[valve] gain: unknown key"),
        ("wrong type", ["plant", "--config", write("type.toml", sub(plant, "max_order = 12", "max_order = 2.5")),
                        "--scenario", steady, "--csv", os.path.join(work, "x.csv")],
         2, "[integrator] max_order: expected an integer"),
        ("syntax", ["plant", "--config", write("syntax.toml", sub(plant, "[engine]", "[engine")),
                    "--scenario", steady, "--csv", os.path.join(work, "x.csv")],
         2, "TOML syntax error"),
        ("missing scenario", ["plant", "--scenario", os.path.join(work, "nope.toml"), "--csv", os.path.join(work, "x.csv")],
         2, "nope.toml: no such file"),
        ("valve out of range", ["plant", "--scenario", steady, "--valve-voltage", "7", "--csv", os.path.join(work, "x.csv")],
         2, "--valve-voltage 7"),
        ("bad valve profile", ["plant", "--scenario", steady, "--valve-profile", write("v.csv", "t_s,valve_V\n0,2.8\n0,3\n"),
                               "--csv", os.path.join(work, "x.csv")],
         2, "is not after the previous row"),
        ("unwritable csv", ["plant", "--scenario", steady, "--csv", "/nonexistent/dir/x.csv"], 1,
         "cannot open for writing /nonexistent/dir/x.csv"),
        ("full disk", ["plant", "--scenario", steady, "--csv", "/dev/full"], 1, "/dev/full"),
        ("plantd period mismatch", [PLANTD, "--scenario", steady, "--control-period", "0.02", "--can", "nonexistent0"], 2,
         "--control-period 0.020000 s differs from the ECU's period 0.010000 s"),
        ("plantd period not a whole number of ticks",
         [PLANTD, "--scenario", steady, "--ecu-config", write("ecu_period.toml", sub(ecu, "period_s = 0.01 ", "period_s = 0.0105 ")),
          "--can", "nonexistent0"], 2, "control period 0.010500 s is not a whole number of plant ticks (0.001000 s)"),
        ("ecud bad controller", [ECUD, "--controller", "lqr", "--can", "nonexistent0"], 2, 'unknown controller "lqr"'),
        ("plantd without its CAN interface", [PLANTD, "--scenario", steady, "--can", "nonexistent0"], 1, "nonexistent0"),
        ("soak with a bad duration", ["soak", "--duration", "10x"], 2, "--duration 10x: not a duration"),
        ("soak without its bus", ["soak", "--duration", "5s", "--can", "nonexistent0", "--out",
                                  os.path.join(work, "soak 'run'")], 3, "nonexistent0"),
        ("no subcommand", [], 2, "hil: A subcommand is required"),
    ]
    failed = 0
    for name, args, code, needle in cases:
        cmd = args if args and args[0] in (PLANTD, ECUD) else [hil] + args
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
        out = p.stdout + p.stderr
        good = p.returncode == code and needle in out
        failed += 0 if good else 1
        print(f"{'ok  ' if good else 'FAIL'} {name}: exit {p.returncode} (want {code}): {out.strip().splitlines()[-1] if out.strip() else ''}")
    print(f"{len(cases) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
