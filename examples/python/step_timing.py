"""What the Python interface costs, measured here (docs/python.md quotes a run of it):
  - the step API's overhead: the stepper replaying the built-in PID's valve voltages (the same
    run, the same plant work, checked) against the offline run of that PID, per control period;
  - the paper's experiment (a) (50 s) with the Python PID against the built-in PID, wall time.
Medians of --repeat runs, wall time (time.perf_counter), one process.

    python examples/python/step_timing.py [--repeat 5] [--profile bench]
"""

import argparse
import statistics
import time

import numpy as np

import tractor_slip_hil as tsh

SCENARIO = "paper_a_soil_pulse_50s"


def median_wall(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--profile", default="bench")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    if a.repeat < 1:
        ap.error("--repeat must be >= 1")
    plant, ecu = tsh.load_plant(), tsh.load_ecu()
    scenario, profile = tsh.load_scenario(SCENARIO), tsh.load_profile(a.profile)

    # The ECU's records of the reference run: the PID's voltages. The timed runs keep no ECU
    # records (nor does the stepper): the same work on both sides.
    ref = tsh.run(scenario, "pid", profile=profile, seed=a.seed, plant=plant, ecu=ecu)
    t_builtin, _ = median_wall(
        lambda: tsh.run(scenario, "pid", profile=profile, seed=a.seed, plant=plant, ecu=ecu, ecu_records=False), a.repeat)
    periods = len(ref.plant["t_s"])
    # The PID's valve voltage in each ECU period (ECU records are per period, counted from 1).
    voltage = dict(zip(ref.ecu["period"].tolist(), ref.ecu["valve_V"].tolist()))
    stepper = tsh.Stepper(scenario, profile=profile, plant=plant, ecu=ecu)
    period_index = tsh.INPUT_FIELDS.index("period")
    obs = np.empty(len(tsh.INPUT_FIELDS))

    def replay():
        first = stepper.reset(a.seed)
        obs[:] = first
        steps = 0
        while True:
            steps += 1
            if not stepper.step_into(voltage[int(obs[period_index])], obs):
                return steps

    t_replay, steps = median_wall(replay, a.repeat)
    same = np.array_equal(stepper.result().plant["slip"], ref.plant["slip"])
    t_python, py = median_wall(
        lambda: tsh.run(scenario, tsh.PythonPid, profile=profile, seed=a.seed, plant=plant, ecu=ecu, ecu_records=False),
        a.repeat)

    print(f"{SCENARIO}, profile {a.profile}, seed {a.seed}: {periods} control periods, {steps} controller steps; "
          f"medians of {a.repeat}")
    print(f"  built-in PID, offline run            {t_builtin:8.3f} s wall  ({t_builtin / periods * 1e6:6.2f} us per period)")
    print(f"  the stepper replaying its voltages   {t_replay:8.3f} s wall  ({t_replay / periods * 1e6:6.2f} us per period)"
          f"  same series: {same}")
    print(f"  step() overhead beyond the bench's work: {(t_replay - t_builtin) / steps * 1e6:6.2f} us per step")
    print(f"  Python PID (tsh.PythonPid), offline  {t_python:8.3f} s wall  ({(t_python - t_builtin) / steps * 1e6:6.2f} us "
          f"per step more than the built-in); MAD {py.metrics['mad']:.5f} vs {ref.metrics['mad']:.5f}")
    if not same:
        raise SystemExit("step_timing: the replay did not reproduce the run (a bug: report it)")


if __name__ == "__main__":
    main()
