#!/usr/bin/env python3
"""docs/controllers.md, "Writing your own controller", run as written: its ```sh blocks, in order,
as one bash script (set -euo pipefail) from the repository's folder, with HOME a fresh folder (with
a space in its name: the commands must quote). Then the results it promises are there: the plugin's
row in the paper table.

usage: test_docs_controllers.py SOURCE_DIR WORK_DIR
"""
import os
import re
import shutil
import subprocess
import sys

from checklist import check, report


def main():
    src, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    shutil.rmtree(work, ignore_errors=True)
    home = os.path.join(work, "a home")
    os.makedirs(home)
    with open(os.path.join(src, "docs", "controllers.md")) as f:
        doc = f.read()
    start = doc.index("## Writing your own controller")
    end = doc.find("\n## ", start + 1)
    section = doc[start:end if end > 0 else len(doc)]
    blocks = re.findall(r"```sh\n(.*?)```", section, re.S)
    check("the walkthrough has its command blocks", len(blocks) >= 4, f"{len(blocks)}")
    script = "set -euo pipefail\n" + "\n".join(blocks)
    env = dict(os.environ, HOME=home)
    p = subprocess.run(["bash", "-c", script], cwd=src, env=env, capture_output=True, text=True, timeout=1500)
    check("every command of the walkthrough runs as written (exit 0)", p.returncode == 0,
          f"{p.returncode}:\n{p.stderr.strip()[-1500:]}")
    table = os.path.join(home, "my_pi", "results", "table.txt")
    text = open(table).read() if os.path.exists(table) else ""
    check("the paper table has the plugin's row beside the built-ins", "ours: pi_c" in text and "ours: smc" in text,
          text[-500:])
    check("over 20 seeds", "20 seeds" in text, text[:300])
    print(text)
    return report()


if __name__ == "__main__":
    sys.exit(main())
