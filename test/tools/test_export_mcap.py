#!/usr/bin/env python3
"""hil export --mcap end to end: a `hil test` offline case's folder (under a path with a space and
a quote) exported and read back with Foxglove's reader (mcap.reader.make_reader).

Every LCM event and every candump line must be a message (the log counted here with a parser of
its own, not the exporter's), the plant's first slip must be `hil report`'s, a frame's bytes the
candump line's, the schemas JSON Schema objects with the .lcm's fields that every message fits; a
truncated telemetry.lcm must fail naming the file and leave no MCAP; an interpreter without the
mcap module must fail naming scripts/setup.sh.

Run with the build venv's Python (it has mcap). Usage: test_export_mcap.py HIL SOURCE_DIR WORK_DIR
"""
import csv
import json
import os
import re
import shutil
import struct
import subprocess
import sys

from mcap.reader import make_reader

HIL, SRC, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
CASE = "delay_valve_command"
CHANNEL_TYPES = {"HIL_PLANT": "plant_state_t", "HIL_ECU": "ecu_state_t", "HIL_RT_PLANT": "rt_stats_t",
                 "HIL_RT_ECU": "rt_stats_t", "HIL_EVENTS": "run_event_t"}
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def run(argv, **kw):
    return subprocess.run(argv, capture_output=True, text=True, timeout=300, **kw)


def lcm_log_counts(path):
    """Events per channel of an LCM log: sync word, event number, timestamp, channel and data lengths."""
    counts, blob, pos = {}, open(path, "rb").read(), 0
    while pos < len(blob):
        sync, _num, _t, clen, dlen = struct.unpack_from(">IqqII", blob, pos)
        assert sync == 0xEDA1DA01, f"{path}: no sync word at {pos}"
        channel = blob[pos + 28 : pos + 28 + clen].decode()
        counts[channel] = counts.get(channel, 0) + 1
        pos += 28 + clen + dlen
    return counts


def lcm_field_names(t):
    text = open(os.path.join(SRC, "bridge", "lcm", t + ".lcm")).read()
    body = text[text.index("{") + 1 : text.rindex("}")]
    return [m.group(1) for m in re.finditer(r"^\s*(?!const)\w+\s+(\w+)\s*;", body, re.M)]


def fits(value, schema):
    """The few JSON Schema keywords the exporter uses: type (one or a list), properties, items."""
    types = schema.get("type", [])
    types = types if isinstance(types, list) else [types]
    kind = {type(None): "null", bool: "boolean", int: "integer", float: "number", str: "string", list: "array",
            dict: "object"}[type(value)]
    if kind not in types and not (kind == "integer" and "number" in types):
        return False
    if kind == "integer" and ("minimum" in schema and value < schema["minimum"] or
                              "maximum" in schema and value > schema["maximum"]):
        return False
    if kind == "object" and "properties" in schema:
        if set(schema.get("required", [])) - set(value) or (
                schema.get("additionalProperties") is False and set(value) - set(schema["properties"])):
            return False
        return all(fits(v, schema["properties"][k]) for k, v in value.items() if k in schema["properties"])
    if kind == "array":
        return all(fits(v, schema["items"]) for v in value)
    return True


root = os.path.join(WORK, "run folder 'quoted\"")
shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(root)
r = run([HIL, "test", os.path.join(SRC, "test", "hil", "faults", CASE + ".toml"), "--mode", "offline", "--out", root])
check(r.returncode == 0, f"hil test offline {CASE} (rc {r.returncode}) {r.stderr[-300:]}")
case = os.path.join(root, CASE, "offline")
lcm_log, candump = os.path.join(case, "telemetry.lcm"), os.path.join(case, "candump-offline.log")
out = os.path.join(case, "export 'it'.mcap")

r = run([HIL, "export", case, "--mcap", "--out", out])
check(r.returncode == 0 and os.path.isfile(out), f"hil export --mcap --out (rc {r.returncode}) {r.stderr[-400:]}")

expected = lcm_log_counts(lcm_log)
can_lines = [line.split() for line in open(candump) if line.strip()]
expected["CAN"] = len(can_lines)
with open(out, "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    schemas = {s.id: s for s in summary.schemas.values()}
    channels = {c.id: c for c in summary.channels.values()}
    got, first, plant_times, messages = {}, {}, [], {}
    for schema, channel, message in reader.iter_messages(log_time_order=False):
        rec = json.loads(message.data)
        got[channel.topic] = got.get(channel.topic, 0) + 1
        first.setdefault(channel.topic, rec)
        messages.setdefault(channel.topic, []).append(rec)
        if channel.topic == "HIL_PLANT":
            plant_times.append((message.log_time, rec["utime"]))
check(got == expected, f"messages per topic {got} = the LCM log's events per channel and the candump lines {expected}")
check(all(c.message_encoding == "json" for c in channels.values()), "every channel's message encoding is json")
check(all(s.encoding == "jsonschema" for s in schemas.values()), "every schema's encoding is jsonschema")
by_name = {s.name: json.loads(s.data) for s in schemas.values()}
for t in sorted(set(CHANNEL_TYPES.values())):
    s = by_name.get("hil_lcm." + t)
    check(s is not None and s.get("type") == "object" and list(s["properties"]) == lcm_field_names(t),
          f"schema hil_lcm.{t}: a JSON Schema object with the .lcm's fields")
check("hil.can_frame" in by_name and {"timestamp", "interface", "id", "extended", "dlc", "data"} <=
      set(by_name["hil.can_frame"]["properties"]), "schema hil.can_frame: timestamp, interface, id, extended, dlc, data")
schema_of = {c.topic: json.loads(schemas[c.schema_id].data) for c in channels.values()}
bad = [(topic, rec) for topic, recs in messages.items() for rec in recs if not fits(rec, schema_of[topic])]
check(not bad, f"every message fits its topic's schema (first misfit: {bad[:1]})")
check(all(log_time == utime * 1000 for log_time, utime in plant_times),
      "a plant record's log_time is its utime in ns (the bench's clock)")

report = os.path.join(WORK, "report")
r = run([HIL, "report", case, "--no-plots", "--out", report])
with open(os.path.join(report, "run_smc.csv")) as f:
    row = next(csv.DictReader(f))
check(float(row["slip"]) == first["HIL_PLANT"]["slip"],
      f"first plant slip {first['HIL_PLANT']['slip']!r} = hil report's {row['slip']}")
check(first["HIL_EVENTS"]["text"] == f"{CASE}/smc" and first["HIL_EVENTS"]["kind"] == 1, "the run-start event")
stamp, iface, frame = can_lines[0]
fid, data = frame.split("#")
f0 = first["CAN"]
check((f0["timestamp"], f0["interface"], f0["id"], f0["dlc"], bytes(f0["data"]).hex().upper()) ==
      (float(stamp.strip("()")), iface, int(fid, 16), len(data) // 2, data), f"the first frame is the candump line {frame}")
check(any(rec["signals"] for rec in messages["CAN"]), "the DBC's signals are decoded")

# Default output, next to the log.
r = run([HIL, "export", case, "--mcap"])
check(r.returncode == 0 and os.path.isfile(os.path.join(case, "telemetry.mcap")), "hil export --mcap: RUN/telemetry.mcap")

# A truncated log: non-zero, the file named, no MCAP left.
broken = os.path.join(WORK, "broken 'run'")
shutil.copytree(case, broken)
for name in os.listdir(broken):
    if name.endswith(".mcap"):
        os.remove(os.path.join(broken, name))
size = os.path.getsize(lcm_log)
with open(os.path.join(broken, "telemetry.lcm"), "r+b") as f:
    f.truncate(size // 2)
r = run([HIL, "export", broken, "--mcap"])
check(r.returncode == 2 and os.path.join(broken, "telemetry.lcm") in r.stderr and "truncated" in r.stderr,
      f"a truncated telemetry.lcm: exit 2 naming it (rc {r.returncode}: {r.stderr.strip()[-300:]})")
check(not any(n.endswith((".mcap", ".part")) for n in os.listdir(broken)), "no MCAP (nor a partial one) left")
r = run([HIL, "export", os.path.join(WORK, "no such run"), "--mcap"])
check(r.returncode == 2 and "no such run" in r.stderr, f"a missing folder: exit 2 naming it (rc {r.returncode})")

# An interpreter without the mcap module (Debian's): the fix is named.
r = run(["/usr/bin/python3", "-I", os.path.join(SRC, "tools", "export", "to_mcap.py"), "--telemetry", lcm_log,
         "--lcm-types", os.path.join(SRC, "bridge", "lcm"), "--lcm-python", WORK, "--dbc",
         os.path.join(SRC, "config", "can", "hil.dbc"), "--out", os.path.join(WORK, "x.mcap")])
check(r.returncode != 0 and "scripts/setup.sh" in r.stderr,
      f"no mcap module: non-zero, naming scripts/setup.sh (rc {r.returncode}: {r.stderr.strip()[-200:]})")

print(f"{len(failures)} failed" if failures else "all passed")
sys.exit(1 if failures else 0)
