#!/usr/bin/env python3
"""Live faults of every layer into a real-time `hil run --can udp` without a fault gateway (no
--ecu-can), from `hil fault RUN_FOLDER ...`, inside a private network namespace
(test/netns_run.sh: the multicast cannot leave it):

- I/O faults into the running plantd: a radar dropout (the ECU goes Safe and flags SensorInvalid
  within 50 ms of the fault's start) and a stuck radar (the ground speed the ECU receives is flat
  over the fault's interval, noisy before it);
- a process fault into hil run's loop: ecud killed (the plant forces the valve neutral within
  150 ms, and holds it to the end);
- refused with its reason, exit 2:an unknown sensor, a bus fault(no gateway), a second kill of the dead ecud;
- every accepted fault is a FAULT run event of the recording(telemetry.lcm), at the bench time its answer named;
the run ends well (exit 0) and its record is complete.

usage: test_live_faults.py HIL_BINARY OUT_DIR      (exit 77 outside a private network namespace)
"""
import csv
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
from checklist import check, report  # noqa: E402

SRC = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
ANSWER = re.compile(r"^ok: (.+) from (-?[0-9.]+) s to (the end|(-?[0-9.]+) s) \(bench time\)$")


def lcm_events(path):
    """(channel, timestamp_us, payload) of each event of an LCM log (its format: big-endian)."""
    out = []
    with open(path, "rb") as f:
        data = f.read()
    pos = 0
    while pos + 28 <= len(data):
        sync, _num, ts, clen, dlen = struct.unpack_from(">IqqII", data, pos)
        if sync != 0xEDA1DA01:
            raise ValueError(f"{path}: bad sync word at {pos}")
        pos += 28
        channel = data[pos:pos + clen].decode()
        pos += clen
        out.append((channel, ts, data[pos:pos + dlen]))
        pos += dlen
    return out


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def fault(hil, run, *keys):
    p = subprocess.run([hil, "fault", run, *keys], capture_output=True, text=True, timeout=30)
    return p.returncode, (p.stdout + p.stderr).strip()


def interval(text):
    m = ANSWER.match(text)
    if not m:
        return None
    return float(m.group(2)), (float(m.group(4)) if m.group(4) else None)


def main():
    if os.environ.get("HIL_IN_NETNS") != "1":
        print("SKIPPED: the UDP bus runs only inside a private network namespace (test/netns_run.sh)")
        return 77
    hil, out = sys.argv[1], sys.argv[2]
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    run = os.path.join(out, "run")
    p = subprocess.Popen([hil, "run", "--can", "udp", "--scenario", os.path.join(SRC, "config", "scenarios", "steady.toml"),
                          "--duration", "11", "--out", run, "--json"],
                         stdout=subprocess.PIPE, stderr=open(os.path.join(out, "hil-run.log"), "w"), text=True)
    for _ in range(600):
        if os.path.exists(os.path.join(run, "fault.control")):
            break
        time.sleep(0.05)
    time.sleep(3.0)  # the loop running, the ECU in Run
    bad_sensor = fault(hil, run, "kind=stuck", "sensor=radar")
    bus = fault(hil, run, "kind=stop", "frame=SpeedSensors", "duration_s=0.5")
    dropout = fault(hil, run, "kind=dropout", "sensor=ground_speed", "duration_s=0.5")
    time.sleep(1.5)
    stuck = fault(hil, run, "kind=stuck", "sensor=ground_speed", "duration_s=1.5")
    time.sleep(2.5)
    kill = fault(hil, run, "kind=kill", "process=ecud")
    time.sleep(0.5)
    kill_again = fault(hil, run, "kind=kill", "process=ecud")
    stdout, _ = p.communicate(timeout=120)
    after = fault(hil, run, "kind=kill", "process=ecud")

    check("an unknown sensor is refused with its reason (exit 2)",
          bad_sensor[0] == 2 and "sensor" in bad_sensor[1] and "radar" in bad_sensor[1], bad_sensor)
    check("a bus fault is refused: this run has no fault gateway (exit 2)",
          bus[0] == 2 and "gateway" in bus[1] and "--ecu-can" in bus[1], bus)
    check("a radar dropout is taken by plantd, with its bench interval (exit 0)",
          dropout[0] == 0 and interval(dropout[1]) is not None and "live io" in dropout[1], dropout)
    check("a stuck radar is taken by plantd, with its bench interval (exit 0)",
          stuck[0] == 0 and interval(stuck[1]) is not None, stuck)
    check("a kill of ecud is taken by hil run, to the end (exit 0)",
          kill[0] == 0 and interval(kill[1]) is not None and interval(kill[1])[1] is None
          and "live process" in kill[1], kill)
    check("a second kill of the dead ecud is refused: not running (exit 2)",
          kill_again[0] == 2 and "ecud is not running" in kill_again[1], kill_again)
    check("after the run there is no run to take one (exit 3)", after[0] == 3, after)
    check("the run ends well (exit 0)", p.returncode == 0, f"exit {p.returncode}; see {out}/hil-run.log")
    rec = json.load(open(os.path.join(run, "recording.json")))
    check("its record is complete (the live kill meant, not a loss)", rec["complete"] is True, rec["problems"])
    if None in (interval(dropout[1]), interval(stuck[1]), interval(kill[1])):
        return report()
    d0, d1 = interval(dropout[1])
    s0, s1 = interval(stuck[1])
    k0, _ = interval(kill[1])

#The recording : FAULT run events(kind 7) at their bench time; the ECU's records onto the
#plant 's clock through the log' s timestamps(the plant 's origin from a plant event' s t_s).
    events = lcm_events(os.path.join(run, "telemetry.lcm"))
    faults = []
    for channel, ts, data in events:
        if channel != "HIL_EVENTS":
            continue
        utime, t_s, kind, value, n = struct.unpack_from(">qdbdi", data, 8)
        text = data[8 + 29:8 + 29 + n - 1].decode()
        if kind == 7:
            faults.append((t_s, value, text, ts))
    check("three FAULT events in the recording", len(faults) == 3, faults)
    by = {f[2].split(": ")[1]: f for f in faults if ": " in f[2]}
    ok = ("dropout ground_speed" in by and "stuck ground_speed" in by and "kill ecud" in by)
    check("... the dropout and the stuck at the start their answers named (1 ms), the kill within 50 ms",
          ok and abs(by["dropout ground_speed"][0] - d0) < 1e-3 and abs(by["stuck ground_speed"][0] - s0) < 1e-3
          and 0.0 <= by["kill ecud"][0] - k0 < 0.05,
          f"events {[(round(f[0], 3), f[2]) for f in faults]}; answers {d0}, {s0}, {k0}")
    if not ok:
        return report()
    plant_origin_us = by["dropout ground_speed"][3] - by["dropout ground_speed"][0] * 1e6
    ecu_ts = [ts for channel, ts, _ in events if channel == "HIL_ECU"]
    # Exit 4 too: a real-time plant that woke late on a loaded host skips a period (a sample
    # missing from its own record, reported); the reactions are judged all the same.
    r = subprocess.run([hil, "report", run, "--no-plots", "--json", "--out", os.path.join(out, "report")],
                       capture_output=True, text=True, timeout=120)
    check("hil report of the run folder (exit 0, or 4 for periods a late plant skipped)", r.returncode in (0, 4)
          and (r.returncode == 0 or "plant samples missing" in r.stderr), r.stderr[-400:])
    ecu = rows(os.path.join(out, "report", "ecu_state.csv"))
    plant = rows(os.path.join(out, "report", "run_smc.csv"))
    check("one timestamp per ECU record", len(ecu) == len(ecu_ts), f"{len(ecu)} rows, {len(ecu_ts)} events")
    ecu_t = [(ts - plant_origin_us) * 1e-6 for ts in ecu_ts]

    safe = [t for t, r in zip(ecu_t, ecu) if t >= d0 and int(r["state"]) == 2 and int(r["fault_flags"]) & 16]
    before = [r for t, r in zip(ecu_t, ecu) if d0 - 1.0 <= t < d0]
    check("before the dropout the ECU runs (Run, no flags)",
          before and all(int(r["state"]) == 1 and int(r["fault_flags"]) == 0 for r in before),
          [(r["state"], r["fault_flags"]) for r in before[-3:]])
    check("the ECU goes Safe with SensorInvalid within 50 ms of the dropout's start",
          safe and safe[0] - d0 < 0.05, f"first at {safe[0] - d0 if safe else None} s after {d0}")
    speeds = [float(r["ground_speed_mps"]) for t, r in zip(ecu_t, ecu) if s0 + 0.05 <= t < s1 - 0.05]
    prior = [float(r["ground_speed_mps"]) for t, r in zip(ecu_t, ecu) if s0 - 1.0 <= t < s0 - 0.05]
    check("over the stuck radar's interval the ECU receives one ground speed; noisy before it",
          len(speeds) > 100 and max(speeds) - min(speeds) < 1e-6 and max(prior) - min(prior) > 1e-4,
          f"{len(speeds)} records, spread {max(speeds) - min(speeds) if speeds else None}, "
          f"before {max(prior) - min(prior) if prior else None}")
    kill_t = by["kill ecud"][0]
    neutral = [float(r["t_s"]) for r in plant if float(r["t_s"]) >= kill_t and float(r["valve_forced_neutral"]) == 1]
    tail = [r for r in plant if float(r["t_s"]) >= kill_t + 0.15]
    check("the plant forces the valve neutral within 150 ms of the kill",
          neutral and neutral[0] - kill_t < 0.15, f"first at {neutral[0] - kill_t if neutral else None} s")
    check("... and holds it to the end", tail and all(float(r["valve_forced_neutral"]) == 1 for r in tail),
          f"{sum(float(r['valve_forced_neutral']) != 1 for r in tail)} of {len(tail)} periods not neutral")
    print(f"measured: dropout from {d0:.3f} s, ECU Safe+SensorInvalid after "
          f"{(safe[0] - d0) * 1e3 if safe else float('nan'):.1f} ms; stuck {s0:.3f}-{s1:.3f} s, ECU speed spread "
          f"{(max(speeds) - min(speeds)) if speeds else float('nan'):.3g} (before {max(prior) - min(prior):.3g}); "
          f"kill answered {k0:.3f} s, acted {kill_t:.3f} s, valve neutral after "
          f"{(neutral[0] - kill_t) * 1e3 if neutral else float('nan'):.1f} ms")
    rep = json.loads(subprocess.run([hil, "report", run, "--no-plots", "--json", "--out", os.path.join(out, "report")],
                                    capture_output=True, text=True, timeout=120).stdout)
    check("hil report --json lists the live faults", len(rep.get("live_faults", [])) == 3,
          rep.get("live_faults"))
    return report()


if __name__ == "__main__":
    sys.exit(main())
