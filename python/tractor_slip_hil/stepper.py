"""The step API: the bench at the control period, driven by the caller (tools/stepper.hpp)."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from .bench import _profile, _scenario, load_ecu, load_plant


class Stepper:
    """The offline closed loop of `hil offline`, paused where the ECU calls its controller.

    reset(seed) and step(valve_V) return what a controller's step() gets (the decoded sensor
    signals after the bench's sensors, latency, CAN codec and the ECU's input processing), as a
    float64 array in INPUT_FIELDS order, or None when the run has ended. Between two steps the
    ECU may have skipped its controller (Init, its safe state): `periods` says how many control
    periods the last step covered, `controller_reset` whether the ECU reset its controller.
    truth() is the plant's record of the period the last voltage acted in (PLANT_FIELDS order).
    The same seed gives the same series as `hil offline` with the same controller's outputs."""

    INPUT_FIELDS = _core.INPUT_FIELDS
    PLANT_FIELDS = _core.PLANT_FIELDS

    def __init__(self, scenario: Any = "paper_a_soil_pulse_30s", *, profile: Any = "bench", plant: Any = None,
                 ecu: Any = None):
        plant_cfg = plant if isinstance(plant, _core.PlantConfig) else load_plant(plant)
        ecu_cfg = ecu if isinstance(ecu, _core.EcuConfig) else load_ecu(ecu)
        self.scenario = _scenario(scenario)
        self.profile = _profile(profile)
        self._s = _core.Stepper(plant_cfg, ecu_cfg, self.scenario, self.profile)
        self.calibration: dict[str, float] = self._s.calibration()

    def reset(self, seed: int = 1) -> np.ndarray | None:
        return self._s.reset(int(seed))

    def step(self, valve_V: float) -> np.ndarray | None:
        return self._s.step(float(valve_V))

    def step_into(self, valve_V: float, out: np.ndarray) -> bool:
        """step() into a preallocated float64 array (no allocation per step); False when the run ended."""
        return self._s.step_into(float(valve_V), out)

    @property
    def pending(self) -> bool:
        return self._s.pending

    @property
    def periods(self) -> int:
        return self._s.periods

    @property
    def controller_reset(self) -> bool:
        return self._s.controller_reset

    def truth(self) -> np.ndarray | None:
        return self._s.truth()

    def result(self):
        """After the run ended: its metrics and plant records (a bench.Run; the ECU's are not kept here)."""
        from .bench import Run

        d = self._s.result()
        return None if d is None else Run._from(d)
