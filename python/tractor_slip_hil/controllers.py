"""Slip controllers written in Python: one more implementation of the bench's controller ABI
(sdk/include/hil/controller_abi.h). A subclass of Controller runs in an offline run, a batch row
and the benchmark exactly where a C++ controller would: the ECU creates it with its parameter
values and its nominal calibration, resets it when it starts, after its safe state and after a
controller switch, and calls step() once per control period in its Run state."""

from __future__ import annotations

import inspect
import math
import re
from dataclasses import dataclass
from typing import Any, Mapping

from . import _core

_LIVE, _BOOLEAN, _INTEGER = 1, 2, 4
_NAME = re.compile(r"^[a-z0-9_-]{1,31}$")


@dataclass(frozen=True)
class Param:
    """One row of a controller's parameter table (hil_param_desc): its value comes from ecu.toml's
    section of the controller (its name with '-' as '_'), a sweep's grid or `hil set`, within
    [min, max]; `live`: may change while the bench runs."""

    name: str
    unit: str
    min: float
    max: float
    default: float
    description: str = ""
    live: bool = False
    integer: bool = False
    boolean: bool = False

    def _row(self) -> tuple:
        flags = (_LIVE if self.live else 0) | (_INTEGER if self.integer else 0) | (_BOOLEAN if self.boolean else 0)
        return (self.name, self.unit, float(self.min), float(self.max), float(self.default), self.description, flags)


class Controller:
    """Base class of a Python slip controller. Set the class attributes `name` ([a-z0-9_-], not a
    built-in's), `description` and `params` (a tuple of Param); implement step().

    __init__(values, calibration): values {param name: value} (checked against the table);
    calibration: the ECU's nominal calibration (hil_calibration's fields, SI units).
    step(inputs) -> valve voltage [V]: inputs is a ControllerInputs (slip, target_slip, depth_m,
    draft_N, ... as hil_controller_inputs); must be finite and within
    [calibration["valve_min_V"], calibration["valve_max_V"]], or the ECU enters its safe state.
    An exception in any method puts the ECU in its safe state and is raised after the run
    (ControllerError)."""

    name: str = ""
    description: str = ""
    params: tuple = ()
    command_unit: str = "V"

    def __init__(self, values: Mapping[str, float], calibration: Mapping[str, float]):
        self.values = dict(values)
        self.calibration = dict(calibration)

    def reset(self) -> None:
        """Back to the state right after construction (integrators, filters, previous errors)."""

    def step(self, inputs: Any) -> float:
        raise NotImplementedError(f"{type(self).__name__}.step()")

    def get_param(self, name: str) -> float:
        return float(self.values[name])

    def set_param(self, name: str, value: float) -> bool:
        """A live parameter changed between two steps (value already in range); False refuses it."""
        self.values[name] = float(value)
        return True


def _identity(cls: type) -> str:
    """What the controller's code is (a batch's run key): its module's source and its table."""
    try:
        src = inspect.getsource(inspect.getmodule(cls))  # type: ignore[arg-type]
    except (OSError, TypeError):
        src = repr(cls.__dict__)
    return src + "\n" + repr([p._row() for p in cls.params])


def _origin(cls: type) -> str:
    try:
        where = inspect.getsourcefile(cls) or "?"
    except TypeError:
        where = "?"
    return f"python class {cls.__module__}.{cls.__qualname__} from {where}"


def register(cls: type) -> str:
    """Registers a Controller subclass with the bench in this process; returns its spec
    ("inprocess:NAME"), usable wherever a controller is named (batch rows included)."""
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise TypeError(f"{cls!r} is not a subclass of tractor_slip_hil.Controller")
    if not isinstance(cls.name, str) or not _NAME.match(cls.name):
        raise _core.ConfigError(f"{_origin(cls)}: name {cls.name!r} must be 1-31 of [a-z0-9_-]")
    for p in cls.params:
        if not isinstance(p, Param):
            raise TypeError(f"{_origin(cls)}: params must be Param rows, not {p!r}")
    return _core.register_python_controller(
        cls, cls.name, cls.description or cls.name, [p._row() for p in cls.params], cls.command_unit,
        _origin(cls), _identity(cls))


def controller_spec(controller: Any) -> str:
    """The bench's name of a controller: a string as given, a Controller subclass registered."""
    if isinstance(controller, str):
        return controller
    if isinstance(controller, type):
        return register(controller)
    raise TypeError(f"a controller is a name (\"smc\", \"plugin:PATH\") or a Controller subclass, not {controller!r}")


class PythonPid(Controller):
    """A port of the built-in PID (ecu/src/pid.cpp: positional PID, conditional-integration
    anti-windup, output stage beyond the valve's dead band) in Python's float64. The firmware
    computes in single precision: the two differ by rounding (docs/python.md states how much)."""

    name = "python-pid"
    description = "the built-in PID, in Python (float64)"
    params = (
        Param("kp", "V/1", 0.0, 1000.0, 12.0, "proportional gain", live=True),
        Param("ki", "V/s", 0.0, 1000.0, 0.5, "integral gain", live=True),
        Param("kd", "V s", 0.0, 1000.0, 1.5, "derivative gain", live=True),
        Param("output_limit_V", "V", 0.01, 5.0, 2.0, "|u| limit beyond the dead band"),
    )

    def __init__(self, values, calibration):
        super().__init__(values, calibration)
        c = self.calibration
        self.period_s = c["period_s"]
        self.lift_open_V, self.lower_open_V = c["lift_open_V"], c["lower_open_V"]
        self.neutral_V, self.min_V, self.max_V = c["valve_neutral_V"], c["valve_min_V"], c["valve_max_V"]
        self.zero_band_V = c["zero_band_V"]
        limit = self.values["output_limit_V"]
        # The command range the valve can deliver (detail::command_range).
        self.u_max_V = min(self.max_V - self.lift_open_V, limit)
        self.u_min_V = max(self.min_V - self.lower_open_V, -limit)
        self.reset()

    def reset(self):
        self.integral_V = 0.0
        self.previous_error = 0.0
        self.has_previous = False

    def _stage(self, u_V):
        if not math.isfinite(u_V) or abs(u_V) <= self.zero_band_V:
            return self.neutral_V
        v = self.lift_open_V + u_V if u_V > 0.0 else self.lower_open_V + u_V
        return min(max(v, self.min_V), self.max_V)

    def step(self, inputs):
        e = inputs.slip - inputs.target_slip
        if not math.isfinite(e):
            return self.neutral_V
        kp, ki, kd = self.values["kp"], self.values["ki"], self.values["kd"]
        de_dt = (e - self.previous_error) / self.period_s if self.has_previous else 0.0
        p_V, d_V = kp * e, kd * de_dt
        increment_V = ki * e * self.period_s
        trial_integral_V = self.integral_V + increment_V
        trial_u_V = p_V + trial_integral_V + d_V
        winds_up = (trial_u_V > self.u_max_V and increment_V > 0.0) or (trial_u_V < self.u_min_V and increment_V < 0.0)
        if not winds_up:
            self.integral_V = min(max(trial_integral_V, self.u_min_V), self.u_max_V)
        u_V = min(max(p_V + self.integral_V + d_V, self.u_min_V), self.u_max_V)
        self.previous_error = e
        self.has_previous = True
        return self._stage(u_V)
