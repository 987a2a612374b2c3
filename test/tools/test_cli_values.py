#!/usr/bin/env python3
"""Every numeric command-line value is checked like a config value, by every program.

For every `hil` subcommand (nested ones too) and every daemon, the numeric options are read from
its --help (CLI11 prints each option's type, INT, UINT or FLOAT, and its declared range: "in [lo -
hi]", "in (lo - hi]" when lo itself is refused, "... or S" when one value outside it means
something of its own, runtime/cli.hpp). Every float option must declare a range (but those listed
in NO_RANGE, whose range is checked later from a config file). Each integer option is given "-3"
(where negatives are refused: UINT, or a range from 0 up), "1.5", "abc", "010" and "0x10" (decimal
only) and the values just outside its range; each float option "abc", "nan", -1 and 0 where its
range refuses them, a value between its sentinel and its range, and the values just outside its
range. Each must exit 2 at once with the command (program and subcommands), the option and the
value named on stderr, and must start no work: the command runs in an empty folder that must stay
empty. The ends of each range (and its sentinel) must be accepted: given with --help, which CLI11
acts on only after every value passed its checks, they exit 0 and start nothing. --help exits 0.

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
NUMBER = r"[-+\d.e]+"
RANGE = re.compile(rf"in ([\[(])({NUMBER}) - ({NUMBER})\](?: or ({NUMBER}))?")
# Float options whose range depends on a config file, refused there (exit 2, test_cli_errors.py).
NO_RANGE = {(("plant",), "--valve-voltage")}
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


class Range:
    """What an option's --help says it accepts: lo..hi (lo itself refused if low_open), or sentinel."""

    def __init__(self, m):
        self.low_open = m.group(1) == "("
        self.lo, self.hi = float(m.group(2)), float(m.group(3))
        self.sentinel = float(m.group(4)) if m.group(4) else None

    def accepts(self, x):
        return x == self.sentinel or ((x > self.lo if self.low_open else x >= self.lo) and x <= self.hi)


def numeric_options(text):
    """(long name, type, Range or None) of each INT, UINT and FLOAT option of a help text."""
    found = []
    for line in text.splitlines():
        m = OPTION.match(line)
        if not m:
            continue
        name = max(m.group(1).split(","), key=len)
        r = RANGE.search(m.group(3))
        found.append((name, m.group(2), Range(r) if r else None))
    return found


def bad_values(kind, rng):
    """The values an option of this type and range must refuse."""
    if kind == "FLOAT":
        values = ["abc", "nan"]
    else:
        values = ["1.5", "abc", "010", "0x10"]
        if kind == "UINT" or (rng and rng.lo >= 0):
            values.insert(0, "-3")
    if rng:
        fmt = (lambda x: repr(x)) if kind == "FLOAT" else (lambda x: str(int(x)))
        tries = [rng.lo if rng.low_open else rng.lo - 1, rng.hi + 1]
        if kind == "FLOAT":
            tries += [-1.0, 0.0, -2.0]  # -2: where -1 is the sentinel ("never")
            if rng.sentinel is not None:
                tries.append((rng.sentinel + rng.lo) / 2)  # neither the sentinel nor in the range
        values += [fmt(x) for x in tries if abs(x) < 1e15 and not rng.accepts(x)]
    return list(dict.fromkeys(values))


def good_values(kind, rng):
    """Values an option of this type and range must accept: its range's ends, its sentinel."""
    fmt = (lambda x: repr(x)) if kind == "FLOAT" else (lambda x: str(int(x)))
    if not rng:
        return [] if kind == "FLOAT" else ["0", "7"]
    values = [rng.hi, (rng.lo + rng.hi) / 2 if rng.low_open else rng.lo]
    if rng.sentinel is not None:
        values.append(rng.sentinel)
    return list(dict.fromkeys(fmt(x) for x in values if abs(x) < 1e15))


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

    def shown(cmd):
        return " ".join(os.path.basename(c) if i == 0 else c for i, c in enumerate(cmd))

    failed = 0
    cases = [([hil, "offline"], "--seed", "-3")]  # the wrap-around that started this test
    cases += [([hil, "offline"], "--seed", "010"), ([hil, "plant"], "--duration", "-1")]  # base 0; vector::reserve
    accepted = []
    for cmd in programs:
        for name, kind, rng in numeric_options(help_text(cmd)):
            cases += [(cmd, name, v) for v in bad_values(kind, rng)]
            accepted += [(cmd, name, v) for v in good_values(kind, rng)]
            if kind == "FLOAT" and not rng and (tuple(cmd[1:]), name) not in NO_RANGE:
                failed += 1
                print(f"FAIL {shown(cmd)} {name}: a FLOAT option without a declared range in its --help")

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
        named = stderr.startswith(shown(cmd) + ": ") and name in stderr and value in stderr
        good = p.returncode == 2 and named and not left and took < QUICK_S
        failed += 0 if good else 1
        first = stderr.strip().splitlines()[0] if stderr.strip() else ""
        if not good:
            print(f"FAIL {shown(cmd)} {name} {value}: exit {p.returncode} (want 2) in {took:.1f} s, left {left}: {first}")
        else:
            print(f"ok   {shown(cmd)} {name} {value}: {first}")

    for cmd, name, value in accepted:
        where = os.path.join(work, "accepted")
        os.makedirs(where, exist_ok=True)
        p = subprocess.run(cmd + [name, value, "--help"], capture_output=True, text=True, cwd=where, timeout=30)
        good = p.returncode == 0 and "Usage:" in p.stdout and not os.listdir(where)
        failed += 0 if good else 1
        first = p.stderr.strip().splitlines()[0] if p.stderr.strip() else ""
        print(f"{'ok  ' if good else 'FAIL'} {shown(cmd)} {name} {value} --help: exit {p.returncode} (want 0) {first}")

    # One accepted boundary for real, where a run is short: hil plant for the shortest scenario time.
    where = os.path.join(work, "plant-shortest")
    os.makedirs(where)
    p = subprocess.run([hil, "plant"] + base[("plant",)] + ["--duration", "0.001"], capture_output=True, text=True,
                       cwd=where, timeout=60)
    good = p.returncode == 0 and os.path.exists(os.path.join(where, "out.csv"))
    failed += 0 if good else 1
    print(f"{'ok  ' if good else 'FAIL'} hil plant --duration 0.001: exit {p.returncode} (want 0, out.csv written)")

    tried = len(cases) + len(accepted) + 1
    print(f"{tried} (command, option, value) combinations over {len(commands)} commands: {len(cases)} to refuse, "
          f"{len(accepted) + 1} to accept; {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
