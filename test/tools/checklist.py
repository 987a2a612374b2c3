"""The checks of a test script: each named, with what was seen when it fails; one line each and a
count at the end, exit status 1 if any failed (test_batch.py, test_slurm.py)."""

CHECKS = []


def check(name, ok, detail=""):
    CHECKS.append((name, bool(ok), detail))


def report():
    failed = 0
    for name, ok, detail in CHECKS:
        failed += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} {name}" + ("" if ok else f": {detail}"))
    print(f"{len(CHECKS) - failed} passed, {failed} failed")
    return 1 if failed else 0
