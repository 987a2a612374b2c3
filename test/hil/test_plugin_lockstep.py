#!/usr/bin/env python3
"""The built-in SMC and the same SMC loaded from a library (ecu/plugin/builtins_plugin.cpp, through
the controller ABI and dlopen) in a HIL run on the UDP bus in lockstep: plantd and ecud as separate
processes. Both runs' plant series (plantd's plant.csv) are the same bytes, and equal hil offline's
CSV of the same run (lockstep = offline). Run inside a private network namespace
(test/netns_run.sh), as the other hil-udp tests.

usage: test_plugin_lockstep.py HIL_BINARY SOURCE_DIR BUILTINS_PLUGIN WORK_DIR
"""
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
from checklist import check, report  # noqa: E402


def main():
    hil, src, plugin, work = (os.path.abspath(a) for a in sys.argv[1:5])
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    scenario = os.path.join(src, "config", "scenarios", "paper_a_soil_pulse_30s.toml")
    common = ["--scenario", scenario, "--seed", "4"]
    csv = {}
    for label, spec in (("builtin", "smc"), ("plugin", "plugin:" + plugin + "#smc")):
        out = os.path.join(work, label)
        p = subprocess.run([hil, "run", "--can", "udp", "--lockstep", "--controller", spec, "--out", out,
                            "--no-record"] + common, capture_output=True, text=True, timeout=600)
        check(f"hil run --lockstep on the UDP bus with the {label} smc exits 0", p.returncode == 0,
              p.stderr.strip()[-500:])
        path = os.path.join(out, "plant.csv")
        csv[label] = open(path, "rb").read() if os.path.exists(path) else b""
    off = os.path.join(work, "offline.csv")
    p = subprocess.run([hil, "offline", "--controller", "plugin:" + plugin + "#smc", "--csv", off] + common,
                       capture_output=True, text=True, timeout=600)
    check("hil offline with the plugin smc exits 0", p.returncode == 0, p.stderr.strip()[-300:])
    offline = open(off, "rb").read() if os.path.exists(off) else b""
    rows = csv["builtin"].count(b"\n")
    check("the lockstep runs recorded the plant series (30 s: 3000 rows)", rows >= 3000, f"{rows} lines")
    check("the plugin's lockstep series is the built-in's, byte for byte", csv["builtin"] == csv["plugin"] and rows > 0)
    check("and hil offline's, byte for byte (lockstep = offline)", offline == csv["plugin"] and rows > 0,
          f"{len(offline)} vs {len(csv['plugin'])} bytes")
    return report()


if __name__ == "__main__":
    sys.exit(main())
