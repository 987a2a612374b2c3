#!/usr/bin/env python3
"""HIL tests: plantd and ecud as separate processes on a real bus. Two buses, the same checks:
  - SocketCAN vcan0 (ctest label `hil`; inside the CAN guest where the host has no vcan0);
  - the UDP multicast bus (HIL_CAN_IFACE=udp; ctest label `hil-udp`), on this host's own kernel,
    inside a private network namespace (test/netns_run.sh): real-time figures at the 1 ms tick;
    there a python-can udp_multicast peer stands in for cansend/candump in test 4.

  1. lockstep runs give exactly the offline results (series bit for bit, metrics equal) on the
     bench profile (sensor models, latency, seed 1) and on the ideal one, for both paper experiments (30 s, the paper's HIL duration) and both controllers; the run
     folder holds the LCM log (assembled from the daemons' own records; lcm-logger's live capture
     beside it), the CAN log (candump -l), the configs and the metrics, and `hil report` on it gives
     the same metrics, complete;
  2. the frames `hil run` recorded with `candump -l` decode with the DBC (cantools, an independent DBC tool)
     to the values the plant published (on the ideal profile, whose sensors report true values);
  3. real-time runs stay within the overrun policy and rank SMC ahead of the fuzzy PID, as offline;
     the timing summary is printed (inside the emulated guest it is an emulated figure);
  4. a HostCommand sent with `cansend` changes the target and controller of a running ecud;
  5. ecud killed mid-run: plantd survives, holds the valve neutral and records the whole run;
  6. a run folder whose name holds a space and quotes works (the first lockstep run uses one),
     and a recorder that dies during the run is reported and makes `hil run` exit 5.

Exits 77 (ctest SKIP) with "SKIPPED: ..." when vcan0 does not exist (UDP: outside a private
network namespace, where the multicast would leave the machine).
usage: run_hil_tests.py BUILD_DIR SOURCE_DIR [VENV_PYTHON]
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import tomllib

BUILD, SRC = sys.argv[1], sys.argv[2]
VENV_PY = sys.argv[3] if len(sys.argv) > 3 else os.path.join(BUILD, "venv", "bin", "python")
HIL = os.path.join(BUILD, "tools", "hil", "hil")
ECUD = os.path.join(BUILD, "ecu", "ecud")
OUT = os.path.join(BUILD, "hil-tests-udp" if os.environ.get("HIL_CAN_IFACE", "").startswith("udp") else "hil-tests")
SCEN = os.path.join(SRC, "config", "scenarios")
DBC = os.path.join(SRC, "config", "can", "hil.dbc")
IFACE = os.environ.get("HIL_CAN_IFACE", "vcan0")
IS_UDP = IFACE.startswith("udp")
# python-can for the UDP peer: Debian's python3-can (with python3-msgpack).
PYCAN_PY = os.environ.get("HIL_PYTHON_CAN", "/usr/bin/python3")
# Real time inside the TCG guest: the guest runs code 15-20x slower and its timer wake-ups are late
# by 0.2-1.4 ms (more with both daemons, lcm-logger and candump busy on two emulated CPUs), so a
# 1 ms tick cannot be kept; at 2 ms a run came within 10 % of a quarter of its ticks overrun.
# Inside the guest the real-time runs use a 5 ms plant tick (the control period stays 10 ms) and
# tolerate overruns up to a quarter of the ticks; a run that falls further behind fails. On a host
# with vcan0 (HIL_RT_TICK_S unset) the configured 1 ms tick is used.
RT_POLICY_FRACTION = 0.25
RT_TICK_S = float(os.environ.get("HIL_RT_TICK_S", "0"))  # scripts/test.sh sets 0.005 in the guest

results = []


def check(name, ok, detail=""):
    results.append((name, ok, detail))
    print(f"{'ok  ' if ok else 'FAIL'} {name}{': ' + detail if detail else ''}", flush=True)
    return ok


def run(args, **kw):
    p = subprocess.run(args, capture_output=True, text=True, **kw)
    return p


def read_csv(path):
    with open(path) as f:
        return f.read().splitlines()


def start_ecud(out, args, stderr):
    """Starts ecud on the bus with `args` and waits (up to 30 s) until it has opened the bus."""
    ready = os.path.join(out, "ecud.ready")
    if os.path.exists(ready):
        os.remove(ready)
    ecud = subprocess.Popen([ECUD, "--can", IFACE, "--ready-file", ready] + args, stderr=stderr,
                            text=stderr is subprocess.PIPE)
    for _ in range(3000):
        if os.path.exists(ready) or ecud.poll() is not None:
            break
        time.sleep(0.01)
    return ecud


def hil_run(scenario, controller, out, lockstep, extra=()):
    args = [HIL, "run", "--can", IFACE, "--scenario", os.path.join(SCEN, scenario + ".toml"),
            "--controller", controller, "--out", out, "--json"] + (["--lockstep"] if lockstep else []) + list(extra)
    p = run(args, timeout=900)
    if p.returncode != 0:
        print(p.stdout, p.stderr)
    return p


def test_lockstep_equals_offline():
    # Both experiments and controllers on the bench profile (seed 1, the default), and one run on
    # the ideal profile, whose sensors report the true values: its CAN log is checked against the
    # plant's series.
    runs = [(sc, c, "bench") for sc in ("paper_a_soil_pulse_30s", "paper_b_target_pulse_30s") for c in ("smc", "fuzzy-pid")]
    runs.append(("paper_a_soil_pulse_30s", "smc", "ideal"))
    for scenario, controller, profile in runs:
        tag = f"{scenario}/{controller}/{profile}"
        out = os.path.join(OUT, f"lockstep-{scenario}-{controller}-{profile}")
        if scenario.startswith("paper_a") and controller == "smc" and profile == "bench":
            out = os.path.join(OUT, "lockstep it's a \"run\"")  # no shell may parse it
            tag += " (folder with a space and quotes)"
        shutil.rmtree(out, ignore_errors=True)  # a fresh run folder (no stale logs)
        check_log = profile == "ideal"
        t0 = time.time()
        p = hil_run(scenario, controller, out, lockstep=True, extra=["--profile", profile])
        wall = time.time() - t0
        if not check(f"lockstep run {tag}", p.returncode == 0, f"exit {p.returncode}, {wall:.1f} s wall"):
            continue
        hil_m = json.loads(p.stdout.strip().splitlines()[-1])
        off_csv = os.path.join(out, "offline.csv")
        q = run([HIL, "offline", "--scenario", os.path.join(SCEN, scenario + ".toml"), "--controller", controller,
                 "--profile", profile, "--json", "--csv", off_csv], timeout=300)
        off_m = json.loads(q.stdout.strip().splitlines()[-1])
        a, b = read_csv(os.path.join(out, "plant.csv")), read_csv(off_csv)
        diff = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
        check(f"lockstep series == offline series {tag}", len(a) == len(b) and not diff,
              f"{len(a)} vs {len(b)} rows, {len(diff)} differ" + (f", first at row {diff[0]}: {a[diff[0]]} | {b[diff[0]]}" if diff else ""))
        keys = ["mad", "variance", "max_dev", "response_time_s", "overshoot", "depth_cm_min", "depth_cm_max",
                "stroke_cm_min", "stroke_cm_max", "draft_N_min", "draft_N_max"]
        check(f"lockstep metrics == offline metrics {tag}", all(hil_m[k] == off_m[k] for k in keys),
              f"mad {hil_m['mad']:.6f} / {off_m['mad']:.6f}")
        # The run folder: what `hil run` recorded, enough to re-analyse and re-run the run.
        have = set(os.listdir(out))
        logs = sorted(f for f in have if f.startswith("candump-"))
        needed = {"telemetry.lcm", "plant.csv", "metrics.json", "scenario.toml", "plant.toml", "ecu.toml",
                  "plantd.log", "ecud.log"}
        check(f"run folder complete {tag}", needed <= have and bool(logs), f"missing {sorted(needed - have)}"
              + ("" if logs else ", no candump log"))
        # The run's telemetry.lcm is assembled from the daemons' own records: `hil report` of the
        # folder is complete (exit 0) and equals offline, whatever the live capture lost (on the
        # host's UDP bus a lockstep run goes 20x real time and lcm-logger, sharing two cores with
        # both daemons and the CAN log, lost 0.1-66 % of the samples; stated, not judged).
        r = run([HIL, "report", out, "--json", "--no-plots"], timeout=300)
        rep = json.loads(r.stdout.strip().splitlines()[-1]) if r.stdout.strip() else {}
        live = [l for l in r.stderr.splitlines() if "the live capture" in l]
        with open(os.path.join(out, "recording.json")) as f:
            recording = json.load(f)
        counts = {src["who"]: (src["plant_records"], src["ecu_records"]) for src in recording["sources"]}
        ok = (r.returncode == 0 and all(rep.get(k) == off_m[k] for k in keys) and recording["complete"]
              and counts.get("plantd", (0, 0))[0] == 3000 and counts.get("ecud", (0, 0))[1] == 3000 and bool(live))
        detail = f"exit {r.returncode}; records {counts}; {live[0] if live else 'no live-capture statement'}"
        check(f"hil report of the run folder agrees with offline {tag}", ok, detail)
        if check_log and logs:
            with open(os.path.join(SRC, "config", "plant.toml"), "rb") as f:
                radius = tomllib.load(f)["engine"]["rolling_radius_m"]
            check_candump(os.path.join(out, logs[0]), os.path.join(out, "plant.csv"), radius)


def check_candump(log, plant_csv, wheel_radius_m):
    """Decodes the candump log with cantools and compares with the series plantd recorded (an
    ideal-profile run: the sensor frames carry the plant's true values, quantised by the DBC)."""
    if not os.path.exists(VENV_PY):
        check("candump log decodes with the DBC", False, f"no {VENV_PY} with cantools (scripts/setup.sh makes it)")
        return
    code = r'''
import sys, csv, cantools
db = cantools.database.load_file(sys.argv[1])
rows = list(csv.DictReader(open(sys.argv[3])))
radius = float(sys.argv[4])
want = {"SpeedSensors": [("GroundSpeed", lambda r: float(r["ground_speed_mps"]), 1e-4),
                         ("WheelSpeed", lambda r: float(r["theoretical_speed_mps"]) / radius, 1e-4)],
        "HitchSensors": [("HitchPosition", lambda r: float(r["stroke_m"]), 1e-5),
                         ("CylinderPressure", lambda r: float(r["pressure_Pa"]), 1e3),
                         ("DraftForce", lambda r: float(r["draft_N"]), 2.0)],
        "EngineStatus": [("EngineSpeed", lambda r: float(r["engine_speed_rad_s"]) * 30 / 3.141592653589793, 0.125)]}
# Frames are matched to samples by their alive counter (+1 per period, mod 16), so a frame that
# candump missed does not shift the rest.
index = {k: -1 for k in want}
last = {k: None for k in want}
seen = {k: 0 for k in want}
worst = 0.0
bad = 0
for line in open(sys.argv[2]):
    parts = line.split()
    if len(parts) < 3 or "#" not in parts[2]:
        continue
    ident, data = parts[2].split("#")
    try:
        msg = db.get_message_by_frame_id(int(ident, 16))
    except KeyError:
        continue
    if msg.name not in want:
        continue
    d = msg.decode(bytes.fromhex(data))
    c = d["AliveCounter"]
    index[msg.name] = c if last[msg.name] is None else index[msg.name] + ((c - last[msg.name]) % 16 or 16)
    last[msg.name] = c
    k = index[msg.name]
    seen[msg.name] += 1
    if k >= len(rows):
        bad += 1
        continue
    for sig, value, res in want[msg.name]:
        v = value(rows[k])
        err = abs(d[sig] - v)
        worst = max(worst, err / res)
        if err > 0.5 * res + 1e-9 * abs(v) + 1e-12:
            bad += 1
print(f"{seen} frames decoded against {len(rows)} samples; worst error {worst:.3f} resolution steps; {bad} mismatches")
sys.exit(0 if bad == 0 and all(v >= 0.95 * len(rows) for v in seen.values()) else 1)
'''
    p = run([VENV_PY, "-c", code, DBC, log, plant_csv, repr(wheel_radius_m)], timeout=600)
    check("candump log decodes with the DBC (cantools) to the plant's values", p.returncode == 0,
          (p.stdout + p.stderr).strip().splitlines()[-1] if (p.stdout + p.stderr).strip() else "")


def realtime_config():
    """hil run's options for a real-time run here: the configured 1 ms tick, or in the emulated
    guest a plant.toml with HIL_RT_TICK_S."""
    if RT_TICK_S <= 0:
        return []
    text = open(os.path.join(SRC, "config", "plant.toml")).read()
    assert "tick_s = 1e-3" in text
    cfg = os.path.join(OUT, f"plant_tick_{RT_TICK_S * 1e3:g}ms.toml")
    with open(cfg, "w") as f:
        f.write(text.replace("tick_s = 1e-3", f"tick_s = {RT_TICK_S!r}"))
    return ["--config", cfg]


def test_realtime_ranking():
    mads, ok_all = {}, True
    extra = realtime_config()
    tick = RT_TICK_S if RT_TICK_S > 0 else 0.001
    ticks = int(round(30 / tick))
    policy = f"tolerate:{int(RT_POLICY_FRACTION * ticks)}"
    print(f"     real time: plant tick {tick * 1e3:g} ms, overrun policy {policy}")
    for controller in ("smc", "fuzzy-pid"):
        out = os.path.join(OUT, f"realtime-a-{controller}")
        p = hil_run("paper_a_soil_pulse_30s", controller, out, lockstep=False,
                    extra=["--overrun-policy", policy, "--rt-priority", "50", "--mlockall"] + extra)
        ok_all &= check(f"real-time run {controller} within overrun policy {policy}", p.returncode == 0, f"exit {p.returncode}")
        if p.returncode != 0:
            continue
        mads[controller] = json.loads(p.stdout.strip().splitlines()[-1])["mad"]
        s = json.load(open(os.path.join(out, "plantd_summary.json")))
        t = s["timing"]
        where = "emulated: CAN guest" if os.environ.get("HIL_IN_CAN_GUEST") == "1" else "this host's kernel"
        print(f"     plantd timing ({where}, bus {IFACE}), {t['ticks']} ticks of {s['tick_ms']} ms: "
              f"execution mean {t['execution_us']['mean']:.0f} us p99 {t['execution_us']['p99']:.0f} us max {t['execution_us']['max']:.0f} us; "
              f"wake-up latency mean {t['latency_us']['mean']:.0f} us p99 {t['latency_us']['p99']:.0f} us max {t['latency_us']['max']:.0f} us; "
              f"overruns {t['overruns']}, skipped ticks {t['skipped_ticks']}; MAD {mads[controller]:.5f}")
        rt = s.get("round_trip_us")
        if rt:
            print(f"     round trip plant -> ECU -> plant: p50 {rt['p50']:.0f} us p99 {rt['p99']:.0f} us max {rt['max']:.0f} us")
    if len(mads) == 2:
        check("real time ranks SMC ahead of fuzzy PID (MAD)", mads["smc"] < mads["fuzzy-pid"],
              f"{mads['smc']:.5f} < {mads['fuzzy-pid']:.5f}")


def test_python_can_peer_changes_target():
    """UDP bus: a python-can udp_multicast peer sends a HostCommand to a running ecud and reads its
    EcuStatus (the DBC's layout decoded here by hand: an independent reading)."""
    out = os.path.join(OUT, "python-can")
    os.makedirs(out, exist_ok=True)
    summary = os.path.join(out, "ecud_summary.json")
    ecud = start_ecud(out, ["--controller", "smc", "--target", "0.2", "--summary-json", summary],
                      open(os.path.join(out, "ecud.log"), "w"))
    frame = run([HIL, "can-encode", "HostCommand", "TargetSlip=0.25", "ControllerSelect=1", "Enable=1", "--counter", "0"]).stdout.strip()
    code = r'''
import json, sys, time
import can
ident, data = sys.argv[1].split("#")
bus = can.Bus(interface="udp_multicast", channel="239.74.163.2", port=43113)
time.sleep(0.2)
bus.send(can.Message(arbitration_id=int(ident, 16), data=bytes.fromhex(data), is_extended_id=False))
sent = time.time()
last, n = None, 0
while time.time() - sent < 0.8:
    m = bus.recv(0.1)
    if m is not None and m.arbitration_id == 0x180 and not m.is_extended_id:
        n += 1
        if m.timestamp > sent + 0.05:
            last = m
bus.shutdown()
if last is None:
    print(json.dumps({"status_frames": n}))
    sys.exit(1)
d = last.data
print(json.dumps({"status_frames": n, "controller": d[0] & 0x0F, "state": d[0] >> 4,
                  "target": (d[2] | d[3] << 8) * 1e-4, "channel": last.channel}))
'''
    p = run([PYCAN_PY, "-c", code, frame], timeout=60)
    ecud.send_signal(signal.SIGTERM)
    ecud.wait(timeout=30)
    if not check("python-can udp_multicast peer reads EcuStatus", p.returncode == 0,
                 (p.stdout + p.stderr).strip().splitlines()[-1] if (p.stdout + p.stderr).strip() else f"exit {p.returncode}"):
        return
    got = json.loads(p.stdout.strip().splitlines()[-1])
    s = json.load(open(summary))
    check("... its HostCommand was accepted by ecud and changed the target", s["host_commands"] == 1
          and abs(s["target_slip"] - 0.25) < 1e-6, f"host commands {s['host_commands']}, target {s['target_slip']}")
    check("... and EcuStatus on the bus reports target 0.25 and the fuzzy PID", abs(got["target"] - 0.25) < 1e-6
          and got["controller"] == 1, json.dumps(got))


def test_cansend_changes_target():
    if IS_UDP:
        return test_python_can_peer_changes_target()
    out = os.path.join(OUT, "cansend")
    os.makedirs(out, exist_ok=True)
    summary = os.path.join(out, "ecud_summary.json")
    log = os.path.join(out, "candump.log")
    dump = subprocess.Popen(["candump", "-L", f"{IFACE},180:7FF"], stdout=open(log, "w"))
    ecud = start_ecud(out, ["--controller", "smc", "--target", "0.2", "--summary-json", summary],
                      open(os.path.join(out, "ecud.log"), "w"))
    time.sleep(0.3)
    frame = run([HIL, "can-encode", "HostCommand", "TargetSlip=0.25", "ControllerSelect=1", "Enable=1", "--counter", "0"]).stdout.strip()
    sent = run(["cansend", IFACE, frame])
    time.sleep(0.6)
    ecud.send_signal(signal.SIGTERM)
    ecud.wait(timeout=30)
    dump.send_signal(signal.SIGINT)
    dump.wait(timeout=10)
    s = json.load(open(summary))
    check("cansend HostCommand accepted by a running ecud", sent.returncode == 0 and s["host_commands"] == 1,
          f"frame {frame}, host commands {s['host_commands']}")
    check("... and it changed the target", abs(s["target_slip"] - 0.25) < 1e-6, f"target {s['target_slip']}")
    if os.path.exists(VENV_PY):
        code = r'''
import sys, cantools
db = cantools.database.load_file(sys.argv[1])
last = None
for line in open(sys.argv[2]):
    parts = line.split()
    if len(parts) >= 3 and parts[2].startswith("180#"):
        last = db.decode_message(0x180, bytes.fromhex(parts[2].split("#")[1]), decode_choices=False)
print(last)
sys.exit(0 if last and abs(last["ActiveTargetSlip"] - 0.25) < 1e-6 and last["ControllerId"] == 1 else 1)
'''
        p = run([VENV_PY, "-c", code, DBC, log], timeout=300)
        check("... EcuStatus on the bus reports target 0.25 and the fuzzy PID", p.returncode == 0, p.stdout.strip()[:160])


def test_dead_ecu():
    out = os.path.join(OUT, "dead-ecu")
    os.makedirs(out, exist_ok=True)
    ecud = start_ecud(out, [], open(os.path.join(out, "ecud.log"), "w"))
    plantd = subprocess.Popen([os.path.join(BUILD, "plant", "plantd"), "--can", IFACE, "--scenario",
                               os.path.join(SCEN, "paper_a_soil_pulse_30s.toml"), "--duration", "6",
                               "--csv", os.path.join(out, "plant.csv"), "--summary-json", os.path.join(out, "plantd.json")],
                              stderr=open(os.path.join(out, "plantd.log"), "w"))
    time.sleep(2.5)
    ecud.kill()  # SIGKILL: no goodbye
    ecud.wait()
    rc = plantd.wait(timeout=300)
    s = json.load(open(os.path.join(out, "plantd.json")))
    rows = len(read_csv(os.path.join(out, "plant.csv"))) - 1
    # Every period is recorded or counted as skipped (a period whose start a late wake-up skipped
    # has no sample: real time in the emulated guest skips some).
    skipped = s["skipped_periods"]
    check("plantd survives a killed ecud and records the whole run", rc == 0 and rows + skipped == 600
          and rows >= 540, f"exit {rc}, {rows} rows + {skipped} skipped periods")
    check("... with the valve held neutral after the command timeout", s["neutral_ticks"] > 1500,
          f"{s['neutral_ticks']} neutral ticks of 6000")


def test_live_fault():
    """hil fault during a run: the gateway takes a bus fault now, the ECU reacts to it; plantd
    takes an I/O fault; a bad fault is refused with its reason (exit 2); after the run there is
    no run to take one (exit 3)."""
    ecu_bus = "udp://239.74.163.3:43113" if IS_UDP else "vcan1"
    if not IS_UDP and not os.path.exists("/sys/class/net/vcan1"):
        print("SKIPPED live fault: no vcan1 (the gateway joins vcan0 and vcan1)")
        return
    out = os.path.join(OUT, "live fault")
    shutil.rmtree(out, ignore_errors=True)
    # Real time (a live fault is one a person types during the run), on the guest's coarser tick.
    run_p = subprocess.Popen([HIL, "run", "--can", IFACE, "--ecu-can", ecu_bus, "--scenario",
                              os.path.join(SCEN, "steady.toml"), "--duration", "8", "--out", out, "--json"]
                             + realtime_config(),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    control = os.path.join(out, "fault.control")
    for _ in range(600):
        if os.path.exists(control) and os.path.exists(os.path.join(out, "gateway.ready")):
            break
        time.sleep(0.05)
    time.sleep(2.0)  # the loop running, the ECU in Run
    bad = run([HIL, "fault", out, "kind=teleport", "frame=SpeedSensors"], timeout=30)
    io = run([HIL, "fault", out, "kind=stuck", "sensor=ground_speed"], timeout=30)
    good = run([HIL, "fault", out, "kind=stop", "frame=SpeedSensors", "duration_s=0.5"], timeout=30)
    stdout, stderr = run_p.communicate(timeout=600)
    check("hil fault during a run: the gateway takes a bus fault now (exit 0)",
          good.returncode == 0 and good.stdout.startswith("ok: live 1: "), (good.stdout + good.stderr).strip())
    check("... a fault with a bad kind is refused with its reason (exit 2)",
          bad.returncode == 2 and "kind" in bad.stdout, (bad.stdout + bad.stderr).strip())
    check("... an I/O fault goes to plantd, which takes it (exit 0)",
          io.returncode == 0 and io.stdout.startswith("ok: live io 1: stuck ground_speed from "),
          (io.stdout + io.stderr).strip())
    ecu = json.load(open(os.path.join(out, "ecud_summary.json")))
    gw = json.load(open(os.path.join(out, "gateway_summary.json")))
    # 0.5 s of SpeedSensors at 10 ms: 50 frames the gateway stopped (the guest's late wake-ups may
    # skip a few periods). (The ECU's final state is no measure: the plant stops before it, and a
    # slow stop of ecud sees the sensor timeout.)
    check("... the gateway stopped the frames for the fault's 0.5 s and the ECU went Safe",
          run_p.returncode == 0 and gw["live_faults"] == 1 and 40 <= gw["injector"]["dropped"] <= 51
          and ecu["safe_entries"] >= 1,
          f"hil run exit {run_p.returncode}, live faults {gw['live_faults']}, dropped {gw['injector']['dropped']}, "
          f"ECU safe entries {ecu['safe_entries']}, final state {ecu['final_state']}")
    after = run([HIL, "fault", out, "kind=stop", "frame=SpeedSensors"], timeout=30)
    check("... after the run there is no run to take one (exit 3)", after.returncode == 3,
          (after.stdout + after.stderr).strip()[:200])


def test_lockstep_period_mismatch():
    """A lockstep ecud refuses a plant that runs another control period: exit 2, both named."""
    out = os.path.join(OUT, "period-mismatch")
    os.makedirs(out, exist_ok=True)
    text = open(os.path.join(SRC, "config", "ecu.toml")).read()
    assert "period_s = 0.01 " in text
    assert 'tractor = "plant.toml"' in text
    ecu20 = os.path.join(out, "ecu_20ms.toml")
    with open(ecu20, "w") as f:  # its nominal tractor stays the repository's
        f.write(text.replace("period_s = 0.01 ", "period_s = 0.02 ").replace(
            'tractor = "plant.toml"', 'tractor = ' + json.dumps(os.path.join(SRC, "config", "plant.toml"))))
    ecud = start_ecud(out, ["--lockstep", "--no-telemetry"], subprocess.PIPE)
    plantd = subprocess.Popen([os.path.join(BUILD, "plant", "plantd"), "--can", IFACE, "--lockstep", "--no-telemetry",
                               "--scenario", os.path.join(SCEN, "paper_a_soil_pulse_30s.toml"), "--duration", "0.5",
                               "--ecu-config", ecu20, "--lockstep-timeout", "0.05"],
                              stderr=subprocess.PIPE, text=True)
    err = ""
    try:
        _, err = ecud.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        ecud.kill()
        ecud.wait()
    finally:
        plantd.kill()
        _, plant_err = plantd.communicate()
    check("a lockstep ecud refuses a plant with another control period (exit 2, both named)",
          ecud.returncode == 2 and "20000 us" in err and "10000 us" in err,
          f"exit {ecud.returncode}: {err.strip().splitlines()[-1] if err.strip() else ''}"
          + (f"; plantd: {plant_err.strip().splitlines()[-1]}" if plant_err.strip() else ""))


def test_recorder_dies():
    """A recorder that ends one second into the run: `hil run` reports it and exits 5 (candump on
    SocketCAN; on the UDP bus, whose CAN log is hil's own, lcm-logger)."""
    out = os.path.join(OUT, "recorder-dies")
    shutil.rmtree(out, ignore_errors=True)
    fake_bin = os.path.join(OUT, "fake-bin")
    os.makedirs(fake_bin, exist_ok=True)
    tool, what = ("lcm-logger", "live telemetry capture") if IS_UDP else ("candump", "CAN log")
    fake = os.path.join(fake_bin, tool)
    with open(fake, "w") as f:
        f.write(f"#!/bin/sh\necho 'fake {tool}: giving up' >&2\nsleep 1\nexit 1\n")
    os.chmod(fake, 0o755)
    env = dict(os.environ, PATH=fake_bin + os.pathsep + os.environ.get("PATH", ""))
    args = [HIL, "run", "--can", IFACE, "--scenario", os.path.join(SCEN, "paper_a_soil_pulse_30s.toml"),
            "--controller", "smc", "--out", out, "--duration", "3", "--overrun-policy", "log", "--json"]  # real time: outlasts the fake
    p = subprocess.run(args, capture_output=True, text=True, timeout=600, env=env)
    said = f"{what} ({tool}) ended during the run" in p.stderr and f"fake {tool}: giving up" in p.stderr
    check("a recorder that dies during the run is reported, exit 5", p.returncode == 5 and said,
          f"exit {p.returncode}" + ("" if said else f"; stderr: {p.stderr.strip()[-300:]}"))
    rec_path = os.path.join(out, "recording.json")
    recording = json.load(open(rec_path)) if os.path.exists(rec_path) else {}
    check("... and the run itself was recorded by the daemons (telemetry.lcm complete)",
          recording.get("complete") is True and os.path.exists(os.path.join(out, "telemetry.lcm")), str(recording)[:300])


def main():
    if IS_UDP and os.environ.get("HIL_IN_NETNS") != "1":
        print("SKIPPED: the UDP bus tests run only inside a private network namespace (test/netns_run.sh), "
              "where the multicast cannot leave the machine")
        return 77
    if not IS_UDP and not os.path.exists(f"/sys/class/net/{IFACE}"):
        print(f"SKIPPED: no {IFACE} on this machine (kernel without CAN?). "
              f"Create it (modprobe vcan; ip link add dev {IFACE} type vcan; ip link set up {IFACE}) "
              f"or run: ../shared/tools/canvm/run-in-can-vm.sh ctest --test-dir build -L hil")
        return 77
    os.makedirs(OUT, exist_ok=True)
    if os.environ.get("HIL_IN_CAN_GUEST") == "1":
        # The throw-away guest: let lcm-logger have the socket buffer `hil run` asks for (its two
        # emulated CPUs are busy with both daemons in a lockstep run).
        subprocess.run(["sysctl", "-q", "-w", "net.core.rmem_max=16777216"], check=False)
    for t in (test_lockstep_equals_offline, test_recorder_dies, test_lockstep_period_mismatch,
              test_cansend_changes_target, test_dead_ecu, test_live_fault, test_realtime_ranking):
        try:
            t()
        except Exception as e:  # a crash of the harness is a failure, with its reason
            check(t.__name__, False, f"{type(e).__name__}: {e}")
    failed = [(n, d) for n, ok, d in results if not ok]
    # Repeated at the end, where a CI log's tail shows it.
    for n, d in failed:
        print(f"FAILED: {n}{': ' + d if d else ''}")
    print(f"{len(results) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
