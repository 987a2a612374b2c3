"""The package's tests run against the installed package (pip install .), never the source tree:
scripts/test.sh installs it into a fresh virtual environment first. HIL_BIN: the `hil` command
line of the same checkout (the tests compare the package with it)."""

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def hil_bin():
    path = os.environ.get("HIL_BIN") or shutil.which("hil")
    if not path or not Path(path).is_file():
        pytest.fail("HIL_BIN must name the hil binary of this checkout (scripts/test.sh sets it)")
    return path


@pytest.fixture(scope="session")
def repo():
    return REPO
