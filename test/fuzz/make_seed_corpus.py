#!/usr/bin/env python3
"""Writes the fuzzers' seed corpus (test/fuzz/corpus/<target>/) from the repository's own files and
from a short offline run of the built `hil`: valid inputs that the mutations start from. The
corpus is kept in the repository (scripts/fuzz.sh reads it); rerun this after a format changes:

    python3 test/fuzz/make_seed_corpus.py --hil build/tools/hil/hil

Inputs that made a fuzzer fail are kept next to the seeds as crash-<sha1> (scripts/fuzz.sh adds
them) and are never removed by this script.
"""
import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

import msgpack

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CORPUS = os.path.join(ROOT, "test", "fuzz", "corpus")


def put(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(d, name), mode) as f:
        f.write(data)


def clear(target):
    for p in glob.glob(os.path.join(CORPUS, target, "*")):
        if not os.path.basename(p).startswith("crash-"):
            os.remove(p)


def config_seeds():
    clear("config_toml")
    for p in sorted(glob.glob(os.path.join(ROOT, "config", "*.toml")) +
                    glob.glob(os.path.join(ROOT, "config", "profiles", "*.toml"))):
        put("config_toml", os.path.relpath(p, os.path.join(ROOT, "config")).replace("/", "_"), open(p).read())


def scenario_seeds():
    # Next to the fuzzer's input: base.toml (a scenario) and table.csv (columns t_s, k).
    clear("scenario_toml")
    files = sorted(glob.glob(os.path.join(ROOT, "config", "scenarios", "*.toml")) +
                   glob.glob(os.path.join(ROOT, "test", "hil", "faults", "*.toml")) +
                   [os.path.join(ROOT, "test", "hil", "must_fail.toml")])
    for p in files:
        text = open(p).read()
        text = re.sub(r'(?m)^base = ".*"$', 'base = "base.toml"', text)
        text = re.sub(r'(?m)^file = ".*"$', 'file = "table.csv"', text)
        text = re.sub(r'(?m)^column = ".*"$', 'column = "k"', text)
        put("scenario_toml", os.path.basename(p), text)


def csv_seeds(run_dir):
    # read_csv_series reads columns t_s and k; read_plant_records a run folder's plant.csv.
    clear("csv")
    src = open(os.path.join(ROOT, "config", "scenarios", "refsim_soil.csv")).read().splitlines()
    put("csv", "series.csv", "t_s,k\n" + "\n".join(src[1:]) + "\n")
    put("csv", "series_blank_cells.csv", "t_s , k, note\n0, 1e4, a\n 0.5 ,2e4 ,b\n")
    lines = open(os.path.join(run_dir, "plant.csv")).read().splitlines()
    put("csv", "plant.csv", "\n".join(lines[:6]) + "\n")


def lcm_seeds(log_path):
    clear("lcm_log")
    data = open(log_path, "rb").read()
    put("lcm_log", "telemetry.lcm", data)
    put("lcm_log", "telemetry_cut.lcm", data[: len(data) // 2 + 7])  # ends inside an event


def frame_seeds(candump):
    # Records of 12 bytes (see fuzz_can_frames.cpp): flags, id (raw 11 bits), DLC, 8 data bytes.
    clear("can_frames")
    rec = bytearray()
    for line in open(candump):
        m = re.match(r"\(([\d.]+)\) \S+ ([0-9A-F]{3})#([0-9A-F]*)", line.strip())
        if not m:
            continue
        can_id = int(m.group(2), 16)
        data = bytes.fromhex(m.group(3))
        flags = 0x04 | (0x02 if can_id == 0x202 else 0)  # the plant listens; the ECU runs after the sensors
        rec += bytes([flags, (can_id >> 8) & 0x07, can_id & 0xFF, len(data)]) + data.ljust(8, b"\0")
        if len(rec) >= 12 * 400:
            break
    put("can_frames", "offline_run", bytes(rec))
    put("can_frames", "offline_run_protected", bytes(b | 0x01 if i % 12 == 0 else b for i, b in enumerate(rec)))


def udp_seeds():
    clear("udp_datagram")

    def pack(**kw):
        msg = dict(timestamp=1797324770.5, arbitration_id=0x300, is_extended_id=False, is_remote_frame=False,
                   is_error_frame=False, channel=None, dlc=5, data=bytes.fromhex("D0071000F2"), is_fd=False,
                   bitrate_switch=False, error_state_indicator=False)
        msg.update(kw)
        return msgpack.packb(msg, use_bin_type=True)

    put("udp_datagram", "host_command", pack())
    put("udp_datagram", "sensors_channel", pack(arbitration_id=0x200, dlc=8, data=bytes(8), channel="vcan0"))
    put("udp_datagram", "extended", pack(arbitration_id=0x12345, is_extended_id=True, dlc=1, data=b"\1"))
    put("udp_datagram", "error_frame", pack(is_error_frame=True, dlc=0, data=b""))
    put("udp_datagram", "fd", pack(is_fd=True, dlc=12, data=bytes(12)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hil", required=True, help="the built hil program")
    a = ap.parse_args()
    config_seeds()
    scenario_seeds()
    udp_seeds()
    with tempfile.TemporaryDirectory() as tmp:
        case = os.path.join(tmp, "short.toml")
        with open(case, "w") as f:
            f.write('base = "%s"\nduration_s = 0.05\n' % os.path.join(ROOT, "config", "scenarios", "steady.toml"))
        run = os.path.join(tmp, "run")
        os.makedirs(run)
        p = subprocess.run([a.hil, "offline", "--scenario", case, "--csv", os.path.join(run, "plant.csv"),
                            "--lcm-log", os.path.join(run, "telemetry.lcm")], capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"hil offline failed ({p.returncode}): {p.stderr}")
        csv_seeds(run)
        lcm_seeds(os.path.join(run, "telemetry.lcm"))
        # The bus of a fault case (hil test writes its candump log): a CRC fault 0.2 s into a 0.5 s run.
        with open(case, "w") as f:
            f.write('base = "%s"\nduration_s = 0.5\n[test]\nmodes = ["offline"]\n'
                    '[[faults]]\nkind = "corrupt_crc"\nframe = "HitchSensors"\nstart_s = 0.2\nduration_s = 0.1\n'
                    '[[expect]]\nname = "finite"\ncheck = "finite"\n'
                    % os.path.join(ROOT, "config", "scenarios", "steady.toml"))
        p = subprocess.run([a.hil, "test", case, "--mode", "offline", "--out", os.path.join(tmp, "test")],
                           capture_output=True, text=True)
        logs = glob.glob(os.path.join(tmp, "test", "*", "*", "candump-*.log"))
        if p.returncode != 0 or not logs:
            sys.exit(f"hil test failed ({p.returncode}): {p.stdout}{p.stderr}")
        frame_seeds(logs[0])
    for t in sorted(os.listdir(CORPUS)):
        files = os.listdir(os.path.join(CORPUS, t))
        size = sum(os.path.getsize(os.path.join(CORPUS, t, n)) for n in files)
        print(f"{t}: {len(files)} inputs, {size} bytes")


if __name__ == "__main__":
    main()
