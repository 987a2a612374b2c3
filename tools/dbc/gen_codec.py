#!/usr/bin/env python3
"""Generate the C++ CAN codec from a DBC file.

The DBC is the only description of the frame layout: this script turns it into a header (message
structs of physical values, constants, value-table enums, constexpr signal/message tables) and a
source file (encode/decode with rounding and saturation, generic signal access). The build runs it
(bridge/CMakeLists.txt); the output lives in the build tree and is never committed.

Standard library only (runs with Debian's /usr/bin/python3). Supported DBC subset:
  VERSION, NS_ (skipped), BS_, BU_, VAL_TABLE_, BO_, SG_ (Intel and Motorola, signed/unsigned,
  factor/offset/min/max/unit/receivers; no multiplexing), CM_ (network, BU_, BO_, SG_),
  BA_DEF_/BA_DEF_DEF_/BA_ (INT, HEX, FLOAT, STRING, ENUM; network, BU_, BO_, SG_), VAL_,
  SIG_VALTYPE_ (1 = float32, 2 = float64).
Attributes used: GenMsgCycleTime (ms, BO_), GenSigStartValue (raw, SG_), Baudrate (bit/s,
network), DBName (network), HilBitNames (SG_: "bit=Name;bit=Name" names of a bit field's bits).

E2E convention (checked): a message that has the signals AliveCounter and Crc carries the 4-bit
AliveCounter in the low nibble of byte DLC-2 and the 8-bit Crc in byte DLC-1, both Intel unsigned.

Usage:
  gen_codec.py --dbc hil.dbc --header out/hil/bridge/can_db.hpp --source out/can_db.cpp \
               [--include hil/bridge/can_db.hpp] [--namespace hil::bridge::db]
  gen_codec.py --dbc hil.dbc --check          # parse and validate only
  gen_codec.py --dbc hil.dbc --markdown       # print the frame table (Markdown)
Exit status: 0 ok, 1 DBC error (message names the file, line and offending item), 2 usage.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from dataclasses import dataclass, field
from typing import Optional


class DbcError(Exception):
    pass


# ----------------------------------------------------------------------------------------------
# Tokenizer

_TOKEN_RE = re.compile(
    r"""
    (?P<ws>\s+)
  | (?P<comment>//[^\n]*)
  | (?P<string>"(?:[^"\\]|\\.)*")
  | (?P<number>[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?)
  | (?P<ident>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<punct>[:;|@()\[\],+\-])
    """,
    re.VERBOSE,
)

KEYWORDS = {
    "VERSION", "NS_", "BS_", "BU_", "BO_", "SG_", "CM_", "BA_DEF_", "BA_DEF_DEF_", "BA_",
    "VAL_", "VAL_TABLE_", "SIG_VALTYPE_", "EV_", "BO_TX_BU_", "SIG_GROUP_", "SG_MUL_VAL_",
    "ENVVAR_DATA_", "SGTYPE_", "SIG_TYPE_REF_", "BA_DEF_REL_", "BA_REL_", "BA_DEF_DEF_REL_",
    "CAT_DEF_", "CAT_", "FILTER", "EV_DATA_", "SGTYPE_VAL_", "BA_DEF_SGTYPE_", "BA_SGTYPE_",
    "SIGTYPE_VALTYPE_", "BU_SG_REL_", "BU_EV_REL_", "BU_BO_REL_", "NS_DESC_",
}


@dataclass
class Token:
    kind: str
    text: str
    line: int


def _strip_ns_block(text: str) -> str:
    """Blank out the NS_ block (its lines name keywords, which would confuse the parser)."""
    lines = text.split("\n")
    out = []
    in_ns = False
    for line in lines:
        if re.match(r"^NS_\s*:", line):
            in_ns = True
            out.append("")
            continue
        if in_ns:
            if line.strip() == "" or line[:1] in (" ", "\t"):
                out.append("")
                continue
            in_ns = False
        out.append(line)
    return "\n".join(out)


def tokenize(text: str, path: str) -> list[Token]:
    text = _strip_ns_block(text)
    tokens: list[Token] = []
    pos = 0
    line = 1
    while pos < len(text):
        m = _TOKEN_RE.match(text, pos)
        if not m:
            snippet = text[pos:pos + 20].split("\n")[0]
            raise DbcError(f"{path}:{line}: unexpected character(s) {snippet!r}")
        kind = m.lastgroup
        tok = m.group(0)
        if kind not in ("ws", "comment"):
            tokens.append(Token(kind, tok, line))
        line += tok.count("\n")
        pos = m.end()
    return tokens


# ----------------------------------------------------------------------------------------------
# Model

@dataclass
class Signal:
    name: str
    start: int
    length: int
    little_endian: bool
    signed: bool
    factor: float
    offset: float
    minimum: float
    maximum: float
    unit: str
    receivers: list[str]
    line: int
    value_type: int = 0  # 0 integer, 1 float32, 2 float64
    comment: str = ""
    choices: dict[int, str] = field(default_factory=dict)
    attributes: dict[str, object] = field(default_factory=dict)
    # derived
    kind: str = ""
    field_name: str = ""
    cpp_type: str = ""
    enum_name: str = ""
    raw_min: int = 0
    raw_max: int = 0
    raw_start: int = 0
    shift: int = 0
    mask: int = 0
    bits: list[int] = field(default_factory=list)
    bit_names: list[tuple[int, str]] = field(default_factory=list)


@dataclass
class Message:
    frame_id: int
    name: str
    dlc: int
    sender: str
    line: int
    signals: list[Signal] = field(default_factory=list)
    comment: str = ""
    attributes: dict[str, object] = field(default_factory=dict)
    cycle_time_ms: int = 0
    e2e: bool = False


@dataclass
class AttrDef:
    scope: str  # "", "BU_", "BO_", "SG_"
    name: str
    type: str
    args: list
    default: object = None


@dataclass
class Database:
    path: str
    version: str = ""
    nodes: list[str] = field(default_factory=list)
    node_comments: dict[str, str] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    comment: str = ""
    attr_defs: dict[str, AttrDef] = field(default_factory=dict)
    attributes: dict[str, object] = field(default_factory=dict)
    value_tables: dict[str, dict[int, str]] = field(default_factory=dict)
    value_table_order: list[str] = field(default_factory=list)

    def message(self, frame_id: int, line: int) -> Message:
        for m in self.messages:
            if m.frame_id == frame_id:
                return m
        raise DbcError(f"{self.path}:{line}: no message with id {frame_id}")

    def signal(self, frame_id: int, name: str, line: int) -> Signal:
        m = self.message(frame_id, line)
        for s in m.signals:
            if s.name == name:
                return s
        raise DbcError(f"{self.path}:{line}: message {m.name} has no signal {name}")


# ----------------------------------------------------------------------------------------------
# Parser

class Parser:
    def __init__(self, tokens: list[Token], path: str):
        self.t = tokens
        self.i = 0
        self.path = path
        self.db = Database(path)

    # helpers
    def peek(self, k: int = 0) -> Optional[Token]:
        j = self.i + k
        return self.t[j] if j < len(self.t) else None

    def line(self) -> int:
        tok = self.peek()
        return tok.line if tok else (self.t[-1].line if self.t else 1)

    def err(self, msg: str, tok: Optional[Token] = None) -> DbcError:
        line = tok.line if tok else self.line()
        return DbcError(f"{self.path}:{line}: {msg}")

    def next(self) -> Token:
        tok = self.peek()
        if tok is None:
            raise self.err("unexpected end of file")
        self.i += 1
        return tok

    def expect(self, text: str) -> Token:
        tok = self.next()
        if tok.text != text:
            raise self.err(f"expected {text!r}, found {tok.text!r}", tok)
        return tok

    def ident(self) -> str:
        tok = self.next()
        if tok.kind != "ident":
            raise self.err(f"expected a name, found {tok.text!r}", tok)
        return tok.text

    def string(self) -> str:
        tok = self.next()
        if tok.kind != "string":
            raise self.err(f"expected a string, found {tok.text!r}", tok)
        return tok.text[1:-1].replace('\\"', '"').replace("\\\\", "\\")

    def number(self) -> float:
        tok = self.next()
        if tok.kind != "number":
            raise self.err(f"expected a number, found {tok.text!r}", tok)
        return float(tok.text)

    def integer(self) -> int:
        tok = self.next()
        if tok.kind != "number" or not re.fullmatch(r"[-+]?\d+", tok.text):
            raise self.err(f"expected an integer, found {tok.text!r}", tok)
        return int(tok.text)

    def at_keyword(self) -> bool:
        tok = self.peek()
        return tok is None or (tok.kind == "ident" and tok.text in KEYWORDS)

    def value(self) -> object:
        tok = self.next()
        if tok.kind == "string":
            return tok.text[1:-1]
        if tok.kind == "number":
            return int(tok.text) if re.fullmatch(r"[-+]?\d+", tok.text) else float(tok.text)
        raise self.err(f"expected a value, found {tok.text!r}", tok)

    # grammar
    def parse(self) -> Database:
        while self.peek() is not None:
            tok = self.next()
            kw = tok.text
            if tok.kind != "ident":
                raise self.err(f"expected a keyword, found {kw!r}", tok)
            handler = getattr(self, "p_" + kw.rstrip("_").lower(), None) if kw in KEYWORDS else None
            supported = {"VERSION", "BS_", "BU_", "BO_", "CM_", "BA_DEF_", "BA_DEF_DEF_", "BA_",
                         "VAL_", "VAL_TABLE_", "SIG_VALTYPE_"}
            if kw not in supported or handler is None:
                raise self.err(f"unsupported DBC keyword {kw!r} (gen_codec.py handles "
                               f"{', '.join(sorted(supported))} and SG_ inside BO_)", tok)
            handler(tok)
        return self.db

    def p_version(self, _tok: Token) -> None:
        self.db.version = self.string()

    def p_bs(self, _tok: Token) -> None:
        self.expect(":")
        # Optional "baudrate : BTR1 , BTR2" (obsolete); skip up to the next keyword.
        while not self.at_keyword():
            self.next()

    def p_bu(self, _tok: Token) -> None:
        self.expect(":")
        while not self.at_keyword():
            name = self.ident()
            if name in self.db.nodes:
                raise self.err(f"node {name} listed twice")
            self.db.nodes.append(name)

    def p_val_table(self, _tok: Token) -> None:
        name = self.ident()
        table = self.choices()
        if name in self.db.value_tables:
            raise self.err(f"value table {name} defined twice")
        self.db.value_tables[name] = table
        self.db.value_table_order.append(name)

    def choices(self) -> dict[int, str]:
        table: dict[int, str] = {}
        while self.peek() is not None and self.peek().text != ";":
            v = self.integer()
            d = self.string()
            if v in table:
                raise self.err(f"value {v} described twice")
            table[v] = d
        self.expect(";")
        return table

    def p_bo(self, tok: Token) -> None:
        frame_id = self.integer()
        name = self.ident()
        self.expect(":")
        dlc = self.integer()
        sender = self.ident()
        msg = Message(frame_id, name, dlc, sender, tok.line)
        self.db.messages.append(msg)
        while self.peek() is not None and self.peek().text == "SG_":
            self.next()
            msg.signals.append(self.signal_def())

    def signal_def(self) -> Signal:
        line = self.line()
        name = self.ident()
        if self.peek().text != ":":
            mux = self.next()
            raise self.err(f"signal {name}: multiplexing ({mux.text}) is not supported", mux)
        self.expect(":")
        start = self.integer()
        self.expect("|")
        length = self.integer()
        self.expect("@")
        order = self.integer()
        sign = self.next().text
        if order not in (0, 1) or sign not in ("+", "-"):
            raise self.err(f"signal {name}: bad byte order/sign @{order}{sign}")
        self.expect("(")
        factor = self.number()
        self.expect(",")
        offset = self.number()
        self.expect(")")
        self.expect("[")
        minimum = self.number()
        self.expect("|")
        maximum = self.number()
        self.expect("]")
        unit = self.string()
        receivers = [self.ident()]
        while self.peek() is not None and self.peek().text == ",":
            self.next()
            receivers.append(self.ident())
        return Signal(name, start, length, order == 1, sign == "-", factor, offset, minimum,
                      maximum, unit, receivers, line)

    def p_cm(self, _tok: Token) -> None:
        line = self.line()
        tok = self.peek()
        if tok.kind == "string":
            self.db.comment = self.string()
        else:
            what = self.ident()
            if what == "BU_":
                node = self.ident()
                self.db.node_comments[node] = self.string()
            elif what == "BO_":
                msg = self.db.message(self.integer(), line)
                msg.comment = self.string()
            elif what == "SG_":
                fid = self.integer()
                sig = self.db.signal(fid, self.ident(), line)
                sig.comment = self.string()
            else:
                raise self.err(f"unsupported comment target {what}")
        self.expect(";")

    def p_ba_def(self, _tok: Token) -> None:
        scope = ""
        if self.peek().kind == "ident":
            scope = self.ident()
            if scope not in ("BU_", "BO_", "SG_"):
                raise self.err(f"unsupported attribute scope {scope}")
        name = self.string()
        typ = self.ident()
        args: list = []
        if typ in ("INT", "HEX", "FLOAT"):
            args = [self.number(), self.number()]
        elif typ == "ENUM":
            args.append(self.string())
            while self.peek().text == ",":
                self.next()
                args.append(self.string())
        elif typ != "STRING":
            raise self.err(f"attribute {name}: unsupported type {typ}")
        self.expect(";")
        self.db.attr_defs[name] = AttrDef(scope, name, typ, args)

    def p_ba_def_def(self, _tok: Token) -> None:
        name = self.string()
        val = self.value()
        self.expect(";")
        if name not in self.db.attr_defs:
            raise self.err(f"default for undefined attribute {name}")
        d = self.db.attr_defs[name]
        d.default = self.coerce(d, val)

    def coerce(self, d: AttrDef, val: object) -> object:
        if d.type == "STRING":
            if not isinstance(val, str):
                raise self.err(f"attribute {d.name}: expected a string")
            return val
        if d.type == "ENUM":
            if isinstance(val, str):
                if val not in d.args:
                    raise self.err(f"attribute {d.name}: {val!r} is not one of {d.args}")
                return val
            if not isinstance(val, int) or not 0 <= val < len(d.args):
                raise self.err(f"attribute {d.name}: enum index {val} out of range")
            return d.args[val]
        if isinstance(val, str):
            raise self.err(f"attribute {d.name}: expected a number, found {val!r}")
        lo, hi = d.args
        if (lo != 0 or hi != 0) and not lo <= val <= hi:
            raise self.err(f"attribute {d.name}: {val} outside [{lo}, {hi}]")
        if d.type in ("INT", "HEX"):
            if float(val) != int(val):
                raise self.err(f"attribute {d.name}: {val} is not an integer")
            return int(val)
        return float(val)

    def p_ba(self, _tok: Token) -> None:
        line = self.line()
        name = self.string()
        if name not in self.db.attr_defs:
            raise self.err(f"value of undefined attribute {name}")
        d = self.db.attr_defs[name]
        scope = self.ident() if self.peek().kind == "ident" else ""
        if scope != d.scope:
            raise self.err(f"attribute {name} is defined for scope {d.scope or 'network'}, "
                           f"used for {scope or 'network'}")
        if scope == "":
            target = self.db.attributes
        elif scope == "BU_":
            node = self.ident()
            target = self.db.__dict__.setdefault("node_attributes", {}).setdefault(node, {})
        elif scope == "BO_":
            target = self.db.message(self.integer(), line).attributes
        else:
            fid = self.integer()
            target = self.db.signal(fid, self.ident(), line).attributes
        value = self.coerce(d, self.value())
        target[name] = value
        self.expect(";")

    def p_val(self, _tok: Token) -> None:
        line = self.line()
        fid = self.integer()
        sig = self.db.signal(fid, self.ident(), line)
        sig.choices = self.choices()

    def p_sig_valtype(self, _tok: Token) -> None:
        line = self.line()
        fid = self.integer()
        sig = self.db.signal(fid, self.ident(), line)
        self.expect(":")
        vt = self.integer()
        if vt not in (0, 1, 2):
            raise self.err(f"SIG_VALTYPE_ {vt} unknown (0 int, 1 float32, 2 float64)")
        sig.value_type = vt
        self.expect(";")


def parse_file(path: str) -> Database:
    with open(path, "rb") as f:
        raw = f.read()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("cp1252")
    return Parser(tokenize(text, path), path).parse()


# ----------------------------------------------------------------------------------------------
# Validation and derivation

CPP_KEYWORDS = {
    "alignas", "alignof", "and", "asm", "auto", "bool", "break", "case", "catch", "char",
    "class", "const", "constexpr", "continue", "default", "delete", "do", "double", "else",
    "enum", "explicit", "export", "extern", "false", "float", "for", "friend", "goto", "if",
    "inline", "int", "long", "mutable", "namespace", "new", "noexcept", "not", "nullptr",
    "operator", "or", "private", "protected", "public", "register", "return", "short",
    "signed", "sizeof", "static", "struct", "switch", "template", "this", "throw", "true", "try",
    "typedef", "typename", "union", "unsigned", "using", "virtual", "void", "volatile", "while",
    "xor", "concept", "requires", "co_await", "co_return", "co_yield", "char8_t", "consteval",
    "constinit",
}

MAX_EXACT_BITS = 52  # raw values of non-float signals stay exact in a double


def snake(name: str) -> str:
    s = re.sub(r"([A-Z]+)([A-Z][a-z])", r"\1_\2", name)
    s = re.sub(r"([a-z0-9])([A-Z])", r"\1_\2", s)
    return s.lower()


def camel(name: str) -> str:
    """Enumerator / constant stem: 'FuzzyPid' -> 'FuzzyPid', 'ECU' -> 'Ecu', 'not used' -> 'NotUsed'."""
    parts = re.split(r"[^A-Za-z0-9]+", name)
    out = []
    for p in parts:
        if not p:
            continue
        if p.isupper() and len(p) > 1:
            p = p.capitalize()
        out.append(p[0].upper() + p[1:])
    s = "".join(out)
    if not s or s[0].isdigit():
        s = "V" + s
    return s


def unit_suffix(unit: str) -> str:
    u = unit.strip()
    if u in ("", "-", "1"):
        return ""
    u = u.replace("%", "pct").replace("\u00b0", "deg").replace("/", "p")
    u = re.sub(r"[^A-Za-z0-9]", "", u)
    return "_" + u if u else ""


def _near_int(x: float) -> Optional[int]:
    r = round(x)
    return int(r) if abs(x - r) <= 1e-6 * max(1.0, abs(x)) else None


def attr(db: Database, obj_attrs: dict, name: str, fallback: object) -> object:
    if name in obj_attrs:
        return obj_attrs[name]
    d = db.attr_defs.get(name)
    if d is not None and d.default is not None:
        return d.default
    return fallback


def frame_bits_intel(start: int, length: int) -> list[int]:
    return list(range(start, start + length))


def validate(db: Database) -> None:
    p = db.path

    def err(line: int, msg: str) -> DbcError:
        return DbcError(f"{p}:{line}: {msg}")

    if not db.nodes:
        raise DbcError(f"{p}: no nodes (BU_) defined")
    ids = set()
    names = set()
    for m in db.messages:
        if m.frame_id & 0x80000000:
            raise err(m.line, f"message {m.name}: extended (29-bit) identifiers are not supported")
        if not 0 <= m.frame_id <= 0x7FF:
            raise err(m.line, f"message {m.name}: id 0x{m.frame_id:X} is not an 11-bit identifier")
        if m.frame_id in ids:
            raise err(m.line, f"message {m.name}: id 0x{m.frame_id:X} used twice")
        if m.name in names:
            raise err(m.line, f"message name {m.name} used twice")
        ids.add(m.frame_id)
        names.add(m.name)
        if not 0 <= m.dlc <= 8:
            raise err(m.line, f"message {m.name}: DLC {m.dlc} > 8 (Classical CAN)")
        if m.sender not in db.nodes:
            raise err(m.line, f"message {m.name}: sender {m.sender} is not a node in BU_")
        if len(m.signals) > 32:
            raise err(m.line, f"message {m.name}: more than 32 signals")
        m.cycle_time_ms = int(attr(db, m.attributes, "GenMsgCycleTime", 0))
        if m.cycle_time_ms < 0:
            raise err(m.line, f"message {m.name}: negative GenMsgCycleTime")

        used: dict[int, str] = {}
        fields = set()
        for s in m.signals:
            where = f"signal {m.name}.{s.name}"
            for r in s.receivers:
                if r != "Vector__XXX" and r not in db.nodes:
                    raise err(s.line, f"{where}: receiver {r} is not a node in BU_")
            if not 1 <= s.length <= 64:
                raise err(s.line, f"{where}: length {s.length} outside 1..64")
            # Bit placement.
            if s.little_endian:
                if s.start + s.length > 64:
                    raise err(s.line, f"{where}: bits {s.start}..{s.start + s.length - 1} "
                                      f"beyond 64")
                s.shift = s.start
                s.bits = frame_bits_intel(s.start, s.length)
            else:
                msb = (7 - s.start // 8) * 8 + s.start % 8
                lsb = msb - (s.length - 1)
                if s.start >= 64 or lsb < 0:
                    raise err(s.line, f"{where}: Motorola start {s.start} length {s.length} "
                                      f"runs past the end of the frame")
                s.shift = lsb
                s.bits = [(7 - q // 8) * 8 + q % 8 for q in range(lsb, msb + 1)]
            for b in s.bits:
                if b >= 8 * m.dlc:
                    raise err(s.line, f"{where}: bit {b} is beyond DLC {m.dlc}")
                if b in used:
                    raise err(s.line, f"{where}: bit {b} overlaps signal {used[b]}")
                used[b] = s.name
            s.mask = (1 << s.length) - 1

            # Representation.
            if s.value_type in (1, 2):
                want = 32 if s.value_type == 1 else 64
                if s.length != want:
                    raise err(s.line, f"{where}: float{want} needs length {want}")
                if s.factor != 1 or s.offset != 0:
                    raise err(s.line, f"{where}: scaled floats are not supported")
                if s.choices:
                    raise err(s.line, f"{where}: a float signal cannot have a value table")
                s.kind = "float32" if s.value_type == 1 else "float64"
                s.cpp_type = "float" if s.value_type == 1 else "double"
                start = attr(db, s.attributes, "GenSigStartValue", 0)
                s.raw_start = 0
                s.__dict__["float_start"] = float(start)
            else:
                if s.factor <= 0:
                    raise err(s.line, f"{where}: factor must be > 0 (found {s.factor})")
                if s.length > MAX_EXACT_BITS:
                    raise err(s.line, f"{where}: integer signals longer than {MAX_EXACT_BITS} "
                                      f"bits are not supported")
                bit_min = -(1 << (s.length - 1)) if s.signed else 0
                bit_max = (1 << (s.length - 1)) - 1 if s.signed else (1 << s.length) - 1
                if s.minimum < s.maximum:
                    lo = (s.minimum - s.offset) / s.factor
                    hi = (s.maximum - s.offset) / s.factor
                    lo_i = _near_int(lo)
                    hi_i = _near_int(hi)
                    raw_lo = lo_i if lo_i is not None else math.ceil(lo)
                    raw_hi = hi_i if hi_i is not None else math.floor(hi)
                    if raw_lo < bit_min or raw_hi > bit_max:
                        raise err(s.line, f"{where}: range [{s.minimum}, {s.maximum}] needs raw "
                                          f"[{raw_lo}, {raw_hi}], more than {s.length} "
                                          f"{'signed' if s.signed else 'unsigned'} bits hold "
                                          f"[{bit_min}, {bit_max}]")
                    if raw_lo > raw_hi:
                        raise err(s.line, f"{where}: empty raw range")
                elif s.minimum == s.maximum == 0:
                    raw_lo, raw_hi = bit_min, bit_max
                else:
                    raise err(s.line, f"{where}: minimum {s.minimum} > maximum {s.maximum}")
                s.raw_min, s.raw_max = raw_lo, raw_hi
                start = attr(db, s.attributes, "GenSigStartValue", 0)
                start_i = _near_int(float(start))
                if start_i is None:
                    raise err(s.line, f"{where}: GenSigStartValue {start} is not a raw integer")
                if not raw_lo <= start_i <= raw_hi:
                    if s.attributes.get("GenSigStartValue") is not None:
                        raise err(s.line, f"{where}: GenSigStartValue {start} outside raw range "
                                          f"[{raw_lo}, {raw_hi}]")
                    start_i = min(max(start_i, raw_lo), raw_hi)
                s.raw_start = start_i
                integral = s.factor == 1 and s.offset == 0
                if s.choices:
                    if not integral:
                        raise err(s.line, f"{where}: a value table needs factor 1, offset 0")
                    for v in s.choices:
                        if not bit_min <= v <= bit_max:
                            raise err(s.line, f"{where}: table value {v} does not fit "
                                              f"{s.length} bits")
                    s.kind = "enum"
                elif integral and s.length == 1 and s.unit == "" and not s.signed:
                    s.kind = "bool"
                    s.cpp_type = "bool"
                elif integral and s.unit == "":
                    s.kind = "integer"
                    for w in (8, 16, 32, 64):
                        if s.length <= w:
                            s.cpp_type = f"std::{'int' if s.signed else 'uint'}{w}_t"
                            break
                else:
                    s.kind = "scaled"
                    s.cpp_type = "double"

            names_attr = attr(db, s.attributes, "HilBitNames", "")
            if names_attr:
                if s.kind != "integer" or s.signed:
                    raise err(s.line, f"{where}: HilBitNames needs an unsigned integer signal")
                seen = set()
                for item in str(names_attr).split(";"):
                    item = item.strip()
                    if not item:
                        continue
                    mm = re.fullmatch(r"(\d+)\s*=\s*([A-Za-z_][A-Za-z0-9_]*)", item)
                    if not mm:
                        raise err(s.line, f"{where}: HilBitNames item {item!r} is not bit=Name")
                    bit = int(mm.group(1))
                    if bit >= s.length or bit in seen:
                        raise err(s.line, f"{where}: HilBitNames bit {bit} invalid or repeated")
                    seen.add(bit)
                    s.bit_names.append((bit, mm.group(2)))

            s.field_name = snake(s.name) + unit_suffix(s.unit)
            if s.field_name in CPP_KEYWORDS:
                s.field_name += "_"
            if s.field_name in fields:
                raise err(s.line, f"{where}: field name {s.field_name} clashes")
            fields.add(s.field_name)

        # E2E convention.
        by_name = {s.name: s for s in m.signals}
        if len(by_name) != len(m.signals):
            raise err(m.line, f"message {m.name}: duplicate signal names")
        has_c = "AliveCounter" in by_name
        has_crc = "Crc" in by_name
        if has_c != has_crc:
            raise err(m.line, f"message {m.name}: E2E needs both AliveCounter and Crc")
        if has_c:
            c = by_name["AliveCounter"]
            crc = by_name["Crc"]
            if m.dlc < 2:
                raise err(m.line, f"message {m.name}: E2E needs DLC >= 2")
            if not (c.little_endian and not c.signed and c.length == 4 and
                    c.start == 8 * (m.dlc - 2) and c.kind == "integer"):
                raise err(c.line, f"{m.name}.AliveCounter must be 4 bits Intel unsigned at "
                                  f"bit {8 * (m.dlc - 2)} (low nibble of byte DLC-2)")
            if not (crc.little_endian and not crc.signed and crc.length == 8 and
                    crc.start == 8 * (m.dlc - 1) and crc.kind == "integer"):
                raise err(crc.line, f"{m.name}.Crc must be 8 bits Intel unsigned at bit "
                                    f"{8 * (m.dlc - 1)} (byte DLC-1)")
            m.e2e = True

    assign_enums(db)


def assign_enums(db: Database) -> None:
    """Name the enum of every value-table signal: the VAL_TABLE_ with identical content, or
    <Message><Signal>. Signals with identical tables and the same table name share one enum."""
    db.__dict__["enums"] = {}  # name -> (table, signed, max_len)
    enums = db.__dict__["enums"]
    for m in db.messages:
        for s in m.signals:
            if s.kind != "enum":
                continue
            name = None
            for tname in db.value_table_order:
                if db.value_tables[tname] == s.choices:
                    name = camel(tname)
                    break
            if name is None:
                name = m.name + s.name
            if name in enums and enums[name][0] != s.choices:
                name = m.name + s.name
            table, signed, length = enums.get(name, (s.choices, False, 0))
            enums[name] = (table, signed or s.signed or min(s.choices, default=0) < 0,
                           max(length, s.length))
            s.enum_name = name
    for name, (table, signed, length) in enums.items():
        idents = [camel(d) for d in table.values()]
        if len(set(idents)) != len(idents):
            raise DbcError(f"{db.path}: value table {name}: descriptions give duplicate "
                           f"enumerator names {idents}")
    for m in db.messages:
        for s in m.signals:
            if s.kind == "enum":
                s.cpp_type = s.enum_name


def enum_underlying(signed: bool, length: int) -> str:
    for w in (8, 16, 32, 64):
        if length <= w:
            return f"std::{'int' if signed else 'uint'}{w}_t"
    return "std::int64_t"


# ----------------------------------------------------------------------------------------------
# C++ emission

def cstr(s: str) -> str:
    out = s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\r", "")
    return f'"{out}"'


def cdouble(x: float) -> str:
    if math.isinf(x):
        return "std::numeric_limits<double>::infinity()" if x > 0 else \
            "-std::numeric_limits<double>::infinity()"
    r = repr(float(x))
    if "e" not in r and "." not in r and "inf" not in r and "nan" not in r:
        r += ".0"
    return r


def cfloat(x: float) -> str:
    return cdouble(x) + "F"


def cint(x: int) -> str:
    if x == -(1 << 63):
        return "std::numeric_limits<std::int64_t>::min()"
    return f"std::int64_t{{{x}}}"


def chex(x: int) -> str:
    return f"0x{x:X}U" + ("LL" if x > 0xFFFFFFFF else "")


def wrap_comment(text: str, indent: str, width: int = 100) -> list[str]:
    words = " ".join(text.split()).split(" ")
    lines: list[str] = []
    cur = ""
    for w in words:
        if not w:
            continue
        cand = (cur + " " + w) if cur else w
        if len(indent) + 3 + len(cand) > width and cur:
            lines.append(f"{indent}// {cur}")
            cur = w
        else:
            cur = cand
    if cur:
        lines.append(f"{indent}// {cur}")
    return lines


def signal_doc(s: Signal) -> str:
    order = "Intel" if s.little_endian else "Motorola"
    sign = "signed" if s.signed else "unsigned"
    parts = [f"bits {s.start}|{s.length} {order} {sign}"]
    if s.kind in ("float32", "float64"):
        parts.append(f"IEEE {s.kind}")
    else:
        if s.kind == "scaled":
            parts.append(f"factor {s.factor:g}, offset {s.offset:g}")
        parts.append(f"range [{s.minimum:g}, {s.maximum:g}]" + (f" {s.unit}" if s.unit else ""))
    txt = "; ".join(parts) + "."
    if s.comment:
        txt = s.comment.rstrip() + " " + txt
    return txt


def kind_enum(s: Signal) -> str:
    return {
        "scaled": "kScaled", "integer": "kInteger", "bool": "kBool", "enum": "kEnum",
        "float32": "kFloat32", "float64": "kFloat64",
    }[s.kind]


def start_physical(s: Signal) -> float:
    if s.kind in ("float32", "float64"):
        return s.__dict__["float_start"]
    # 15 significant digits: 2800 * 0.001 prints as 2.8, which encodes back to the same raw value.
    return float(f"{s.raw_start * s.factor + s.offset:.15g}")


def emit_header(db: Database, ns: str, dbc_name: str) -> str:
    enums = db.__dict__["enums"]
    o: list[str] = []
    w = o.append
    w(f"// Generated by tools/dbc/gen_codec.py from {dbc_name}. Do not edit: change the DBC.")
    w("//")
    w("// Message structs hold physical values (units in the field names); encode() rounds to the")
    w("// raw resolution and saturates to the DBC range, decode() flags out-of-range raw values.")
    w("// encode/decode/signal access are noexcept, allocation-free and bounded (real-time safe).")
    w("#pragma once")
    w("")
    w("#include <array>")
    w("#include <cstddef>")
    w("#include <cstdint>")
    w("#include <limits>")
    w("#include <span>")
    w("#include <tuple>")
    w("")
    w('#include "hil/bridge/codec_support.hpp"')
    w("")
    w(f"namespace {ns} {{")
    w("")
    if db.comment:
        o.extend(wrap_comment(db.comment, ""))
    w(f"inline constexpr const char* kDatabaseName = {cstr(str(attr(db, db.attributes, 'DBName', '')))};")
    w(f"inline constexpr const char* kDatabaseVersion = {cstr(db.version)};")
    baud = int(attr(db, db.attributes, "Baudrate", 500000))
    w(f"inline constexpr std::uint32_t kBusBitrate_bps = {baud}U;  // DBC attribute Baudrate")
    w("")
    w("// Nodes (BU_).")
    w("enum class Node : std::uint8_t {")
    for i, n in enumerate(db.nodes):
        c = db.node_comments.get(n, "")
        if c:
            o.extend(wrap_comment(c, "  "))
        w(f"  k{camel(n)} = {i},")
    w("};")
    w("const char* to_string(Node node) noexcept;")
    w("")
    for name, (table, signed, length) in enums.items():
        u = enum_underlying(signed, length)
        w(f"// Value table {name}.")
        w(f"enum class {name} : {u} {{")
        for v, d in sorted(table.items()):
            w(f"  k{camel(d)} = {v},")
        w("};")
        w(f"constexpr bool is_known({name} value) noexcept {{")
        w("  switch (value) {")
        for v, d in sorted(table.items()):
            w(f"    case {name}::k{camel(d)}:")
        w("      return true;")
        w("  }")
        w("  return false;")
        w("}")
        w(f"const char* to_string({name} value) noexcept;")
        w("")

    for m in db.messages:
        inf = f"k{m.name}Info"
        w(f"inline constexpr std::array<codec::SignalInfo, {len(m.signals)}> k{m.name}Signals = {{{{")
        for s in m.signals:
            minimum = s.minimum
            maximum = s.maximum
            if s.kind in ("integer", "bool", "enum"):
                minimum, maximum = float(s.raw_min), float(s.raw_max)
            res = 0.0 if s.kind in ("float32", "float64") else s.factor
            w(f"    {{{cstr(s.name)}, {cstr(s.field_name)}, {cstr(s.unit)}, {cstr(s.comment)}, "
              f"{s.start}, {s.length}, {'true' if s.little_endian else 'false'}, "
              f"{'true' if s.signed else 'false'}, codec::SignalKind::{kind_enum(s)}, "
              f"{cdouble(s.factor)}, {cdouble(s.offset)}, {cdouble(minimum)}, {cdouble(maximum)}, "
              f"{cdouble(res)}, {cdouble(start_physical(s))}}},")
        w("}};")
        w(f"inline constexpr codec::MessageInfo {inf} = {{0x{m.frame_id:X}U, {cstr(m.name)}, {m.dlc}, "
          f"{m.cycle_time_ms}U, {cstr(m.sender)}, {'true' if m.e2e else 'false'}, "
          f"k{m.name}Signals, {cstr(m.comment)}}};")
        w("")
        cyc = f"{m.cycle_time_ms} ms" if m.cycle_time_ms else "event-driven"
        head = f"{m.name}: id 0x{m.frame_id:X}, DLC {m.dlc}, {cyc}, sent by {m.sender}."
        o.extend(wrap_comment(head + (" " + m.comment if m.comment else ""), ""))
        w(f"struct {m.name} {{")
        w(f"  static constexpr std::uint32_t kId = 0x{m.frame_id:X}U;")
        w(f"  static constexpr std::uint8_t kDlc = {m.dlc};")
        w(f"  static constexpr std::uint32_t kCycleTime_ms = {m.cycle_time_ms}U;  // 0: event-driven")
        w(f"  static constexpr Node kSender = Node::k{camel(m.sender)};")
        w(f"  static constexpr bool kE2eProtected = {'true' if m.e2e else 'false'};")
        w(f"  static constexpr const char* kName = {cstr(m.name)};")
        w(f"  static constexpr std::size_t kSignalCount = {len(m.signals)};")
        w(f"  static constexpr const codec::MessageInfo& kInfo = {inf};")
        w("  // Bit of a signal in EncodeResult::saturated_signals / DecodeResult::out_of_range_signals.")
        for i, s in enumerate(m.signals):
            w(f"  static constexpr std::uint32_t k{s.name}Mask = 1U << {i};")
        for s in m.signals:
            if s.bit_names:
                w(f"  // Bits of {s.field_name}.")
                w(f"  struct {s.name}Bit {{")
                for bit, bname in s.bit_names:
                    w(f"    static constexpr {s.cpp_type} k{bname} = {s.cpp_type}{{1U << {bit}}};")
                w("  };")
        w("")
        for s in m.signals:
            o.extend(wrap_comment(signal_doc(s), "  "))
            if s.kind == "scaled":
                init = cdouble(start_physical(s))
            elif s.kind == "float32":
                init = cfloat(start_physical(s))
            elif s.kind == "float64":
                init = cdouble(start_physical(s))
            elif s.kind == "bool":
                init = "true" if s.raw_start else "false"
            elif s.kind == "enum":
                table = enums[s.enum_name][0]
                if s.raw_start in table:
                    init = f"{s.enum_name}::k{camel(table[s.raw_start])}"
                else:
                    init = f"static_cast<{s.enum_name}>({s.raw_start})"
            else:
                init = str(s.raw_start)
            w(f"  {s.cpp_type} {s.field_name} = {init};")
        w("};")
        w("")
        w(f"// Encodes all signals (bytes beyond the DLC and unused bits are 0). AliveCounter/Crc are")
        w(f"// written as given; hil::bridge::e2e::protect() sets them for sending.")
        w(f"codec::EncodeResult encode(const {m.name}& msg, std::span<std::uint8_t, 8> data) noexcept;")
        w(f"codec::DecodeResult decode(std::span<const std::uint8_t, 8> data, {m.name}& msg) noexcept;")
        w(f"// Signal i (DBC order) as a double (enums and integers as their raw number); NaN if i is")
        w(f"// out of range.")
        w(f"double signal_value(const {m.name}& msg, std::size_t index) noexcept;")
        w(f"// Sets signal i from a double (integers rounded and saturated to the member type).")
        w(f"// Returns false if i is out of range.")
        w(f"bool set_signal_value({m.name}& msg, std::size_t index, double value) noexcept;")
        w("")

    w(f"inline constexpr std::size_t kMessageCount = {len(db.messages)};")
    w(f"inline constexpr std::array<codec::MessageInfo, kMessageCount> kMessages = {{{{")
    for m in db.messages:
        w(f"    k{m.name}Info,")
    w("}};")
    w(f"using AllMessages = std::tuple<{', '.join(m.name for m in db.messages)}>;")
    w("")
    w("// The message description for a frame identifier, nullptr if the DBC has none.")
    w("constexpr const codec::MessageInfo* find_message(std::uint32_t id) noexcept {")
    w("  for (const codec::MessageInfo& info : kMessages) {")
    w("    if (info.id == id) return &info;")
    w("  }")
    w("  return nullptr;")
    w("}")
    w("")
    w(f"}}  // namespace {ns}")
    w("")
    return "\n".join(o)


def emit_source(db: Database, ns: str, include: str, dbc_name: str) -> str:
    enums = db.__dict__["enums"]
    o: list[str] = []
    w = o.append
    w(f"// Generated by tools/dbc/gen_codec.py from {dbc_name}. Do not edit: change the DBC.")
    w(f'#include "{include}"')
    w("")
    w("#include <bit>")
    w("#include <cmath>")
    w("")
    w(f"namespace {ns} {{")
    w("namespace {")
    w("")
    for m in db.messages:
        for s in m.signals:
            if s.kind == "scaled":
                w(f"constexpr codec::Scale k{m.name}{s.name}Scale{{{cdouble(s.factor)}, "
                  f"{cdouble(s.offset)}, {cint(s.raw_min)}, {cint(s.raw_max)}, {cint(s.raw_start)}}};")
    w("")
    w("}  // namespace")
    w("")
    w("const char* to_string(Node node) noexcept {")
    w("  switch (node) {")
    for n in db.nodes:
        w(f"    case Node::k{camel(n)}:")
        w(f"      return {cstr(n)};")
    w("  }")
    w('  return "?";')
    w("}")
    w("")
    for name, (table, _signed, _len) in enums.items():
        w(f"const char* to_string({name} value) noexcept {{")
        w("  switch (value) {")
        for v, d in sorted(table.items()):
            w(f"    case {name}::k{camel(d)}:")
            w(f"      return {cstr(d)};")
        w("  }")
        w('  return "?";')
        w("}")
        w("")

    for m in db.messages:
        uses_le = any(s.little_endian for s in m.signals)
        uses_be = any(not s.little_endian for s in m.signals)
        # encode
        w(f"codec::EncodeResult encode(const {m.name}& msg, std::span<std::uint8_t, 8> data) noexcept {{")
        w("  codec::EncodeResult result;")
        if not m.signals:
            w("  static_cast<void>(msg);")
        w("  std::uint64_t le = 0;" if uses_le else "  constexpr std::uint64_t le = 0;")
        w("  std::uint64_t be = 0;" if uses_be else "  constexpr std::uint64_t be = 0;")
        for s in m.signals:
            word = "le" if s.little_endian else "be"
            mask = chex(s.mask)
            w(f"  {{  // {s.name}")
            w("    bool saturated = false;")
            if s.kind == "scaled":
                w(f"    const std::int64_t raw = codec::physical_to_raw(msg.{s.field_name}, "
                  f"k{m.name}{s.name}Scale, saturated);")
                w(f"    {word} |= codec::to_field(raw, {mask}) << {s.shift}U;")
            elif s.kind == "integer":
                w(f"    const std::int64_t raw = codec::integer_to_raw(msg.{s.field_name}, "
                  f"{cint(s.raw_min)}, {cint(s.raw_max)}, saturated);")
                w(f"    {word} |= codec::to_field(raw, {mask}) << {s.shift}U;")
            elif s.kind == "bool":
                w(f"    {word} |= (msg.{s.field_name} ? std::uint64_t{{1}} : std::uint64_t{{0}}) << {s.shift}U;")
            elif s.kind == "enum":
                u = enum_underlying(*enums[s.enum_name][1:])
                w(f"    const std::int64_t raw = codec::integer_to_raw(static_cast<{u}>(msg.{s.field_name}), "
                  f"{cint(s.raw_min)}, {cint(s.raw_max)}, saturated);")
                w(f"    {word} |= codec::to_field(raw, {mask}) << {s.shift}U;")
            elif s.kind == "float32":
                lo, hi = (s.minimum, s.maximum) if s.minimum < s.maximum else (0.0, 0.0)
                w(f"    const float value = codec::float_in_range(msg.{s.field_name}, {cfloat(lo)}, "
                  f"{cfloat(hi)}, {cfloat(start_physical(s))}, saturated);")
                w(f"    {word} |= static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(value)) << {s.shift}U;")
            else:  # float64
                lo, hi = (s.minimum, s.maximum) if s.minimum < s.maximum else (0.0, 0.0)
                w(f"    const double value = codec::float_in_range(msg.{s.field_name}, {cdouble(lo)}, "
                  f"{cdouble(hi)}, {cdouble(start_physical(s))}, saturated);")
                w(f"    {word} |= std::bit_cast<std::uint64_t>(value) << {s.shift}U;")
            w(f"    if (saturated) result.saturated_signals |= {m.name}::k{s.name}Mask;")
            w("  }")
        w("  codec::store(le, be, data);")
        w("  return result;")
        w("}")
        w("")
        # decode
        w(f"codec::DecodeResult decode(std::span<const std::uint8_t, 8> data, {m.name}& msg) noexcept {{")
        w("  codec::DecodeResult result;")
        if uses_le:
            w("  const std::uint64_t le = codec::load_le64(data);")
        if uses_be:
            w("  const std::uint64_t be = codec::load_be64(data);")
        if not m.signals:
            w("  static_cast<void>(data);")
            w("  static_cast<void>(msg);")
        for s in m.signals:
            word = "le" if s.little_endian else "be"
            mask = chex(s.mask)
            flag = f"result.out_of_range_signals |= {m.name}::k{s.name}Mask;"
            w(f"  {{  // {s.name}")
            w(f"    const std::uint64_t field = ({word} >> {s.shift}U) & {mask};")
            if s.kind in ("scaled", "integer", "enum", "bool"):
                if s.signed:
                    w(f"    const std::int64_t raw = codec::field_signed(field, {chex(1 << (s.length - 1))});")
                else:
                    w("    const std::int64_t raw = codec::field_unsigned(field);")
                bit_min = -(1 << (s.length - 1)) if s.signed else 0
                bit_max = (1 << (s.length - 1)) - 1 if s.signed else (1 << s.length) - 1
                conds = []
                if s.raw_min > bit_min:
                    conds.append(f"raw < {cint(s.raw_min)}")
                if s.raw_max < bit_max:
                    conds.append(f"raw > {cint(s.raw_max)}")
            if s.kind == "scaled":
                w(f"    if (!codec::raw_in_range(raw, k{m.name}{s.name}Scale)) {flag}")
                w(f"    msg.{s.field_name} = codec::raw_to_physical(raw, k{m.name}{s.name}Scale);")
            elif s.kind == "integer":
                if conds:
                    w(f"    if ({' || '.join(conds)}) {flag}")
                w(f"    msg.{s.field_name} = static_cast<{s.cpp_type}>(raw);")
            elif s.kind == "bool":
                if conds:
                    w(f"    if ({' || '.join(conds)}) {flag}")
                w(f"    msg.{s.field_name} = raw != 0;")
            elif s.kind == "enum":
                u = enum_underlying(*enums[s.enum_name][1:])
                w(f"    msg.{s.field_name} = static_cast<{s.enum_name}>(static_cast<{u}>(raw));")
                conds.append(f"!is_known(msg.{s.field_name})")
                w(f"    if ({' || '.join(conds)}) {flag}")
            elif s.kind == "float32":
                lo, hi = (s.minimum, s.maximum) if s.minimum < s.maximum else (0.0, 0.0)
                w(f"    msg.{s.field_name} = std::bit_cast<float>(static_cast<std::uint32_t>(field));")
                w(f"    if (!codec::float_valid(msg.{s.field_name}, {cfloat(lo)}, {cfloat(hi)})) {flag}")
            else:
                lo, hi = (s.minimum, s.maximum) if s.minimum < s.maximum else (0.0, 0.0)
                w(f"    msg.{s.field_name} = std::bit_cast<double>(field);")
                w(f"    if (!codec::float_valid(msg.{s.field_name}, {cdouble(lo)}, {cdouble(hi)})) {flag}")
            w("  }")
        w("  return result;")
        w("}")
        w("")
        # reflection
        w(f"double signal_value(const {m.name}& msg, std::size_t index) noexcept {{")
        if not m.signals:
            w("  static_cast<void>(msg);")
            w("  static_cast<void>(index);")
        else:
            w("  switch (index) {")
            for i, s in enumerate(m.signals):
                w(f"    case {i}:")
                if s.kind in ("scaled", "float64"):
                    w(f"      return msg.{s.field_name};")
                elif s.kind == "float32":
                    w(f"      return static_cast<double>(msg.{s.field_name});")
                elif s.kind == "bool":
                    w(f"      return msg.{s.field_name} ? 1.0 : 0.0;")
                elif s.kind == "enum":
                    u = enum_underlying(*enums[s.enum_name][1:])
                    w(f"      return static_cast<double>(static_cast<{u}>(msg.{s.field_name}));")
                else:
                    w(f"      return static_cast<double>(msg.{s.field_name});")
            w("    default:")
            w("      break;")
            w("  }")
        w("  return std::numeric_limits<double>::quiet_NaN();")
        w("}")
        w("")
        w(f"bool set_signal_value({m.name}& msg, std::size_t index, double value) noexcept {{")
        if not m.signals:
            w("  static_cast<void>(msg);")
            w("  static_cast<void>(index);")
            w("  static_cast<void>(value);")
        else:
            w("  switch (index) {")
            for i, s in enumerate(m.signals):
                w(f"    case {i}:")
                if s.kind in ("scaled", "float64"):
                    w(f"      msg.{s.field_name} = value;")
                elif s.kind == "float32":
                    w(f"      msg.{s.field_name} = std::isfinite(value) && std::fabs(value) > "
                      f"static_cast<double>(std::numeric_limits<float>::max())")
                    w(f"          ? std::copysign(std::numeric_limits<float>::max(), static_cast<float>(value))")
                    w(f"          : static_cast<float>(value);")
                elif s.kind == "bool":
                    w(f"      msg.{s.field_name} = value != 0.0;")
                elif s.kind == "enum":
                    u = enum_underlying(*enums[s.enum_name][1:])
                    w(f"      msg.{s.field_name} = static_cast<{s.enum_name}>(codec::saturate_to<{u}>(value));")
                else:
                    w(f"      msg.{s.field_name} = codec::saturate_to<{s.cpp_type}>(value);")
                w("      return true;")
            w("    default:")
            w("      break;")
            w("  }")
        w("  return false;")
        w("}")
        w("")
    w(f"}}  // namespace {ns}")
    w("")
    return "\n".join(o)


def markdown_table(db: Database) -> str:
    """The frame table of the DBC as Markdown (for docs: bridge/README.md)."""
    o = ["| id | frame | sender | DLC | cycle | signal | bits (start\\|len) | scaling, range | unit |",
         "|---|---|---|---|---|---|---|---|---|"]
    for m in db.messages:
        cyc = f"{m.cycle_time_ms} ms" if m.cycle_time_ms else "event"
        first = True
        for s in m.signals:
            if s.kind in ("float32", "float64"):
                scaling = f"IEEE {s.kind}"
            elif s.kind == "enum":
                table = db.__dict__["enums"][s.enum_name][0]
                scaling = ", ".join(f"{v} {d}" for v, d in sorted(table.items()))
            elif s.kind in ("integer", "bool"):
                scaling = f"{s.raw_min}..{s.raw_max}"
                if s.bit_names:
                    scaling += "; bits: " + ", ".join(f"{b} {n}" for b, n in s.bit_names)
            else:
                scaling = f"{s.factor:g} /bit, {s.minimum:g}..{s.maximum:g}"
            order = "" if s.little_endian else " Motorola"
            sign = " signed" if s.signed and s.kind not in ("float32", "float64") else ""
            head = (f"0x{m.frame_id:03X} | {m.name} | {m.sender} | {m.dlc} | {cyc}" if first
                    else " | | | | ")
            o.append(f"| {head} | {s.name} | {s.start}\\|{s.length}{order}{sign} | {scaling} | "
                     f"{s.unit} |")
            first = False
    return "\n".join(o) + "\n"


def write_if_changed(path: str, text: str) -> None:
    try:
        with open(path, encoding="utf-8") as f:
            if f.read() == text:
                return
    except FileNotFoundError:
        pass
    d = os.path.dirname(path)
    if d:
        os.makedirs(d, exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dbc", required=True, help="input DBC file")
    ap.add_argument("--header", help="output header path")
    ap.add_argument("--source", help="output source path")
    ap.add_argument("--include", default="hil/bridge/can_db.hpp",
                    help="how the source includes the header")
    ap.add_argument("--namespace", default="hil::bridge::db", help="C++ namespace")
    ap.add_argument("--check", action="store_true", help="parse and validate only")
    ap.add_argument("--markdown", action="store_true",
                    help="print the frame table as Markdown and exit")
    args = ap.parse_args(argv)
    if not (args.check or args.markdown) and not (args.header and args.source):
        ap.error("--header and --source are required unless --check")
    if not re.fullmatch(r"[A-Za-z_]\w*(::[A-Za-z_]\w*)*", args.namespace):
        ap.error(f"bad namespace {args.namespace!r}")
    try:
        db = parse_file(args.dbc)
        validate(db)
    except DbcError as e:
        print(f"gen_codec.py: error: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"gen_codec.py: error: cannot read {args.dbc}: {e.strerror}", file=sys.stderr)
        return 1
    if args.markdown:
        sys.stdout.write(markdown_table(db))
        return 0
    if args.check:
        print(f"{args.dbc}: {len(db.messages)} messages, "
              f"{sum(len(m.signals) for m in db.messages)} signals, ok")
        return 0
    name = os.path.basename(args.dbc)
    write_if_changed(args.header, emit_header(db, args.namespace, name))
    write_if_changed(args.source, emit_source(db, args.namespace, args.include, name))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
