#!/usr/bin/env python3
"""clang-tidy's results, keyed by everything that determines them (scripts/lint.sh).

A translation unit's key is the SHA-256 of: clang-tidy's version, .clang-tidy, the TU's compile
command and its preprocessed text (every header it includes, the generated ones too), with the
checkout's and the lint build folder's absolute paths written as placeholders (so a key does not
depend on where the tree is). clang-tidy is deterministic: a TU whose key is in the manifest
(.ci/clang-tidy-clean.txt) was linted with no finding in exactly this form, and linting it again
would say the same. So lint.sh runs clang-tidy only on the TUs whose key is not there, and, when
they are clean, writes the manifest anew (commit it with the change). A stale or missing
manifest only makes the lint slower, never weaker.

    lint_cache.py keys  BUILD_DIR ROOT REGEX OUT     writes "<key> <file>" for every TU matching REGEX
    lint_cache.py todo  KEYS MANIFEST                 prints the files whose key is not in MANIFEST
    lint_cache.py write KEYS MANIFEST                 MANIFEST := KEYS (sorted by file)
"""

import concurrent.futures
import hashlib
import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path


def tool_version():
    out = subprocess.run(["clang-tidy", "--version"], capture_output=True, text=True, check=True).stdout
    return out.strip()


def preprocess_command(entry):
    args = shlex.split(entry["command"]) if "command" in entry else list(entry["arguments"])
    out, skip = [], False
    for a in args:
        if skip:
            skip = False
            continue
        if a == "-o":
            skip = True
            continue
        if a in ("-c",) or a.startswith("-M"):
            continue
        out.append(a)
    return args, out + ["-E", "-P"]


def key_of(entry, root, build, common):
    args, pp = preprocess_command(entry)
    r = subprocess.run(pp, cwd=entry["directory"], capture_output=True)
    if r.returncode != 0:
        raise SystemExit(f"lint_cache: cannot preprocess {entry['file']}:\n{r.stderr.decode(errors='replace')}")

    def norm(b: bytes) -> bytes:
        return b.replace(build.encode(), b"@BUILD@").replace(root.encode(), b"@ROOT@")

    h = hashlib.sha256(common)
    h.update(norm(" ".join(args).encode()))
    h.update(b"\0")
    h.update(norm(r.stdout))
    return h.hexdigest()


def keys(build_dir, root, regex, out):
    root = str(Path(root).resolve())
    build = str(Path(build_dir).resolve())
    db = json.loads((Path(build) / "compile_commands.json").read_text())
    pattern = re.compile(regex)
    entries = {}
    for e in db:
        if pattern.search(e["file"]):
            entries[e["file"]] = e  # one command per file
    common = (tool_version() + "\0" + (Path(root) / ".clang-tidy").read_text() + "\0").encode()
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        futures = {f: pool.submit(key_of, e, root, build, common) for f, e in entries.items()}
        lines = [f"{futures[f].result()} {os.path.relpath(f, root)}" for f in sorted(futures)]
    Path(out).write_text("\n".join(lines) + "\n")
    print(len(lines))


def read(path):
    p = Path(path)
    if not p.is_file():
        return {}
    pairs = (line.split(" ", 1) for line in p.read_text().splitlines() if line.strip())
    return {k: f for k, f in pairs}


def main():
    cmd = sys.argv[1] if len(sys.argv) > 1 else ""
    if cmd == "keys" and len(sys.argv) == 6:
        keys(*sys.argv[2:])
    elif cmd == "todo" and len(sys.argv) == 4:
        have = read(sys.argv[3])
        for k, f in read(sys.argv[2]).items():
            if k not in have:
                print(f)
    elif cmd == "write" and len(sys.argv) == 4:
        cur = read(sys.argv[2])
        lines = sorted((f, k) for k, f in cur.items())
        Path(sys.argv[3]).write_text("".join(f"{k} {f}\n" for f, k in lines))
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
