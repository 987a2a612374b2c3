"""The Python package against the bench it wraps: the same metrics as `hil offline --json`, the
checked readers' errors as exceptions, Python controllers where C++ ones run, the step API's
series and the Gymnasium environment's contract."""

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import tractor_slip_hil as tsh

SCENARIO = "paper_a_soil_pulse_50s"  # the paper's experiment (a)


def hil_offline_json(hil_bin, repo, controller, profile, seed, scenario=SCENARIO):
    out = subprocess.run(
        [hil_bin, "offline", "--scenario", str(repo / "config" / "scenarios" / f"{scenario}.toml"),
         "--controller", controller, "--profile", profile, "--seed", str(seed), "--json"],
        check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


@pytest.mark.parametrize("controller,profile,seed", [("smc", "bench", 1), ("fuzzy-pid", "ideal", 3), ("pid", "bench", 7)])
def test_one_call_gives_the_metrics_of_hil_offline(hil_bin, repo, controller, profile, seed):
    run = tsh.run(SCENARIO, controller, profile=profile, seed=seed)
    assert run.metrics == hil_offline_json(hil_bin, repo, controller, profile, seed)


def test_a_run_has_every_record_as_numpy_arrays():
    run = tsh.run("paper_a_soil_pulse_30s", "smc", profile="bench", seed=2)
    assert set(run.plant) == set(tsh.PLANT_FIELDS) and set(run.ecu) == set(tsh.ECU_FIELDS)
    assert run.plant["slip"].shape == (3000,) and run.plant["slip"].dtype == np.float64
    assert len(run.ecu["valve_V"]) >= 3000
    assert np.all(np.diff(run.plant["t_s"]) > 0)
    kinds = [e["kind"] for e in run.events]
    assert kinds[0] == 1 and kinds[-1] == 5 and 2 in kinds  # start, a soil edge, end
    assert run.info["seed"] == 2 and run.info["failed_ticks"] == 0


def test_the_same_seed_gives_the_same_run_and_another_seed_another():
    a = tsh.run("paper_a_soil_pulse_30s", "smc", seed=4)
    b = tsh.run("paper_a_soil_pulse_30s", "smc", seed=4)
    c = tsh.run("paper_a_soil_pulse_30s", "smc", seed=5)
    assert np.array_equal(a.plant["slip"], b.plant["slip"])
    assert not np.array_equal(a.plant["slip"], c.plant["slip"])


def test_a_bad_scenario_raises_naming_the_file_and_key(tmp_path):
    bad = tmp_path / "my scenario's \"file\".toml"
    good = (tsh.config_dir() / "scenarios" / "soil_step.toml").read_text()
    bad.write_text(good.replace("value = 0.2", "valu = 0.2"))
    with pytest.raises(tsh.ConfigError) as e:
        tsh.load_scenario(bad)
    assert str(bad) in str(e.value) and "[target_slip] value: missing key" in str(e.value)
    with pytest.raises(ValueError):  # ConfigError is a ValueError
        tsh.run(bad)
    with pytest.raises(tsh.ConfigError, match="no such file"):
        tsh.load_scenario(tmp_path / "missing.toml")
    with pytest.raises(tsh.ConfigError, match="valve_neutral_V|neutral"):
        tsh.load_plant(write(tmp_path, "plant.toml", (tsh.config_dir() / "plant.toml").read_text().replace(
            "neutral_V = 2.8", "neutral_V = -2.8")))
    with pytest.raises(tsh.ConfigError, match="unknown controller"):
        tsh.run("paper_a_soil_pulse_30s", "no-such-law")
    # The interpreter is alive and the bench still runs.
    assert tsh.run("paper_a_soil_pulse_30s", "pid").metrics["mad"] > 0


def write(folder, name, text):
    p = folder / name
    p.write_text(text)
    return p


def test_the_python_pid_follows_the_built_in_pid():
    """Single-precision firmware against float64: identical frames on the ideal bench; on the
    realistic bench the two drift apart from the first 1 mV quantization step that rounds the
    other way (docs/python.md)."""
    for profile, max_slip, max_mad in (("ideal", 0.0, 0.0), ("bench", 2e-3, 2e-4)):
        c = tsh.run(SCENARIO, "pid", profile=profile, seed=1)
        p = tsh.run(SCENARIO, tsh.PythonPid, profile=profile, seed=1)
        assert p.info["controller"] == "python-pid" and p.info["ecu_controller_faults"] == 0
        slip = np.abs(c.plant["slip"] - p.plant["slip"]).max()
        assert slip <= max_slip, (profile, slip)
        assert abs(c.metrics["mad"] - p.metrics["mad"]) <= max_mad
        # The ECU's own outputs before the CAN frame: float32 against float64 rounding.
        if profile == "ideal":
            assert np.abs(c.ecu["valve_V"] - p.ecu["valve_V"]).max() < 1e-5


class Saturating(tsh.Controller):
    name = "test-saturating"
    params = (tsh.Param("level_V", "V", 0.0, 5.0, 3.9, "the voltage it holds"),)

    def step(self, inputs):
        return self.values["level_V"]


class Raising(tsh.Controller):
    name = "test-raising"

    def step(self, inputs):
        if inputs.time_s > 2.0:
            raise ZeroDivisionError("a bug at 2 s")
        return self.calibration["valve_neutral_V"]


def test_a_python_controller_runs_where_a_cpp_one_does_and_its_errors_are_loud():
    r = tsh.run("paper_a_soil_pulse_30s", Saturating, profile="ideal")
    assert r.info["controller"] == "test-saturating"
    # Its parameter comes from ecu.toml's section, a sweep's grid or overrides, range-checked.
    r2 = tsh.run("paper_a_soil_pulse_30s", Saturating, profile="ideal",
                 ecu=tsh.load_ecu(overrides={"test_saturating.level_V": 2.8}))
    assert r2.plant["depth_m"][-1] != r.plant["depth_m"][-1]
    with pytest.raises(tsh.ConfigError):
        tsh.run("paper_a_soil_pulse_30s", Saturating, ecu=tsh.load_ecu(overrides={"test_saturating.level_V": 9.0}))
    with pytest.raises(tsh.ControllerError, match="test-raising.step.. at t = 2.0") as e:
        tsh.run("paper_a_soil_pulse_30s", Raising)
    assert isinstance(e.value.__cause__, ZeroDivisionError)
    with pytest.raises(TypeError):
        tsh.run("paper_a_soil_pulse_30s", object)


def test_a_batch_with_a_python_row_runs_on_the_pool_and_resumes(tmp_path):
    kw = dict(rows={"pid": "pid", "py_pid": tsh.PythonPid}, seeds=2, dir=tmp_path / "batch", jobs=2)
    first = tsh.run_batch(["paper_a_soil_pulse_30s"], **kw)
    assert first["failures"] == [] and first["ran"] == 4 and first["reused"] == 0
    assert "py_pid" in first["table"] and "pid" in first["table"]
    again = tsh.run_batch(["paper_a_soil_pulse_30s"], **kw)
    assert again["reused"] == 4 and again["ran"] == 0 and again["table"] == first["table"]
    # A Python row that raises fails its runs, naming the exception (nothing is committed).
    bad = tsh.run_batch(["paper_a_soil_pulse_30s"], rows={"raising": Raising}, seeds=1, dir=tmp_path / "bad", jobs=1)
    assert len(bad["failures"]) == 1 and "ZeroDivisionError: a bug at 2 s" in bad["failures"][0], bad["failures"]
    assert "table" not in bad
    # The row's means are those of the single runs.
    mads = [tsh.run("paper_a_soil_pulse_30s", tsh.PythonPid, seed=s).metrics["mad"] for s in (1, 2)]
    assert f"{sum(mads) / 2:.4f}" in first["table"]


def test_ctrl_c_stops_a_batch_as_keyboardinterrupt_and_the_same_call_resumes(tmp_path):
    script = tmp_path / "interrupt.py"
    script.write_text(textwrap.dedent(f"""
        import glob, os, signal, threading, time
        import tractor_slip_hil as tsh
        kw = dict(rows={{"pid": "pid"}}, seeds=40, jobs=2, dir={str(tmp_path / "b")!r})

        def interrupt_after_two_runs():  # Ctrl-C once two runs are committed, whatever the speed
            while len(glob.glob(os.path.join(kw["dir"], "runs", "*", "result.json"))) < 2:
                time.sleep(0.01)
            os.kill(os.getpid(), signal.SIGINT)

        threading.Thread(target=interrupt_after_two_runs, daemon=True).start()
        try:
            tsh.run_batch(["paper_a_soil_pulse_50s"], **kw)
            raise SystemExit("not interrupted")
        except KeyboardInterrupt as e:
            print("interrupted:", e)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # Python's again
        run = tsh.run("paper_a_soil_pulse_30s", "pid")  # the stop is not carried into the next run
        assert len(run.plant["t_s"]) == 3000, len(run.plant["t_s"])
        out = tsh.run_batch(["paper_a_soil_pulse_50s"], **kw)
        assert out["failures"] == [] and out["reused"] > 0 and out["reused"] + out["ran"] == 40, out
        print("resumed:", out["reused"], "reused,", out["ran"], "ran")
    """))
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "interrupted: the batch in" in r.stdout and "resumed:" in r.stdout


def test_a_python_controller_is_scored_by_the_benchmark_as_a_cpp_one(tmp_path):
    out = tsh.score({"python_pid": tsh.PythonPid, "pid": "pid"}, seeds=1, jobs=2, dir=tmp_path / "score")
    assert out["failures"] == [] and out["ran"] > 0
    rows = {r["label"]: r for r in out["summary"]["rows"]}
    assert rows["python_pid"]["controller"] == "python-pid" and rows["python_pid"]["plugin"]
    assert rows["python_pid"]["library_fingerprint"]  # the Python module's source, fingerprinted
    assert (tmp_path / "score" / "score.json").is_file()
    assert "| python_pid |" in out["table"] and "| pid |" in out["table"]
    overall = out["summary"]["overall"]
    assert abs(overall["python_pid"]["score"] - overall["pid"]["score"]) < 1.0  # the same law


def test_the_stepper_driven_by_a_controller_is_that_controllers_offline_run():
    stepper = tsh.Stepper(SCENARIO, profile="bench")
    pid = tsh.PythonPid({p.name: p.default for p in tsh.PythonPid.params}, stepper.calibration)
    fields = tsh.INPUT_FIELDS
    obs = stepper.reset(1)
    steps = 0
    while obs is not None:
        if stepper.controller_reset:
            pid.reset()
        inputs = type("Inputs", (), dict(zip(fields, obs.tolist())))
        obs = stepper.step(pid.step(inputs))
        steps += 1
    offline = tsh.run(SCENARIO, tsh.PythonPid, profile="bench", seed=1)
    assert np.array_equal(stepper.result().plant["slip"], offline.plant["slip"])
    assert np.array_equal(stepper.result().plant["valve_command_V"], offline.plant["valve_command_V"])
    assert steps > 4900
    with pytest.raises(RuntimeError, match="ended"):
        stepper.step(2.8)


def test_the_environment_passes_gymnasiums_checker_and_seeds_as_specified():
    gym = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    env = gym.make("TractorSlip-v0", scenario="paper_a_soil_pulse_30s")
    check_env(env.unwrapped, skip_render_check=True)
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=11)
    c, _ = env.reset(seed=12)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    # bench_seed: the stepper's seed, that of hil offline --seed.
    obs, info = env.reset(options={"bench_seed": 1})
    assert info["bench_seed"] == 1
    assert env.observation_space.contains(obs)
    steps, total = 0, 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.array([2.8], dtype=np.float32))
        steps, total = steps + 1, total + reward
        if terminated or truncated:
            break
    assert truncated and not terminated and 2900 < steps <= 3000 and total < 0
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"sead": 1})
    # A NaN voltage: the ECU's guard trips, its safe state for the rest of the run: terminated,
    # and the periods it did not control cost safe_weight each.
    env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(np.array([np.nan], dtype=np.float32))
    assert terminated and not truncated and reward < -2000 and np.isfinite(reward)


def test_the_examples_of_docs_python_md_run_as_written(repo, tmp_path):
    text = (repo / "docs" / "python.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    assert len(blocks) >= 4
    for i, code in enumerate(blocks):
        script = tmp_path / f"block{i}.py"
        script.write_text(textwrap.dedent(code))
        r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, f"docs/python.md block {i}:\n{code}\n{r.stderr}"


def test_the_example_scripts_run(repo):
    for script, args in (("evaluate_policies.py", ["--seeds", "2"]), ("step_timing.py", ["--repeat", "1"])):
        r = subprocess.run([sys.executable, str(repo / "examples" / "python" / script), *args], capture_output=True,
                           text=True, timeout=600)
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip()
