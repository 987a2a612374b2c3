#!/usr/bin/env python3
"""Every numeric command-line value is checked like a config value, by every program.

For every `hil` subcommand (nested ones too) and every daemon, the numeric options are read from
its --help (CLI11 prints each option's type, INT, UINT or FLOAT, and its declared range). Each
integer option is given "-3" (where negatives are refused: UINT, or a range from 0 up), "1.5",
"abc" and the values just outside its range; each float option "abc", "nan" and the values just
outside its range. Each must exit 2 at once with the program, the option and the value named on
stderr, and must start no work: the command runs in an empty folder that must stay empty. --help exits 0.

usage: test_cli_values.py HIL SOURCE_DIR WORK_DIR PLANTD ECUD GATEWAYD
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import time

OPTION = re.compile(r"^  (-[\w-]+(?:,-[\w-]+)*)\s+(INT|UINT|FLOAT)\b(.*)$")
RANGE = re.compile(r"in \[([-+\d.e]+) - ([-+\d.e]+)\]")
QUICK_S = 5.0  # a refused value ends the program before any work; a run would take longer


def help_text(cmd):
    p = subprocess.run(cmd + ["--help"], capture_output=True, text=True, timeout=30)
    if p.returncode != 0:
        raise SystemExit(f"FAIL {' '.join(cmd)} --help: exit {p.returncode}, want 0\n{p.stderr}")
    return p.stdout


def subcommands(text):
    """The names in the Subcommands: section of a CLI11 help text."""
    names, inside = [], False
    for line in text.splitlines():
        if line.startswith("Subcommands:"):
            inside = True
        elif inside and re.match(r"^  \S", line):
            names.append(line.split()[0])
        elif inside and line and not line.startswith(" "):
            inside = False
    return names


def numeric_options(text):
    """(long name, type, (low, high) or None) of each INT, UINT and FLOAT option of a help text."""
    found = []
    for line in text.splitlines():
        m = OPTION.match(line)
        if not m:
            continue
        name = max(m.group(1).split(","), key=len)
        r = RANGE.search(m.group(3))
        found.append((name, m.group(2), (float(r.group(1)), float(r.group(2))) if r else None))
    return found


def bad_values(kind, rng):
    """The values an option of this type and range must refuse."""
    if kind == "FLOAT":
        values = ["abc", "nan"]
    else:
        values = ["1.5", "abc"]
        if kind == "UINT" or (rng and rng[0] >= 0):
            values.insert(0, "-3")
    if rng:
        fmt = (lambda x: repr(x)) if kind == "FLOAT" else (lambda x: str(int(x)))
        lo, hi = rng
        if abs(lo) < 1e15:
            values.append(fmt(lo - 1))
        if abs(hi) < 1e15:
            values.append(fmt(hi + 1))
    return list(dict.fromkeys(values))


def main():
    hil, src, work, plantd, ecud, gatewayd = sys.argv[1:7]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    steady = os.path.join(src, "config", "scenarios", "steady.toml")
    # What each command needs besides the value under test to do its work, so that a value let
    # through would start it (and leave files behind).
    base = {
        ("offline",): ["--scenario", steady, "--csv", "out.csv"],
        ("plant",): ["--scenario", steady, "--csv", "out.csv"],
        ("run",): ["--scenario", steady, "--out", "run"],
        (plantd,): ["--scenario", steady],
        (gatewayd,): ["--scenario", steady],
    }
    programs = [[plantd], [ecud], [gatewayd]]
    pending = [[hil, s] for s in subcommands(help_text([hil]))]
    while pending:  # every hil subcommand, and theirs (hil batch run, hil score compare, ...)
        cmd = pending.pop(0)
        programs.append(cmd)
        pending += [cmd + [s] for s in subcommands(help_text(cmd))]

    cases = [([hil, "offline"], "--seed", "-3")]  # the wrap-around that started this test
    for cmd in programs:
        for name, kind, rng in numeric_options(help_text(cmd)):
            cases += [(cmd, name, v) for v in bad_values(kind, rng)]

    failed = 0
    commands = set()
    for i, (cmd, name, value) in enumerate(cases):
        key = tuple(cmd[1:]) if cmd[0] == hil else (cmd[0],)
        commands.add(key)
        where = os.path.join(work, f"case{i}")
        os.makedirs(where)
        t0 = time.monotonic()
        # In its own session, so that a command that does start work is ended with its children.
        p = subprocess.Popen(cmd + base.get(key, []) + [name, value], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, cwd=where, start_new_session=True)
        try:
            _, stderr = p.communicate(timeout=QUICK_S)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            _, stderr = p.communicate()
        took = time.monotonic() - t0
        left = os.listdir(where)
        named = stderr.startswith(os.path.basename(cmd[0]) + ": ") and name in stderr and value in stderr
        good = p.returncode == 2 and named and not left and took < QUICK_S
        failed += 0 if good else 1
        shown = " ".join(os.path.basename(c) if i == 0 else c for i, c in enumerate(cmd))
        first = stderr.strip().splitlines()[0] if stderr.strip() else ""
        if not good:
            print(f"FAIL {shown} {name} {value}: exit {p.returncode} (want 2) in {took:.1f} s, left {left}: {first}")
        else:
            print(f"ok   {shown} {name} {value}: {first}")
    print(f"{len(cases)} (command, option, value) combinations over {len(commands)} commands: "
          f"{len(cases) - failed} refused as they should be, {failed} not")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
