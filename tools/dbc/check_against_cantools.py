#!/usr/bin/env python3
"""Independent check of the generated C++ codec against cantools (PyPI).

Runs the C++ helper `can_codec_samples` (test/bridge/codec_samples_main.cpp), which prints the
codec's view of every message (MSG/SIG lines) and frames encoded by our C++ encoder, with the
physical values that went in (FRAME lines). Then, with cantools loading the same DBC:
  - message id, DLC, cycle time, sender and every signal's layout/scaling/range agree;
  - cantools decodes each frame to the input values within half a resolution step (floats:
    the same float32/float64 value);
  - cantools re-encodes its decoded values to exactly our bytes;
  - the E2E fields are right: AliveCounter is the given counter, Crc is the CRC-8 SAE J1850
    (poly 0x1D, init 0xFF, xor-out 0xFF) over the id (2 bytes little endian) and the bytes
    before the CRC, computed here independently of the C++ code.

cantools is not installed system-wide: it lives in a venv in the build tree, made by the
project's setup script (python3 -m venv build/venv && build/venv/bin/pip install cantools).
Pass it with --python; this script re-runs itself with that interpreter. Without it (or without
cantools in it) the script prints why and exits 77, which ctest reports as a skip. It never
downloads anything.

Exit status: 0 agree, 1 disagreement (each listed), 2 usage/helper failure, 77 skipped.
"""

from __future__ import annotations

import argparse
import math
import os
import struct
import subprocess
import sys

SKIP = 77
SETUP_HINT = "python3 -m venv build/venv && build/venv/bin/pip install cantools"


def crc8_sae_j1850(data: bytes) -> int:
    crc = 0xFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def reexec_with(python: str, argv: list[str]) -> None:
    if not python:
        return
    if os.path.realpath(sys.prefix) == os.path.realpath(
            os.path.dirname(os.path.dirname(os.path.abspath(python)))):
        return  # already running in that environment
    if not os.path.exists(python):
        print(f"SKIPPED: no venv interpreter at {python}; create it with: {SETUP_HINT}")
        sys.exit(SKIP)
    # Drop "--python VALUE" / "--python=VALUE": the re-run must not re-exec again.
    cleaned = []
    skip_next = False
    for a in argv:
        if skip_next:
            skip_next = False
        elif a == "--python":
            skip_next = True
        elif not a.startswith("--python="):
            cleaned.append(a)
    os.execv(python, [python, os.path.abspath(__file__)] + cleaned)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description="check the C++ codec against cantools")
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--samples-exe", required=True, help="path of can_codec_samples")
    ap.add_argument("--python", default="", help="interpreter of the venv that has cantools")
    args = ap.parse_args(argv)
    reexec_with(args.python, argv)

    try:
        import cantools  # noqa: PLC0415
    except ImportError:
        print(f"SKIPPED: cantools is not installed for {sys.executable}; "
              f"create the venv with: {SETUP_HINT}")
        return SKIP

    db = cantools.database.load_file(args.dbc, strict=True)
    try:
        out = subprocess.run([args.samples_exe], check=True, capture_output=True, text=True)
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"error: cannot run {args.samples_exe}: {e}", file=sys.stderr)
        return 2
    if out.stderr.strip():
        print(f"error: the samples helper reported:\n{out.stderr}", file=sys.stderr)
        return 2

    failures: list[str] = []
    frames = 0
    signals_checked = 0
    seen_messages = set()

    def fail(msg: str) -> None:
        failures.append(msg)

    for line in out.stdout.splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "MSG":
            name, fid, dlc, cycle, sender, e2e = parts[1:7]
            seen_messages.add(name)
            m = db.get_message_by_name(name)
            if m.frame_id != int(fid):
                fail(f"{name}: id {fid} vs cantools {m.frame_id}")
            if m.length != int(dlc):
                fail(f"{name}: dlc {dlc} vs cantools {m.length}")
            want_cycle = m.cycle_time or 0
            if want_cycle != int(cycle):
                fail(f"{name}: cycle {cycle} vs cantools {m.cycle_time}")
            if m.senders != [sender]:
                fail(f"{name}: sender {sender} vs cantools {m.senders}")
        elif parts[0] == "SIG":
            mname, sname, start, length, le, signed, kind = parts[1:8]
            factor, offset, minimum, maximum = map(float, parts[8:12])
            s = db.get_message_by_name(mname).get_signal_by_name(sname)
            checks = [
                ("start", int(start), s.start),
                ("length", int(length), s.length),
                ("byte order", "little_endian" if le == "1" else "big_endian", s.byte_order),
                ("signed", signed == "1", s.is_signed or s.is_float),
                ("float", kind in ("float32", "float64"), s.is_float),
                ("factor", factor, s.scale),
                ("offset", offset, s.offset),
            ]
            if kind == "scaled":
                checks += [("minimum", minimum, s.minimum), ("maximum", maximum, s.maximum)]
            for what, ours, theirs in checks:
                if isinstance(ours, float) and theirs is not None:
                    if not math.isclose(ours, float(theirs), rel_tol=1e-12, abs_tol=1e-15):
                        fail(f"{mname}.{sname}: {what} {ours} vs cantools {theirs}")
                elif ours != theirs:
                    fail(f"{mname}.{sname}: {what} {ours} vs cantools {theirs}")
            if kind == "enum" and not s.choices:
                fail(f"{mname}.{sname}: enum without cantools choices")
        elif parts[0] == "FRAME":
            frames += 1
            name, fid, dlc, hexdata, counter = parts[1:6]
            values = dict(kv.split("=", 1) for kv in parts[6:])
            data = b"" if hexdata == "-" else bytes.fromhex(hexdata)
            m = db.get_message_by_name(name)
            tag = f"{name} {hexdata}"
            if len(data) != int(dlc) or len(data) != m.length:
                fail(f"{tag}: {len(data)} bytes, DLC {dlc}, cantools length {m.length}")
                continue
            try:
                decoded = m.decode(data, decode_choices=False, scaling=True)
            except Exception as e:  # noqa: BLE001 - any cantools error is a disagreement
                fail(f"{tag}: cantools cannot decode it: {e}")
                continue
            for sname, text in values.items():
                s = m.get_signal_by_name(sname)
                want = float(text)
                got = float(decoded[sname])
                signals_checked += 1
                if s.is_float:
                    fmt = "<f" if s.length == 32 else "<d"
                    if struct.pack(fmt, want) != struct.pack(fmt, got):
                        fail(f"{tag}: {sname} = {got!r}, encoded {want!r}")
                else:
                    half_step = 0.5 * abs(s.scale)
                    tol = half_step * (1 + 1e-9) + 1e-12 * max(1.0, abs(want))
                    if abs(got - want) > tol:
                        fail(f"{tag}: {sname} = {got!r}, encoded {want!r} (more than half a "
                             f"step {half_step:g} apart)")
            if "AliveCounter" in [s.name for s in m.signals]:
                if int(decoded["AliveCounter"]) != int(counter):
                    fail(f"{tag}: AliveCounter {decoded['AliveCounter']} != {counter}")
                fid_i = int(fid)
                crc = crc8_sae_j1850(bytes([fid_i & 0xFF, (fid_i >> 8) & 0xFF]) + data[:-1])
                if int(decoded["Crc"]) != crc or data[-1] != crc:
                    fail(f"{tag}: Crc {decoded['Crc']} != CRC-8 SAE J1850 {crc}")
                if data[-2] & 0x0F != int(counter):
                    fail(f"{tag}: counter nibble {data[-2] & 0x0F} != {counter}")
            try:
                again = bytes(m.encode(decoded, scaling=True, strict=True))
            except Exception as e:  # noqa: BLE001
                fail(f"{tag}: cantools cannot re-encode its decoded values: {e}")
                continue
            if again != data:
                fail(f"{tag}: cantools re-encodes to {again.hex().upper()}")
        else:
            fail(f"unexpected helper output line: {line!r}")

    missing = {m.name for m in db.messages} - seen_messages
    if missing:
        fail(f"messages of the DBC that the C++ codec does not know: {sorted(missing)}")
    if not failures and frames == 0:
        fail("the helper printed no frames")

    if failures:
        print(f"FAILED: {len(failures)} disagreement(s) between the C++ codec and cantools "
              f"{cantools.__version__}:")
        for f in failures:
            print("  " + f)
        return 1
    print(f"OK: {len(db.messages)} messages, {frames} frames, {signals_checked} signal values "
          f"agree with cantools {cantools.__version__} (within half a resolution step), "
          f"re-encoding is byte-identical, E2E counter and CRC-8 verified")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
