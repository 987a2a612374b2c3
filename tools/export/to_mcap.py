#!/usr/bin/env python3
"""A run's LCM log and CAN logs as one MCAP file (Foxglove, PlotJuggler): `hil export RUN --mcap`.

Run by `hil export` with the build's venv Python (scripts/setup.sh installs Foxglove's `mcap`
and `cantools` there; Debian packages neither). Every message is JSON (message encoding "json")
with a JSON Schema (schema encoding "jsonschema"):

- one schema per LCM type, made from its .lcm file (bridge/lcm: the one source of the types'
  fields; the records are decoded by lcm-gen's Python classes of the same files, which check the
  fingerprint, and their fields must be the .lcm's, in order);
- one CAN frame schema (interface, id, extended, dlc, data, and the signals the DBC decodes).

Time: log_time is the bench's clock in ns. A log that `hil run` assembled from the daemons'
records has every event at plant origin + record time, so the origin (a plant record's event
timestamp minus its utime, the same for all of them) maps the events and the candump logs (wall
clock) onto the plant's time: a plant record's log_time is its utime exactly. Any other log (the
offline mode's, whose event timestamps are when it was written) keeps each record's own utime,
and its CAN log (`hil test` offline: candump-offline.log) is on the simulated time already.
publish_time is the record's own utime (a frame's: its candump timestamp).

Bad input (unreadable, truncated or corrupt logs, an undecodable record, a bad candump line)
exits 2 naming the file (and the byte offset or line); the MCAP is written to a temporary file
and renamed at the end, so a failed export leaves no partial file.
"""
import argparse
import importlib
import json
import math
import os
import re
import struct
import sys

PROG = "hil export"
LCM_SYNC = 0xEDA1DA01
LCM_HEADER = struct.Struct(">IqqII")  # sync, event number, timestamp [us], channel length, data length
# Which LCM type each bench channel carries (bridge/include/hil/bridge/telemetry.hpp).
CHANNEL_TYPES = {
    "HIL_PLANT": "plant_state_t",
    "HIL_ECU": "ecu_state_t",
    "HIL_RT_PLANT": "rt_stats_t",
    "HIL_RT_ECU": "rt_stats_t",
    "HIL_EVENTS": "run_event_t",
}
INTEGER_RANGES = {
    "int8_t": (-(2**7), 2**7 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
    "byte": (0, 255),
}
WALL_CLOCK_S = 1e9  # a candump timestamp past this (2001) is the wall clock, not a run's time


class InputError(Exception):
    """Bad input: the message names the file."""


def lcm_fields(path):
    """[(name, type, comment)] of the one struct in a .lcm file (scalar fields; constants skipped)."""
    fields, in_struct = [], False
    try:
        lines = open(path, encoding="utf-8").read().splitlines()
    except OSError as e:
        raise InputError(f"{path}: {e.strerror}") from e
    comment_of = None
    for line in lines:
        code, _, comment = line.partition("//")
        code = code.strip()
        if code.startswith("struct"):
            in_struct = True
            continue
        if not in_struct or not code:
            # A comment line under a field continues its comment.
            if in_struct and comment.strip() and comment_of is not None:
                comment_of[2] = (comment_of[2] + " " + comment.strip()).strip()
            continue
        if code.startswith("}"):
            break
        if code.startswith("const") or code == "{":
            comment_of = None
            continue
        m = re.fullmatch(r"(\w+)\s+(\w+)\s*;", code)
        if not m:
            raise InputError(f"{path}: a field this exporter cannot map (only scalar fields): {code}")
        comment_of = [m.group(2), m.group(1), comment.strip()]
        fields.append(comment_of)
    if not fields:
        raise InputError(f"{path}: no struct fields")
    return [tuple(f) for f in fields]


def json_type(lcm_type):
    if lcm_type in INTEGER_RANGES:
        lo, hi = INTEGER_RANGES[lcm_type]
        return {"type": "integer", "minimum": lo, "maximum": hi}
    if lcm_type in ("float", "double"):
        return {"type": ["number", "null"]}  # null: NaN or infinite (JSON has no such numbers)
    if lcm_type == "boolean":
        return {"type": "boolean"}
    if lcm_type == "string":
        return {"type": "string"}
    raise InputError(f"LCM type {lcm_type} has no JSON Schema mapping here")


def lcm_schema(type_name, fields):
    props = {}
    for name, t, comment in fields:
        p = json_type(t)
        p["description"] = f"{t}" + (f": {comment}" if comment else "")
        props[name] = p
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": f"hil_lcm.{type_name}",
        "type": "object",
        "properties": props,
        "required": [f[0] for f in fields],
        "additionalProperties": False,
    }


CAN_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "hil.can_frame",
    "description": "One CAN frame of a candump -l log, with the signals config/can/hil.dbc decodes from it",
    "type": "object",
    "properties": {
        "timestamp": {"type": "number", "description": "the candump log's timestamp [s]"},
        "interface": {"type": "string"},
        "id": {"type": "integer", "minimum": 0, "maximum": 0x1FFFFFFF},
        "extended": {"type": "boolean", "description": "29-bit identifier"},
        "rtr": {"type": "boolean", "description": "remote request (no data)"},
        "fd": {"type": "boolean", "description": "a CAN FD frame"},
        "dlc": {"type": "integer", "minimum": 0, "maximum": 64, "description": "data bytes"},
        "data": {"type": "array", "items": {"type": "integer", "minimum": 0, "maximum": 255}},
        "message": {"type": ["string", "null"], "description": "the DBC's message of this id, or null"},
        "signals": {
            "type": ["object", "null"],
            "description": "decoded by the DBC (null: not a DBC message, or it did not decode)",
            "additionalProperties": {"type": ["number", "string", "null"]},
        },
        "decode_error": {"type": ["string", "null"], "description": "why a DBC message did not decode"},
    },
    "required": ["timestamp", "interface", "id", "extended", "rtr", "fd", "dlc", "data", "message", "signals"],
    "additionalProperties": False,
}


def finite_or_none(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def read_lcm_log(path):
    """[(event timestamp us, channel, payload bytes)] of an LCM log; any damage is an InputError."""
    try:
        with open(path, "rb") as f:
            blob = f.read()
    except OSError as e:
        raise InputError(f"{path}: {e.strerror}") from e
    events, pos = [], 0
    while pos < len(blob):
        if pos + LCM_HEADER.size > len(blob):
            raise InputError(f"{path}: truncated at byte {pos} of {len(blob)} (an event header is cut short)")
        sync, _num, stamp, clen, dlen = LCM_HEADER.unpack_from(blob, pos)
        if sync != LCM_SYNC:
            what = "not an LCM log" if pos == 0 else "corrupt"
            raise InputError(f"{path}: {what} (no LCM sync word at byte {pos})")
        start = pos + LCM_HEADER.size
        end = start + clen + dlen
        if end > len(blob):
            raise InputError(f"{path}: truncated at byte {pos} of {len(blob)} (an event's data is cut short)")
        channel = blob[start : start + clen].decode("utf-8", "replace")
        events.append((stamp, channel, blob[start + clen : end]))
        pos = end
    if not events:
        raise InputError(f"{path}: no LCM event in it")
    return events


def load_types(lcm_dir, python_dir):
    """{type: (schema, lcm-gen class, field names)} for the channels' types."""
    sys.path.insert(0, python_dir)
    types = {}
    for t in sorted(set(CHANNEL_TYPES.values())):
        fields = lcm_fields(os.path.join(lcm_dir, t + ".lcm"))
        try:
            cls = getattr(importlib.import_module(f"hil_lcm.{t}"), t)
        except (ImportError, AttributeError) as e:
            raise SystemExit(f"{PROG}: lcm-gen's Python types are missing ({python_dir}): rebuild hil ({e})") from e
        names = [f[0] for f in fields]
        if list(cls.__slots__) != names:
            raise SystemExit(f"{PROG}: {t}: lcm-gen's Python fields {list(cls.__slots__)} are not the .lcm's "
                             f"{names}: rebuild hil")
        types[t] = (lcm_schema(t, fields), cls, names)
    return types


CANDUMP_LINE = re.compile(r"\((\d+)\.(\d{6})\)\s+(\S+)\s+([0-9A-Fa-f]+)#(#?)([0-9A-Fa-f]*)(R?\d*)\s*")


def read_candump(path):
    """[(t_us, interface, id, extended, rtr, fd, data bytes)] of a candump -l log."""
    frames = []
    try:
        lines = open(path, encoding="ascii", errors="strict").read().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: {getattr(e, 'strerror', None) or e}") from e
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        m = CANDUMP_LINE.fullmatch(line)
        if not m or len(m.group(4)) not in (3, 8):
            raise InputError(f"{path}:{n}: not a candump -l line: {line[:80]!r}")
        fd = m.group(5) == "#"
        payload = m.group(6)
        if fd:
            payload = payload[1:]  # the FD flags nibble
        if len(payload) % 2 or (m.group(7) and fd):
            raise InputError(f"{path}:{n}: not a candump -l line: {line[:80]!r}")
        t_us = int(m.group(1)) * 1_000_000 + int(m.group(2))
        frames.append((t_us, m.group(3), int(m.group(4), 16), len(m.group(4)) == 8, m.group(7).startswith("R"),
                       fd, bytes.fromhex(payload)))
    return frames


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--telemetry", required=True, help="the run's LCM log")
    ap.add_argument("--can", action="append", default=[], metavar="TOPIC=FILE", help="a candump -l log")
    ap.add_argument("--lcm-types", required=True, help="the .lcm files (bridge/lcm)")
    ap.add_argument("--lcm-python", required=True, help="lcm-gen's Python types (the build tree)")
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    try:
        from mcap.writer import Writer
        import cantools
    except ImportError as e:
        raise SystemExit(f"{PROG}: {sys.executable} has no {e.name} module: run scripts/setup.sh "
                         "(or scripts/setup.sh --venv)") from e

    types = load_types(a.lcm_types, a.lcm_python)
    events = read_lcm_log(a.telemetry)
    db = cantools.database.load_file(a.dbc)

    decoded, skipped = [], {}
    for i, (stamp, channel, data) in enumerate(events):
        t = CHANNEL_TYPES.get(channel)
        if t is None:
            skipped[channel] = skipped.get(channel, 0) + 1
            continue
        _schema, cls, names = types[t]
        try:
            m = cls.decode(data)
        except (ValueError, struct.error) as e:
            raise InputError(f"{a.telemetry}: event {i} on {channel} does not decode as {t} ({e}): "
                             "written by another version of the types, or corrupt") from e
        decoded.append((stamp, channel, {k: finite_or_none(getattr(m, k)) for k in names}))

    # The plant's origin on the log's clock, if the log was assembled on one clock (hil run).
    offsets = {stamp - rec["utime"] for stamp, channel, rec in decoded if channel == "HIL_PLANT"}
    origin = offsets.pop() if len(offsets) == 1 else None

    messages = []  # (log_time ns, publish_time ns, topic, json bytes)
    clamped = 0
    for stamp, channel, rec in decoded:
        t_us = stamp - origin if origin is not None else rec["utime"]
        if t_us < 0:
            clamped += 1
            t_us = 0
        messages.append((t_us * 1000, max(rec["utime"], 0) * 1000, channel,
                         json.dumps(rec, separators=(",", ":"), allow_nan=False).encode()))
    frames_per_topic = {}
    for spec in a.can:
        topic, _, path = spec.partition("=")
        frames = read_candump(path)
        frames_per_topic[topic] = frames_per_topic.get(topic, 0) + len(frames)
        if origin is None and frames and frames[0][0] / 1e6 > WALL_CLOCK_S:
            print(f"{PROG}: warning: {path} is on the wall clock and {a.telemetry} is not on one clock: "
                  "its frames keep their wall-clock times", file=sys.stderr)
        for t_us, iface, fid, ext, rtr, fd, data in frames:
            msg = db_message(db, fid, ext)
            signals, error = None, None
            if msg is not None and not rtr:
                try:
                    signals = {k: (v if isinstance(v, (int, float)) else str(v))
                               for k, v in msg.decode(data, decode_choices=False).items()}
                    signals = {k: finite_or_none(v) for k, v in signals.items()}
                except Exception as e:  # cantools raises several kinds; a frame that does not decode is data
                    error = str(e) or type(e).__name__
            rec = {"timestamp": t_us / 1e6, "interface": iface, "id": fid, "extended": ext, "rtr": rtr, "fd": fd,
                   "dlc": len(data), "data": list(data), "message": msg.name if msg is not None else None,
                   "signals": signals, "decode_error": error}
            bench_us = t_us - origin if origin is not None else t_us
            if bench_us < 0:
                clamped += 1
                bench_us = 0
            messages.append((bench_us * 1000, t_us * 1000, topic,
                             json.dumps(rec, separators=(",", ":"), allow_nan=False).encode()))
    messages.sort(key=lambda m: m[0])  # stable: a channel's order is kept

    tmp = a.out + ".part"
    try:
        with open(tmp, "wb") as f:
            w = Writer(f)
            w.start(profile="", library="hil export (tools/export/to_mcap.py)")
            channel_ids = {}
            for t, (schema, _cls, _names) in types.items():
                sid = w.register_schema(name=f"hil_lcm.{t}", encoding="jsonschema", data=json.dumps(schema).encode())
                for channel, ct in CHANNEL_TYPES.items():
                    if ct == t:
                        channel_ids[channel] = w.register_channel(topic=channel, message_encoding="json", schema_id=sid)
            can_sid = w.register_schema(name="hil.can_frame", encoding="jsonschema",
                                        data=json.dumps(CAN_SCHEMA).encode())
            for topic in frames_per_topic:
                channel_ids[topic] = w.register_channel(topic=topic, message_encoding="json", schema_id=can_sid)
            seq = {}
            for log_time, publish_time, topic, data in messages:
                seq[topic] = seq.get(topic, 0) + 1
                w.add_message(channel_id=channel_ids[topic], log_time=log_time, publish_time=publish_time,
                              data=data, sequence=seq[topic])
            w.finish()
        os.replace(tmp, a.out)
    except OSError as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise SystemExit(f"{PROG}: {a.out}: {e.strerror}") from e

    counts = {}
    for _, channel, _ in decoded:
        counts[channel] = counts.get(channel, 0) + 1
    counts.update(frames_per_topic)
    summary = ", ".join(f"{k} {v}" for k, v in counts.items())
    clock = "the plant's time (log assembled on one clock)" if origin is not None else "each record's utime"
    print(f"{PROG}: wrote {a.out}: {len(messages)} messages ({summary}); log_time: {clock}", file=sys.stderr)
    if skipped:
        print(f"{PROG}: left out channels of no bench type: " + ", ".join(f"{k} {v}" for k, v in skipped.items()),
              file=sys.stderr)
    if clamped:
        print(f"{PROG}: warning: {clamped} messages before the plant's time 0 are put at 0", file=sys.stderr)


def db_message(db, fid, extended):
    try:
        msg = db.get_message_by_frame_id(fid)
    except KeyError:
        return None
    return msg if msg.is_extended_frame == extended else None


if __name__ == "__main__":
    try:
        main()
    except InputError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        sys.exit(2)
