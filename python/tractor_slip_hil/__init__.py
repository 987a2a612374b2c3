"""tractor_slip_hil: the tractor drive-wheel slip-control HIL bench, from Python.

The same C++ plant (CVODE), sensors, latency, CAN codec, faults and ECU as the `hil` command line
and the HIL daemons, without files in between:

    import tractor_slip_hil as tsh
    run = tsh.run("paper_a_soil_pulse_30s", controller="smc", profile="bench", seed=1)
    run.metrics["mad"], run.plant["slip"]            # hil offline --json's metrics; numpy arrays

Controllers written in Python (tsh.Controller), the step API (tsh.Stepper), batches on the C++
pool (tsh.run_batch) and the Gymnasium environment "TractorSlip-v0" (tractor_slip_hil.env).
docs/python.md.
"""

from pathlib import Path as _Path

from . import _core

_HERE = _Path(__file__).resolve().parent
# An installed package carries the repository's config/ (profiles and scenarios by name); an
# editable install reads the checkout's own. $HIL_CONFIG_DIR overrides both.
if (_HERE / "config").is_dir():
    _core.use_config_dir(str(_HERE / "config"))

from ._core import ECU_FIELDS, INPUT_FIELDS, PLANT_FIELDS, ConfigError, ControllerInputs, OutputError  # noqa: E402
from ._errors import ControllerError  # noqa: E402
from .bench import (  # noqa: E402
    Run,
    config_dir,
    load_ecu,
    load_plant,
    load_profile,
    load_scenario,
    run,
    run_batch,
    score,
)
from .controllers import Controller, Param, PythonPid  # noqa: E402
from .stepper import Stepper  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "OutputError",
    "ControllerError",
    "ControllerInputs",
    "Controller",
    "Param",
    "PythonPid",
    "Run",
    "Stepper",
    "config_dir",
    "load_plant",
    "load_ecu",
    "load_scenario",
    "load_profile",
    "run",
    "run_batch",
    "score",
    "PLANT_FIELDS",
    "ECU_FIELDS",
    "INPUT_FIELDS",
]

try:  # the Gymnasium environment, where gymnasium is installed
    import gymnasium as _gym

    if "TractorSlip-v0" not in _gym.registry:
        _gym.register(id="TractorSlip-v0", entry_point="tractor_slip_hil.env:TractorSlipEnv")
except ImportError:  # pragma: no cover - gymnasium is optional
    pass
