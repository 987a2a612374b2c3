#!/usr/bin/env python3
"""LCM's UDP multicast transport end to end, inside a private network namespace this test creates
(only a multicast-capable lo: nothing can leave the machine):

  1. `hil offline --lcm-url` publishes the run's telemetry; lcm-logger records it; `hil report` on
     the recording gives the in-process metrics exactly;
  2. that recording replayed with lcm-logplayer and captured again by lcm-logger gives them too.

Needs root (unshare -n) and liblcm-bin; exits 77 (ctest SKIP) with the reason otherwise.
usage: test_lcm_udp.py HIL_BINARY SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

URL = "udpm://239.255.76.67:7667?ttl=0"
KEYS = ["mad", "variance", "max_dev", "response_time_s", "overshoot", "depth_cm_min", "depth_cm_max",
        "stroke_cm_min", "stroke_cm_max", "draft_N_min", "draft_N_max", "edges"]


def inside(hil, src, work):
    for cmd in (["ip", "link", "set", "lo", "up"], ["ip", "link", "set", "lo", "multicast", "on"],
                ["ip", "route", "add", "224.0.0.0/4", "dev", "lo"]):
        subprocess.run(cmd, check=True)
    links = subprocess.run(["ip", "-o", "link"], capture_output=True, text=True).stdout
    assert "eth0" not in links, "not in a private namespace"
    scenario = os.path.join(src, "config", "scenarios", "paper_a_soil_pulse_30s.toml")
    results = []

    def capture(path, producer):
        # A large receive buffer for the logger (capped by net.core.rmem_max).
        logger = subprocess.Popen(["lcm-logger", "-f", f"--lcm-url={URL}&recv_buf_size=8388608", path],
                                  stdout=subprocess.DEVNULL)
        time.sleep(0.5)
        out = subprocess.run(producer, capture_output=True, text=True, timeout=600)
        time.sleep(0.5)
        logger.send_signal(signal.SIGINT)
        logger.wait(timeout=30)
        return out

    def report(path):
        r = subprocess.run([hil, "report", path, "--json", "--no-plots"], capture_output=True, text=True, timeout=300)
        print(r.stderr.strip().splitlines()[0] if r.stderr.strip() else "")
        return r.returncode, json.loads(r.stdout.strip().splitlines()[-1]) if r.stdout.strip() else {}

    # UDP may lose datagrams when the machine is loaded (the report then says "... missing" and
    # exits 4): a lossy capture is retried, up to three times; the metrics must then be exact.
    def attempt(name, producer_for, path):
        for i in range(3):
            p = capture(path, producer_for())
            rc, m = report(path)
            if rc != 4:
                break
            print(f"     attempt {i + 1}: the capture lost datagrams (reported); retrying")
        return p, rc, m

    cap1 = os.path.join(work, "published.lcm")
    p, rc, m1 = attempt("publish", lambda: [hil, "offline", "--scenario", scenario, "--controller", "smc", "--json",
                                            "--lcm-url", URL, "--publish-rate", "500"], cap1)
    offline = json.loads(p.stdout.strip().splitlines()[-1])
    diff = {k: (offline.get(k), m1.get(k)) for k in KEYS if offline.get(k) != m1.get(k)}
    results.append(("publish -> lcm-logger -> report == in-process metrics", rc == 0 and not diff, f"exit {rc}, diff {diff}"))

    cap2 = os.path.join(work, "replayed.lcm")
    _, rc, m2 = attempt("replay", lambda: ["lcm-logplayer", f"--lcm-url={URL}", cap1], cap2)
    diff = {k: (offline.get(k), m2.get(k)) for k in KEYS if offline.get(k) != m2.get(k)}
    results.append(("lcm-logplayer -> lcm-logger -> report == in-process metrics", rc == 0 and not diff, f"exit {rc}, diff {diff}"))

    failed = 0
    for name, ok, detail in results:
        failed += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {detail}")
    print(f"{len(results) - failed} passed, {failed} failed")
    return 1 if failed else 0


def main():
    hil, src, work = sys.argv[1:4]
    if os.environ.get("HIL_IN_NETNS") == "1":
        return inside(hil, src, work)
    missing = [t for t in ("lcm-logger", "lcm-logplayer", "unshare", "ip") if shutil.which(t) is None]
    if missing:
        print(f"SKIPPED: missing {', '.join(missing)} (apt-get install liblcm-bin util-linux iproute2)")
        return 77
    if os.geteuid() != 0:
        print("SKIPPED: needs root to create a private network namespace (unshare -n) for LCM multicast")
        return 77
    os.makedirs(work, exist_ok=True)
    env = dict(os.environ, HIL_IN_NETNS="1")
    return subprocess.run(["unshare", "-n", sys.executable, os.path.abspath(__file__), hil, src, work], env=env).returncode


if __name__ == "__main__":
    sys.exit(main())
