#!/usr/bin/env python3
"""The fault catalogue (test/hil/faults/) through `hil test`, as CI runs it.

offline: every case passes (exit 0); a case that must fail fails (exit 1, a JUnit <failure> that
names the assertion, its bound and the measured value). --lockstep-can PLANT_BUS ECU_BUS: the same
cases in lockstep through the fault gateway; every assertion must get the verdict it got offline,
with no tolerance: the run's telemetry.lcm is assembled from the daemons' own records, whatever
the live capture lost. --repeat N: the lockstep catalogue N times in a row (a stress run:
scripts/stress_hil.sh; CI runs it once), every repetition judged.
--realtime-can PLANT_BUS ECU_BUS: the cases whose modes include realtime, in real time (the ECU's
records re-based onto the plant's clock): the offline verdict where the case runs offline too,
every assertion passing where it runs only in real time (kill_plantd)."""
import argparse, glob, os, subprocess, sys, xml.etree.ElementTree as ET

def run(cmd):
    print("+", " ".join(cmd), flush=True)
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(p.stdout, flush=True)
    return p

def verdicts(path):
    out = {}
    for suite in ET.parse(path).getroot().iter("testsuite"):
        for tc in suite.iter("testcase"):
            f = tc.find("failure")
            out[(tc.get("classname").split(".")[1], tc.get("name"))] = (f is None, "" if f is None else f.get("message") + " " + (f.text or ""))
    return out

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hil", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--lockstep-can", nargs=2, metavar=("PLANT_BUS", "ECU_BUS"))
    ap.add_argument("--realtime-can", nargs=2, metavar=("PLANT_BUS", "ECU_BUS"))
    ap.add_argument("--repeat", type=int, default=1, help="lockstep: run the catalogue this many times")
    a = ap.parse_args()
    cases = sorted(glob.glob(os.path.join(a.source, "test/hil/faults/*.toml")))
    assert len(cases) >= 20, cases
    failures = []
    off_xml = os.path.join(a.out, "offline.xml")
    p = run([a.hil, "test", *cases, "--mode", "offline", "--out", os.path.join(a.out, "offline"), "--junit", off_xml])
    if p.returncode != 0:
        failures.append(f"offline catalogue: exit {p.returncode}")
    off = verdicts(off_xml)
    if not all(ok for ok, _ in off.values()) or not off:
        failures.append("offline catalogue: a failed assertion")
    # A case that must fail does, and says why.
    mf_xml = os.path.join(a.out, "must_fail.xml")
    p = run([a.hil, "test", os.path.join(a.source, "test/hil/must_fail.toml"), "--out", os.path.join(a.out, "must_fail"),
             "--junit", mf_xml])
    mf = verdicts(mf_xml)
    stays = mf.get(("must_fail", "the ECU stays in Run through the fault"))
    if p.returncode != 1:
        failures.append(f"must_fail.toml: exit {p.returncode}, expected 1")
    if stays is None or stays[0] or "measured" not in stays[1] or "bound" not in stays[1] or "samples violate it" not in stays[1]:
        failures.append(f"must_fail.toml: no JUnit failure with the measured value and the bound: {stays}")
    if "FAIL the ECU stays in Run" not in p.stdout.replace("  FAIL ", "FAIL ").replace("FAIL  ", "FAIL "):
        failures.append("must_fail.toml: the terminal table does not show the failed assertion")
    def compare(mode, got_verdicts, expected):
        same = 0
        for key, (ok, _) in sorted(expected.items()):
            got = got_verdicts.get(key)
            if got is None:
                failures.append(f"{mode}: {key} missing")
            elif got[0] == ok:
                same += 1
            else:
                failures.append(f"{mode} verdict differs from offline: {key}: offline {ok}, {mode} {got[0]}: {got[1]}")
        print(f"{mode}: {same} of {len(expected)} assertions with the offline verdict")

    if a.lockstep_can:
        for i in range(1, a.repeat + 1):
            tag = "lockstep" if a.repeat == 1 else f"lockstep-{i}"
            ls_xml = os.path.join(a.out, tag + ".xml")
            run([a.hil, "test", *cases, "--mode", "lockstep", "--can", a.lockstep_can[0], "--ecu-can", a.lockstep_can[1],
                 "--out", os.path.join(a.out, tag), "--junit", ls_xml])
            compare(tag, verdicts(ls_xml), off)
    if a.realtime_can:
        rt_xml = os.path.join(a.out, "realtime.xml")
        p = run([a.hil, "test", *cases, "--mode", "realtime", "--can", a.realtime_can[0], "--ecu-can", a.realtime_can[1],
                 "--out", os.path.join(a.out, "realtime"), "--junit", rt_xml])
        rt = verdicts(rt_xml)
        if not rt:
            failures.append(f"realtime: no case ran (exit {p.returncode})")
        ran = {case for case, _ in rt}
        compare("realtime", rt, {k: v for k, v in off.items() if k[0] in ran})
        for key, (ok, msg) in sorted(rt.items()):
            if not any(k[0] == key[0] for k in off) and not ok:
                failures.append(f"realtime-only case {key}: failed: {msg}")
        if "kill_plantd" not in ran:
            failures.append("realtime: kill_plantd did not run")
    for f in failures:
        print("FAIL", f)
    print("fault catalogue:", "OK" if not failures else f"{len(failures)} failures")
    return 1 if failures else 0

if __name__ == "__main__":
    sys.exit(main())
