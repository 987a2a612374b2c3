"""Evaluates two policies on the TractorSlip-v0 environment over seeds: a random policy and the
PID (tractor_slip_hil.PythonPid, the built-in PID ported to Python) acting as a policy. No
learning library needed: a learned policy plugs in the same way (obs -> volts).

    python examples/python/evaluate_policies.py [--seeds 5] [--scenario paper_a_soil_pulse_30s]
"""

import argparse
import statistics

import gymnasium as gym
import numpy as np

import tractor_slip_hil as tsh
from tractor_slip_hil.env import OBSERVATION_FIELDS


class PidPolicy:
    """The PID as a policy: the controller's inputs rebuilt from the observation."""

    def __init__(self, calibration):
        values = {p.name: p.default for p in tsh.PythonPid.params}
        self.pid = tsh.PythonPid(values, calibration)

    def __call__(self, obs, info):
        if info.get("controller_reset"):
            self.pid.reset()
        inputs = dict(zip(OBSERVATION_FIELDS, (float(x) for x in obs)))
        return np.array([self.pid.step(argparse.Namespace(**inputs))], dtype=np.float32)


def episode(env, policy, seed):
    obs, info = env.reset(seed=seed)
    total, steps, errors = 0.0, 0, []
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs, info))
        total += reward
        steps += 1
        errors.append(abs(float(obs[0]) - float(obs[1])))
        if terminated or truncated:
            return total, steps, statistics.fmean(errors), terminated


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--scenario", default="paper_a_soil_pulse_30s")
    ap.add_argument("--profile", default="bench")
    a = ap.parse_args()
    if a.seeds < 1:
        ap.error("--seeds must be >= 1")
    env = gym.make("TractorSlip-v0", scenario=a.scenario, profile=a.profile)
    random_policy_rng = np.random.default_rng(0)
    policies = {
        "random": lambda obs, info: random_policy_rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32),
        "pid": PidPolicy(env.unwrapped.calibration),
    }
    print(f"{a.scenario} on profile {a.profile}, seeds 1..{a.seeds}")
    print(f"{'policy':8} {'return':>12} {'(sd)':>9} {'mean |e|':>9} {'steps':>6} {'terminated':>10}")
    for name, policy in policies.items():
        results = [episode(env, policy, seed) for seed in range(1, a.seeds + 1)]
        returns = [r[0] for r in results]
        sd = statistics.stdev(returns) if len(returns) > 1 else 0.0
        print(f"{name:8} {statistics.fmean(returns):12.1f} {sd:9.1f} {statistics.fmean(r[2] for r in results):9.4f} "
              f"{results[0][1]:6d} {sum(r[3] for r in results):10d}")


if __name__ == "__main__":
    main()
