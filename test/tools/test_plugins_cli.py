#!/usr/bin/env python3
"""Controller libraries on the command line, as a user meets them (docs/controllers.md):

- a bad library (a missing symbol, another ABI version, a parameter table that does not validate,
  create() failing) exits 2 naming the file and the reason, from hil offline, hil run (before any
  daemon starts or a run folder is made), hil test and hil sweep --batch;
- a plugin in a folder whose name has a space and a quote runs, its ecu.toml section sets its
  parameters, and one that misbehaves (NaN valve voltage) ends its run in the ECU's safe state:
  hil offline exits 3 saying why;
- a plugin that segfaults in step() during a batch fails that run only, named with its cause; the
  other runs are committed; the merge refuses and names the failed runs;
- a rebuilt plugin (other bytes at the same path) makes that row's results stale.

usage: test_plugins_cli.py HIL_BINARY SOURCE_DIR PLUGIN_DIR WORK_DIR
"""
import os
import shutil
import subprocess
import sys

from checklist import check, report


def run(argv, **kw):
    return subprocess.run(argv, capture_output=True, text=True, timeout=kw.pop("timeout", 600), **kw)


def write(path, text):
    with open(path, "w") as f:
        f.write(text)
    return path


def main():
    hil, src, plugins, work = (os.path.abspath(a) for a in sys.argv[1:5])
    shutil.rmtree(work, ignore_errors=True)
    awkward = os.path.join(work, "my plugins 'v1'")
    os.makedirs(awkward)
    lib = os.path.join(awkward, "faulty.so")
    shutil.copy(os.path.join(plugins, "faulty_none.so"), lib)
    steady = os.path.join(src, "config", "scenarios", "steady.toml")
    with open(os.path.join(src, "config", "ecu.toml")) as f:
        ecu = f.read().replace('tractor = "plant.toml"', 'tractor = "' + os.path.join(src, "config", "plant.toml") + '"')

    # Bad libraries: exit 2, the file and the reason named, before anything runs.
    bad = {
        "no_get": "no symbol hil_controller_get",
        "abi_version": "built for controller ABI version 999",
        "min_max": "min 10 > max 1",
        "default": "outside its range",
        "duplicate": "a duplicate name",
    }
    for name, why in bad.items():
        path = os.path.join(plugins, f"faulty_{name}.so")
        p = run([hil, "offline", "--scenario", steady, "--controller", "plugin:" + path])
        check(f"hil offline with a library whose {name.replace('_', ' ')} is wrong exits 2 naming it",
              p.returncode == 2 and path in p.stderr and why in p.stderr, f"{p.returncode}: {p.stderr.strip()[-300:]}")
    out = os.path.join(work, "run-never")
    p = run([hil, "run", "--can", "udp", "--scenario", steady, "--controller",
             "plugin:" + os.path.join(plugins, "faulty_abi_version.so"), "--out", out])
    check("hil run with a library of another ABI version exits 2 before a daemon starts or a folder is made",
          p.returncode == 2 and "ABI version 999" in p.stderr and not os.path.exists(out),
          f"{p.returncode}: {p.stderr.strip()[-300:]}")
    p = run([hil, "run", "--can", "udp", "--scenario", steady, "--controller",
             "plugin:" + os.path.join(plugins, "faulty_create.so") + "#well", "--out", out])
    check("hil run with a controller whose create() fails exits 2 with its message",
          p.returncode == 2 and "refuses to be created" in p.stderr and not os.path.exists(out),
          f"{p.returncode}: {p.stderr.strip()[-300:]}")
    case = os.path.join(src, "test", "hil", "faults", "sensor_frames_stop.toml")
    p = run([hil, "test", case, "--mode", "offline", "--out", os.path.join(work, "t"),
             "--controller", "plugin:" + os.path.join(plugins, "faulty_no_get.so")])
    check("hil test --controller with a bad library exits 2 naming it",
          p.returncode == 2 and "faulty_no_get.so" in p.stderr, f"{p.returncode}: {p.stderr.strip()[-300:]}")
    p = run([hil, "offline", "--scenario", steady, "--controller", "plugin:" + lib + "#nope"])
    check("a controller name the library does not hold exits 2 listing what it holds",
          p.returncode == 2 and "no controller named nope" in p.stderr and "segfault" in p.stderr, p.stderr[-300:])

    # A plugin from an awkward folder, its parameters from its ecu.toml section.
    ecu_nan = write(os.path.join(awkward, "ecu nan.toml"), ecu + "\n[nan]\nfault_time_s = 1.5\ngain_V = 12\n")
    p = run([hil, "offline", "--scenario", steady, "--controller", "plugin:" + lib + "#nan", "--ecu-config", ecu_nan])
    check("a plugin whose output turns NaN: hil offline exits 3, the ECU's guard named with the cause",
          p.returncode == 3 and "controller guard tripped 1 time(s)" in p.stderr and "non-finite" in p.stderr
          and "plugin nan from " + lib in p.stderr, f"{p.returncode}: {p.stderr.strip()[-400:]}")
    ecu_typo = write(os.path.join(awkward, "ecu typo.toml"), ecu + "\n[nann]\nfault_time_s = 1.5\n")
    p = run([hil, "offline", "--scenario", steady, "--controller", "plugin:" + lib + "#nan", "--ecu-config", ecu_typo])
    check("an ecu.toml section that no controller of the ECU reads exits 2 naming it",
          p.returncode == 2 and "[nann] is no section" in p.stderr, f"{p.returncode}: {p.stderr.strip()[-300:]}")
    ecu_range = write(os.path.join(awkward, "ecu range.toml"), ecu + "\n[nan]\ngain_V = 1000\n")
    p = run([hil, "offline", "--scenario", steady, "--controller", "plugin:" + lib + "#nan", "--ecu-config", ecu_range])
    check("a plugin parameter outside its table's range exits 2 naming file, section and key",
          p.returncode == 2 and "[nan] gain_V = 1000 is out of range [0, 100]" in p.stderr, p.stderr[-300:])

    # A segfault in step() during a batch: that run only.
    ecu_segv = write(os.path.join(awkward, "ecu segv.toml"), ecu + "\n[segfault]\nfault_time_s = 1.0\n")
    batch = write(os.path.join(awkward, "batch.toml"), f"""report = "sweep"
seeds = 2
duration_s = 3
[scenarios]
steady = {steady!r}
[controllers.smc]
controller = "smc"
[controllers.crash]
controller = "plugin:faulty.so#segfault"
ecu_config = "ecu segv.toml"
""".replace("'", '"'))
    folder = os.path.join(work, "batch")
    p = run([hil, "sweep", "--batch", batch, "--out", folder, "-j", "2", "--progress", "lines"])
    runs = os.path.join(folder, "runs")
    done = sorted(d for d in os.listdir(runs) if os.path.exists(os.path.join(runs, d, "result.json"))) \
        if os.path.isdir(runs) else []
    check("a batch with a plugin that segfaults exits 1 naming the runs and the signal",
          p.returncode == 1 and "steady.crash.s1" in p.stderr and "signal 11" in p.stderr,
          f"{p.returncode}: {p.stderr.strip()[-500:]}")
    check("the other runs are committed, the crashing ones are not",
          done == ["steady.smc.s1", "steady.smc.s2"], f"{done}")
    m = run([hil, "merge", folder])
    check("the merge refuses while runs failed, naming them", m.returncode == 1 and "steady.crash.s1" in m.stderr,
          f"{m.returncode}: {m.stderr.strip()[-300:]}")

    # A rebuilt plugin makes its row's results stale.
    shutil.copy(os.path.join(plugins, "faulty_none.so"), os.path.join(awkward, "well.so"))
    batch2 = write(os.path.join(awkward, "batch well.toml"), f"""report = "sweep"
seeds = 1
duration_s = 2
[scenarios]
steady = "{steady}"
[controllers.smc]
controller = "smc"
[controllers.well]
controller = "plugin:well.so#well"
""")
    folder2 = os.path.join(work, "batch well")
    p = run([hil, "sweep", "--batch", batch2, "--out", folder2, "-j", "2", "--progress", "lines"])
    check("a batch with a plugin row runs and merges", p.returncode == 0 and "well" in p.stdout,
          f"{p.returncode}: {p.stderr.strip()[-300:]}")
    with open(os.path.join(awkward, "well.so"), "ab") as f:
        f.write(b"\0rebuilt")  # other bytes, the same loadable library
    s = run([hil, "batch", "status", folder2, "--list"])
    check("after the library changed its row's run is stale, the built-in's is not",
          "steady.well.s1" in s.stdout and "stale" in s.stdout and s.stdout.count("stale (") == 1,
          s.stdout[-500:] + s.stderr[-300:])
    return report()


if __name__ == "__main__":
    sys.exit(main())
