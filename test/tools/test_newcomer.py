#!/usr/bin/env python3
"""What stopped or misled a newcomer (issue 25), each tried as a user types it, from an empty folder
outside the repository (with a space in its name), in a private network namespace
(test/netns_run.sh) for the commands that need the UDP bus:

- a case file saved anywhere with `base = "scenarios/steady.toml"` runs; a `base` that names no file
  is an error naming the case file, the key and both places looked in;
- `hil can-log --dir` makes its folder;
- `hil report` on a log holding two runs says so and evaluates the one `--run` names;
- `fuzzy_pid` is `fuzzy-pid` on every command; `hil offline --duration`;
- an override's error names the option or the batch file that gave it, not ecu.toml;
- `hil run --json` has the profile and the seed, as `hil offline --json`;
- a copy of the build's programs in another folder runs its own daemons (`hil run --lockstep`,
  `hil test`), and a missing one is named.

usage: test_newcomer.py BUILD_DIR SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys

from checklist import check, report

ECU_BUS = "udp://239.74.163.3:43113"


def run(argv, cwd, timeout=300, **kw):
    return subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout, **kw)


def main():
    build, src, work = (os.path.abspath(a) for a in sys.argv[1:4])
    shutil.rmtree(work, ignore_errors=True)
    here = os.path.join(work, "an empty folder")
    os.makedirs(here)
    hil = os.path.join(build, "tools", "hil", "hil")
    steady = os.path.join(src, "config", "scenarios", "steady.toml")

    # 1. A case file of one's own, anywhere.
    case = os.path.join(here, "my_case.toml")
    with open(case, "w") as f:
        f.write('description = "mine"\nbase = "scenarios/steady.toml"\nduration_s = 2.0\n'
                '[test]\ncontroller = "smc"\nmodes = ["offline"]\n'
                '[[expect]]\nname = "slip below 0.5"\ncheck = "max_abs"\nsignal = "plant.slip"\nbelow = 0.5\n')
    r = run([hil, "test", "my_case.toml"], here)
    check("a case saved in an empty folder with base = \"scenarios/steady.toml\" runs", r.returncode == 0,
          r.stdout[-400:] + r.stderr[-400:])
    with open(case) as f:
        text = f.read().replace("scenarios/steady.toml", "../../../config/scenarios/steady.toml")
    with open(case, "w") as f:
        f.write(text)
    r = run([hil, "test", "my_case.toml"], here)
    check("a base that names no file: exit 2 naming the case file, the key and where it looked",
          r.returncode == 2 and "my_case.toml: base = \"../../../config/scenarios/steady.toml\"" in r.stderr
          and "config folder" in r.stderr, f"{r.returncode}: {r.stderr.strip()[-400:]}")

    # 2. hil can-log makes its folder.
    r = run([hil, "can-log", "--can", "udp", "--dir", "logs of mine", "--duration", "0.3"], here)
    logs = os.path.join(here, "logs of mine")
    check("hil can-log --can udp --dir 'logs of mine' makes the folder and writes its log",
          r.returncode == 0 and os.path.isdir(logs) and any(f.startswith("candump-") for f in os.listdir(logs)),
          f"{r.returncode}: {r.stderr.strip()[-300:]}")

    # 3. Two runs in one log.
    two = os.path.join(here, "two runs.lcm")
    parts = []
    for c in ("smc", "pid"):
        part = os.path.join(here, f"{c}.lcm")
        r = run([hil, "offline", "--scenario", steady, "--controller", c, "--duration", "3", "--lcm-log", part, "--json"],
                here)
        parts.append((part, json.loads(r.stdout.strip().splitlines()[-1])))
    with open(two, "wb") as f:
        for part, _ in parts:
            with open(part, "rb") as p:
                f.write(p.read())
    r = run([hil, "report", two, "--json", "--no-plots"], here)
    check("hil report on a log of two runs: exit 2, listing them", r.returncode == 2 and "holds 2 runs" in r.stderr
          and "--run 2: steady/pid" in r.stderr, f"{r.returncode}: {r.stderr.strip()[-400:]}")
    r = run([hil, "report", two, "--run", "2", "--json", "--no-plots"], here)
    got = json.loads(r.stdout.strip().splitlines()[-1]) if r.stdout.strip() else {}
    check("... --run 2 reports the PID run alone, its MAD that of the PID's own log",
          got.get("controller") == "pid" and abs(got.get("mad", 1) - parts[1][1]["mad"]) < 1e-12,
          f"{r.returncode} {got} {parts[1][1].get('mad')} {r.stderr.strip()[-300:]}")

    # 4. One name per controller; --duration on hil offline.
    r = run([hil, "offline", "--scenario", steady, "--controller", "fuzzy_pid", "--duration", "1", "--json"], here)
    got = json.loads(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 else {}
    check("hil offline --controller fuzzy_pid --duration 1 runs the fuzzy PID for 1 s",
          got.get("controller") == "fuzzy-pid" and "1.0 s simulated" in r.stderr, f"{r.returncode}: {r.stderr[-300:]}")

    # 5. Errors name what the user wrote.
    r = run([hil, "sweep", "--controller", "smc", "--scenario", steady, "--seeds", "1", "--duration", "1",
             "--set", "smc.boundary_layer_psi=5", "--out", "sw"], here)
    check("--set smc.boundary_layer_psi=5: the error names --set, not ecu.toml",
          r.returncode == 2 and "--set smc.boundary_layer_psi = 5 is out of range" in r.stderr
          and "ecu.toml" not in r.stderr, r.stderr.strip()[-300:])
    study = os.path.join(here, "study.toml")
    with open(study, "w") as f:
        f.write(f'report = "sweep"\nseeds = 1\nduration_s = 1.0\n[scenarios]\nsteady = "{steady}"\n'
                '[controllers.smc]\ncontroller = "smc"\n[grid]\n"smc.boundary_psi" = [0.1, 0.2]\n')
    r = run([hil, "sweep", "--batch", "study.toml", "--out", "sw2"], here)
    check("a mistyped grid key: the error names the batch file's [grid], not ecu.toml",
          r.returncode == 2 and "study.toml: [grid] smc.boundary_psi" in r.stderr and "ecu.toml" not in r.stderr,
          f"{r.returncode}: {r.stderr.strip()[-300:]}")

    # 6. A copy of the build's programs, elsewhere, runs its own daemons.
    copy = os.path.join(work, "a copy of the build")
    for rel in ("tools/hil/hil", "plant/plantd", "ecu/ecud", "tools/hil-gatewayd"):
        os.makedirs(os.path.dirname(os.path.join(copy, rel)), exist_ok=True)
        shutil.copy2(os.path.join(build, rel), os.path.join(copy, rel))
    hil2 = os.path.join(copy, "tools", "hil", "hil")
    r = run([hil2, "run", "--can", "udp", "--lockstep", "--scenario", steady, "--duration", "2", "--seed", "4",
             "--profile", "ideal", "--out", "run", "--json"], here)
    got = json.loads(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 and r.stdout.strip() else {}
    check("the copy's hil run --lockstep starts the copy's plantd and ecud",
          r.returncode == 0 and f"plantd {copy}/plant/plantd, ecud {copy}/ecu/ecud" in r.stderr,
          f"{r.returncode}: {r.stderr.strip()[-500:]}")
    check("hil run --json has the profile and the seed", got.get("profile") == "ideal" and got.get("seed") == 4, f"{got}")
    with open(os.path.join(here, "run", "metrics.json")) as f:
        m = json.load(f)
    check("... and so has the run folder's metrics.json", m.get("profile") == "ideal" and m.get("seed") == 4, f"{m}")
    bus_case = os.path.join(src, "test", "hil", "faults", "corrupt_crc_hitch.toml")
    r = run([hil2, "test", bus_case, "--mode", "lockstep", "--can", "udp", "--ecu-can", ECU_BUS, "--out", "tr"], here)
    logs = [os.path.join(dp, f) for dp, _, fs in os.walk(os.path.join(here, "tr")) for f in fs if f == "hil-run.log"]
    text = open(logs[0]).read() if logs else ""
    check("the copy's hil test runs the copy's three daemons", r.returncode == 0 and
          f"plantd {copy}/plant/plantd, ecud {copy}/ecu/ecud, hil-gatewayd {copy}/tools/hil-gatewayd" in text,
          f"{r.returncode}: {r.stdout[-300:]} {text[:300]}")
    os.remove(os.path.join(copy, "ecu", "ecud"))
    r = run([hil2, "run", "--can", "udp", "--scenario", steady, "--duration", "1", "--out", "run2"], here)
    check("a copy without ecud: exit 2 naming --ecud and the path", r.returncode == 2 and "--ecud" in r.stderr
          and os.path.join(copy, "ecu", "ecud") in r.stderr, f"{r.returncode}: {r.stderr.strip()[-300:]}")
    return report()


if __name__ == "__main__":
    sys.exit(main())
