"""TractorSlip-v0: the bench as a Gymnasium environment (gymnasium.Env).

One step is one control period in which the ECU calls its controller: the action is the valve
drive voltage, the observation what the ECU's controller sees (after the bench's sensors,
latency, CAN codec and the ECU's input processing). The plant's truth is in `info`. docs/python.md
gives the spaces, the reward and the episode's ends."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _core
from .stepper import Stepper

# The observation: these of the controller's inputs (INPUT_FIELDS), in this order, float32.
OBSERVATION_FIELDS = (
    "slip",  # 1, computed by the ECU from radar and wheel speed (filtered)
    "target_slip",  # 1
    "ground_speed_mps",  # m/s, radar
    "theoretical_speed_mps",  # m/s, wheel speed x nominal rolling radius
    "depth_m",  # m, estimated from the hitch position
    "stroke_m",  # m, piston stroke
    "pressure_Pa",  # Pa, lift cylinder
    "draft_N",  # N, draft pins
    "drive_force_N",  # N, from the engine torque
)
# Bounds wide enough for every state the bench can reach (a sensor fault included).
_LOW = np.array([-1.0, 0.0, -20.0, -20.0, -1.0, -1.0, -1e6, -1e6, -1e6], dtype=np.float32)
_HIGH = np.array([1.0, 1.0, 20.0, 20.0, 2.0, 1.0, 1e8, 1e6, 1e6], dtype=np.float32)
_INDEX = np.array([_core.INPUT_FIELDS.index(f) for f in OBSERVATION_FIELDS])
_PLANT = {name: i for i, name in enumerate(_core.PLANT_FIELDS)}
_PERIOD = _core.INPUT_FIELDS.index("period")


class TractorSlipEnv(gym.Env):
    """Drive-wheel slip control of the ploughing tractor through its electro-hydraulic hitch.

    scenario, profile: as tractor_slip_hil.run (names in config/ or files; also reset options).
    Reward per step: -(|slip - target| + wear_weight x |dV| + safe_weight x periods the ECU
    did not control), with the ECU's slip, dV the change of the valve voltage [V], and the
    periods skipped in its safe state since the previous step.
    Episode: truncated at the scenario's end; terminated if the ECU's controller guard tripped
    (a NaN voltage: the ECU stays in its safe state)."""

    metadata = {"render_modes": []}

    def __init__(self, scenario: Any = "paper_a_soil_pulse_30s", profile: Any = "bench", wear_weight: float = 0.01,
                 safe_weight: float = 1.0, render_mode: str | None = None):
        super().__init__()
        if render_mode is not None:
            raise ValueError("TractorSlip-v0 has no render modes")
        self.render_mode = render_mode
        self._scenario, self._profile = scenario, profile
        self.wear_weight, self.safe_weight = float(wear_weight), float(safe_weight)
        self._stepper = Stepper(scenario, profile=profile)
        cal = self._stepper.calibration
        self.calibration = cal
        self.action_space = spaces.Box(np.float32(cal["valve_min_V"]), np.float32(cal["valve_max_V"]), shape=(1,),
                                       dtype=np.float32)
        self.observation_space = spaces.Box(_LOW, _HIGH, dtype=np.float32)
        self._obs = np.zeros(len(OBSERVATION_FIELDS), dtype=np.float32)
        self._last_V = cal["valve_neutral_V"]
        self._last_period = 0  # the ECU period of the newest observation

    def _observe(self, raw: np.ndarray) -> np.ndarray:
        self._last_period = int(raw[_PERIOD])
        self._obs = np.clip(raw[_INDEX], _LOW, _HIGH).astype(np.float32)
        return self._obs

    def _info(self) -> dict[str, Any]:
        s = self._stepper
        info: dict[str, Any] = {"periods": s.periods, "controller_reset": s.controller_reset}
        truth = s.truth()
        if truth is not None:
            for k in ("t_s", "slip", "depth_m", "draft_N", "valve_V", "soil_k_N_per_m2", "valve_forced_neutral"):
                info["true_" + k if k in ("slip", "depth_m", "draft_N") else k] = float(truth[_PLANT[k]])
        return info

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        if "scenario" in options or "profile" in options:
            self._scenario = options.pop("scenario", self._scenario)
            self._profile = options.pop("profile", self._profile)
            self._stepper = Stepper(self._scenario, profile=self._profile)
        bench_seed = options.pop("bench_seed", None)
        if options:
            raise ValueError(f"unknown reset options: {sorted(options)} (scenario, profile, bench_seed)")
        if bench_seed is None:
            bench_seed = int(self.np_random.integers(0, 2**31 - 1))
        raw = self._stepper.reset(int(bench_seed))
        if raw is None:
            raise RuntimeError(f"{self._scenario}: the ECU never controlled in this run (no step)")
        self._last_V = self.calibration["valve_neutral_V"]
        info = self._info()
        info["bench_seed"] = int(bench_seed)
        return self._observe(raw), info

    def step(self, action):
        v = float(np.asarray(action, dtype=np.float64).reshape(-1)[0])
        raw = self._stepper.step(v)
        dv = abs(v - self._last_V) if np.isfinite(v) else 0.0  # a NaN is the ECU's fault, not wear
        self._last_V = v if np.isfinite(v) else self._last_V
        if raw is None:  # the scenario's end: the periods after the last step the ECU did not control
            result = self._stepper.result()
            faulted = result is not None and result.info["ecu_controller_faults"] > 0
            periods = len(result.plant["t_s"]) if result is not None else self._last_period
            skipped = max(0, periods - self._last_period)
            reward = -(self.wear_weight * dv + self.safe_weight * skipped)
            return self._obs, reward, faulted, not faulted, self._info()
        obs = self._observe(raw)
        skipped = self._stepper.periods - 1
        error = abs(float(obs[0]) - float(obs[1]))
        reward = -(error + self.wear_weight * dv + self.safe_weight * skipped)
        return obs, reward, False, False, self._info()
