#!/usr/bin/env python3
"""The controller SDK as an outside developer gets it: installed, moved, used out of tree.

usage: test_sdk.py HIL SOURCE_DIR BUILD_DIR WORK_DIR

1. `cmake --install BUILD_DIR --component hil_controller_sdk` into a prefix whose path has spaces,
   then the prefix is moved elsewhere (another spaced path): the install must be relocatable, so
   no installed file may contain the first prefix (nor the source or build tree).
2. Each example of examples/controllers/ is configured and built from a clean folder against the
   moved prefix only (find_package(HilControllerSdk), warnings as errors), and pi.c once more with
   a bare `cc $(pkg-config --cflags hil-controller-sdk) -shared -fPIC`. A plugin exports exactly the
   ABI's two entry points. A request for SDK version 1.0 must be refused (SameMajorVersion).
   examples/controllers/builtins (the bench's own three controllers from its sources) is built the
   same way.
3. test/sdk/plugin_probe.c, compiled against the moved prefix, loads every plugin as the bench does
   and checks the ABI contract without the bench (descriptors, create's errors, reset, a toy loop;
   --strict for the examples' own conventions).
4. Each example plugin (and the C++ library's second descriptor through plugin:PATH#NAME) runs
   paper experiment (a) through `hil offline --json`: its MAD must be finite and below 0.05; and
   the fault cases of FAULT_CASES through `hil test --controller plugin:PATH`, which must pass.
5. The out-of-tree hil_builtins.so gives, for each built-in, the built-in's `hil offline --json`
   and its CSV byte for byte: the installed SDK carries everything a controller needs.

Every failure prints what was run and what came out, and exits 1. WORK_DIR is wiped at the start
(only if it is empty or was made by this test).
"""
from __future__ import annotations

import json
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

SCENARIO = "config/scenarios/paper_a_soil_pulse_50s.toml"
# Fault cases run with every plugin. Most of the catalogue (test/hil/faults/) bounds the slip for
# the SMC's tuning (the built-in PID and fuzzy PID fail those bounds too); kill_ecud is the one whose
# assertions hold for any controller (the plant's command timeout forces the valve neutral when
# the ECU dies). plugin_safe_state.toml, beside this script, takes a plugin through the ECU's safe
# state and back (sensor timeout, reset(), Run again, never Safe again) with bounds any controller
# that keeps the contract meets.
FAULT_CASES = ["test/hil/faults/kill_ecud.toml", "test/sdk/plugin_safe_state.toml"]
MAD_LIMIT = 0.05
SDK_COMPONENT = "hil_controller_sdk"
WORK_MARKER = ".hil_sdk_test_work"
# (example folder, plugin file, its descriptors' names: the first is the default of plugin:PATH)
EXAMPLES = [
    ("pi_c", "pi_c.so", ["pi-c"]),
    ("gain_scheduled_cpp", "gain_scheduled.so", ["gain-scheduled", "gain-scheduled-pid"]),
]
ENTRY_POINTS = {"hil_controller_abi_version", "hil_controller_get"}
BUILTINS = ["smc", "fuzzy-pid", "pid"]  # the descriptors of examples/controllers/builtins


class Failure(Exception):
    pass


def log(msg: str) -> None:
    print(msg, flush=True)


def run(cmd: list[str], *, env: dict[str, str] | None = None, cwd: Path | None = None,
        expect_ok: bool = True) -> subprocess.CompletedProcess[str]:
    """Runs cmd; on an unexpected exit status raises Failure with the command and its output."""
    shown = " ".join(shlex.quote(str(c)) for c in cmd)
    log(f"$ {shown}")
    t0 = time.monotonic()
    p = subprocess.run([str(c) for c in cmd], env=env, cwd=cwd, text=True, stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, check=False)
    dt = time.monotonic() - t0
    if expect_ok and p.returncode != 0:
        raise Failure(f"exit {p.returncode} after {dt:.1f} s: {shown}\n--- stdout\n{p.stdout}\n--- stderr\n{p.stderr}")
    if not expect_ok and p.returncode == 0:
        raise Failure(f"succeeded but must fail: {shown}\n--- stdout\n{p.stdout}\n--- stderr\n{p.stderr}")
    return p


def tool(name: str, env_var: str | None = None) -> str:
    path = os.environ.get(env_var) if env_var else None
    path = path or shutil.which(name)
    if not path:
        raise Failure(f"'{name}' not found on PATH (scripts/setup.sh installs it)")
    return path


def clean_env(**extra: str) -> dict[str, str]:
    """The environment of an outside developer: nothing of ours on the search paths, and no
    CFLAGS & co., so that the CMake and the pkg-config build of pi.c compile alike (same run)."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("CMAKE_PREFIX_PATH", "PKG_CONFIG_PATH", "CPATH", "C_INCLUDE_PATH",
                        "CPLUS_INCLUDE_PATH", "HilControllerSdk_DIR", "HilControllerSdk_ROOT",
                        "CFLAGS", "CXXFLAGS", "CPPFLAGS", "LDFLAGS", "CMAKE_BUILD_TYPE")}
    env.update(extra)
    return env


def prepare_work_dir(work: Path) -> None:
    if work.exists():
        if any(work.iterdir()) and not (work / WORK_MARKER).exists():
            raise Failure(f"{work} exists and was not made by this test (no {WORK_MARKER}): not wiping it")
        shutil.rmtree(work)
    work.mkdir(parents=True)
    (work / WORK_MARKER).write_text("made by test/sdk/test_sdk.py; wiped at its next run\n")


def project_version(source: Path) -> str:
    text = (source / "CMakeLists.txt").read_text()
    m = re.search(r"project\(\s*\S+\s+VERSION\s+([0-9.]+)", text)
    if not m:
        raise Failure(f"{source / 'CMakeLists.txt'}: no project(... VERSION x.y.z)")
    return m.group(1)


def under(path: Path, root: Path) -> bool:
    try:
        path.resolve().relative_to(root.resolve())
        return True
    except ValueError:
        return False


def install_and_move(cmake: str, source: Path, build: Path, work: Path) -> Path:
    if not (build / "sdk" / "cmake_install.cmake").exists():
        raise Failure(f"{build}/sdk/cmake_install.cmake is missing: the build tree does not have the SDK "
                      f"(add_subdirectory(sdk) in the root CMakeLists.txt, then re-run cmake {build})")
    first = work / "sdk prefix with space" / "first"
    run([cmake, "--install", build, "--prefix", first, "--component", SDK_COMPONENT])

    header = first / "include" / "hil" / "controller_abi.h"
    if not header.is_file():
        raise Failure(f"the install has no {header}")
    if header.read_bytes() != (source / "sdk" / "include" / "hil" / "controller_abi.h").read_bytes():
        raise Failure(f"{header} differs from sdk/include/hil/controller_abi.h")
    for name in ("HilControllerSdkConfig.cmake", "HilControllerSdkConfigVersion.cmake",
                 "HilControllerSdkTargets.cmake", "HilControllerSdkFunctions.cmake"):
        if not list(first.glob(f"lib*/cmake/HilControllerSdk/{name}")):
            raise Failure(f"the install has no lib/cmake/HilControllerSdk/{name}")
    if not list(first.glob("lib*/pkgconfig/hil-controller-sdk.pc")):
        raise Failure("the install has no lib/pkgconfig/hil-controller-sdk.pc")

    first_resolved = first.resolve()  # the same place without symlinks, as a tool may have written it
    moved = work / "relocated sdk" / "second home"
    moved.parent.mkdir(parents=True)
    shutil.move(str(first), str(moved))
    if first.exists():
        raise Failure(f"{first} still exists after the move")

    # No installed file may name where it was installed (it would break once moved) or where it was
    # built from (it would break on any other machine).
    needles = {str(first): "the install prefix", str(first_resolved): "the install prefix",
               str(source.resolve()): "the source tree", str(build.resolve()): "the build tree"}
    files = [p for p in moved.rglob("*") if p.is_file()]
    log(f"installed and moved to {moved}: {len(files)} files")
    for f in files:
        data = f.read_bytes()
        for needle, what in needles.items():
            if needle.encode() in data:
                raise Failure(f"{f} contains {what} ({needle}): the install is not relocatable")
        log(f"  {f.relative_to(moved)}")
    return moved


def exported_symbols(nm: str, library: Path) -> set[str]:
    out = run([nm, "-D", "--defined-only", library]).stdout
    return {line.split()[-1] for line in out.splitlines() if len(line.split()) >= 3}


def check_exports(nm: str, library: Path) -> None:
    symbols = exported_symbols(nm, library)
    if symbols != ENTRY_POINTS:
        raise Failure(f"{library} exports {sorted(symbols)}; a plugin must export exactly {sorted(ENTRY_POINTS)}")


def build_example(cmake: str, nm: str, source: Path, prefix: Path, work: Path, folder: str, plugin: str,
                  extra: list[str]) -> Path:
    """One folder of examples/controllers/, configured and built from scratch against `prefix`."""
    env = clean_env()
    build = work / f"build {folder}"  # a space here too: the SDK's link options must quote it
    run([cmake, "-S", source / "examples" / "controllers" / folder, "-B", build, "-G", "Ninja",
         f"-DCMAKE_PREFIX_PATH={prefix}", "-DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF", *extra], env=env)
    cache = (build / "CMakeCache.txt").read_text()
    m = re.search(r"^HilControllerSdk_DIR:PATH=(.*)$", cache, re.MULTILINE)
    if not m or not under(Path(m.group(1)), prefix):
        raise Failure(f"{folder}: HilControllerSdk was not found in {prefix} "
                      f"(HilControllerSdk_DIR = {m.group(1) if m else 'unset'})")
    run([cmake, "--build", build], env=env)
    library = build / plugin
    if not library.is_file():
        raise Failure(f"{folder}: {library} was not built (hil_add_controller must name it <target>.so)")
    check_exports(nm, library)
    return library


def build_examples(cmake: str, nm: str, source: Path, prefix: Path, work: Path) -> dict[str, Path]:
    libraries = {}
    for folder, plugin, _ in EXAMPLES:
        libraries[folder] = build_example(cmake, nm, source, prefix, work, folder, plugin,
                                          ["-DCMAKE_COMPILE_WARNING_AS_ERROR=ON"])
    # The bench's own controllers, from its sources (its CMake project names them).
    libraries["builtins"] = build_example(cmake, nm, source, prefix, work, "builtins", "hil_builtins.so",
                                          [f"-DHIL_SOURCE_DIR={source}"])

    # SameMajorVersion: an SDK 0.x must not satisfy a request for 1.0.
    probe_src = work / "version probe"
    probe_src.mkdir()
    (probe_src / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.25)\nproject(version_probe LANGUAGES NONE)\n"
        "find_package(HilControllerSdk 1.0 REQUIRED)\n")
    p = run([cmake, "-S", probe_src, "-B", work / "version probe build", f"-DCMAKE_PREFIX_PATH={prefix}",
             "-DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF"], env=clean_env(), expect_ok=False)
    if "HilControllerSdk" not in p.stderr:
        raise Failure(f"the refusal of version 1.0 does not name the package:\n{p.stderr}")
    log("  find_package(HilControllerSdk 1.0) is refused, as it must be")
    return libraries


def pkg_config_builds(source: Path, prefix: Path, work: Path, version: str) -> tuple[Path, Path]:
    """pi.c with nothing but pkg-config and the C compiler; and the probe the same way."""
    pkg_config = tool("pkg-config")
    cc = tool("cc", "CC")
    pc_dirs = list(prefix.glob("lib*/pkgconfig"))
    env = clean_env(PKG_CONFIG_PATH=os.pathsep.join(str(d) for d in pc_dirs))
    got = run([pkg_config, "--modversion", "hil-controller-sdk"], env=env).stdout.strip()
    if got != version:
        raise Failure(f"pkg-config says version {got}, the project is {version}")
    cflags = shlex.split(run([pkg_config, "--cflags", "hil-controller-sdk"], env=env).stdout)
    includes = [Path(f[2:]) for f in cflags if f.startswith("-I")]
    if not includes or not all(under(i, prefix) for i in includes):
        raise Failure(f"pkg-config's include dirs {includes} are not inside the moved prefix {prefix}")
    out = work / "pkg-config build"
    out.mkdir()
    warnings = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]
    pi = out / "pi_c.so"
    run([cc, *warnings, *cflags, "-shared", "-fPIC", "-fvisibility=hidden",
         source / "examples" / "controllers" / "pi_c" / "pi.c", "-o", pi], env=env)
    probe = out / "plugin_probe"
    run([cc, *warnings, "-D_POSIX_C_SOURCE=200809L", *cflags, source / "test" / "sdk" / "plugin_probe.c",
         "-o", probe, "-ldl", "-lm"], env=env)
    return pi, probe


def same_as_builtin(hil: Path, source: Path, library: Path, name: str, work: Path) -> None:
    """The built-in `name` and the same code from the out-of-tree library: the same run, byte for byte."""
    out = {}
    for label, spec in (("built-in", name), ("plugin", f"plugin:{library}#{name}")):
        csv = work / f"{name} {label}.csv"
        p = run([hil, "offline", "--scenario", source / SCENARIO, "--controller", spec, "--json", "--csv", csv],
                cwd=work)
        out[label] = (p.stdout, csv.read_bytes())
    if out["built-in"][0] != out["plugin"][0]:
        raise Failure(f"{name}: hil offline --json differs between the built-in and {library}:\n"
                      f"built-in {out['built-in'][0]}\nplugin   {out['plugin'][0]}")
    if out["built-in"][1] != out["plugin"][1]:
        raise Failure(f"{name}: the CSV series differs between the built-in and {library} "
                      f"({work / (name + ' built-in.csv')} vs {work / (name + ' plugin.csv')})")
    log(f"  {name}: the built-in and {library.name}#{name} give the same JSON and CSV byte for byte")


def offline(hil: Path, source: Path, spec: str, name: str, work: Path) -> dict:
    p = run([hil, "offline", "--scenario", source / SCENARIO, "--controller", spec, "--json"], cwd=work)
    try:
        metrics = json.loads(p.stdout)
    except json.JSONDecodeError as e:
        raise Failure(f"hil offline --json with {spec} printed no JSON ({e}):\n{p.stdout}\n{p.stderr}") from e
    for key in ("mad", "controller", "scenario", "variance", "max_dev"):
        if key not in metrics:
            raise Failure(f"hil offline --json with {spec}: no key '{key}' in {sorted(metrics)}")
    controller = str(metrics["controller"])
    if name not in controller:
        raise Failure(f"hil offline with {spec} reports controller '{controller}', expected the descriptor {name}")
    mad = metrics["mad"]
    if not isinstance(mad, (int, float)) or not math.isfinite(mad) or mad >= MAD_LIMIT:
        raise Failure(f"hil offline with {spec}: MAD {mad}, must be finite and < {MAD_LIMIT}")
    return metrics


def main() -> int:
    if len(sys.argv) != 5:
        print(__doc__, file=sys.stderr)
        return 2
    hil, source, build, work = (Path(a).absolute() for a in sys.argv[1:])
    try:
        if not os.access(hil, os.X_OK):
            raise Failure(f"{hil}: not an executable (the hil binary)")
        cmake = tool("cmake", "HIL_CMAKE")
        tool("ninja")
        nm = tool("nm")
        version = project_version(source)
        prepare_work_dir(work)

        log("== install the SDK and move it")
        prefix = install_and_move(cmake, source, build, work)

        log("== build the examples against the moved SDK")
        libraries = build_examples(cmake, nm, source, prefix, work)
        pkg_pi, probe = pkg_config_builds(source, prefix, work, version)
        check_exports(nm, pkg_pi)

        log("== the ABI contract, without the bench (plugin_probe)")
        for folder, _, _ in EXAMPLES:
            log(run([probe, "--strict", libraries[folder]]).stdout.rstrip())
        log(run([probe, "--strict", pkg_pi]).stdout.rstrip())
        log(run([probe, libraries["builtins"]]).stdout.rstrip())

        log(f"== the built-ins from examples/controllers/builtins against the built-ins, {SCENARIO}")
        for name in BUILTINS:
            same_as_builtin(hil, source, libraries["builtins"], name, work)

        log(f"== {SCENARIO} through hil offline")
        runs = []
        for folder, _, names in EXAMPLES:
            library = libraries[folder]
            runs.append((f"plugin:{library}", names[0]))
            for name in names[1:]:
                runs.append((f"plugin:{library}#{name}", name))
        runs.append((f"plugin:{pkg_pi}", "pi-c"))
        results = {}
        for spec, name in runs:
            results[spec] = offline(hil, source, spec, name, work)
        # The C and the pkg-config build of pi.c are the same law: the same run, number for number.
        first_pi = results[f"plugin:{libraries['pi_c']}"]
        if results[f"plugin:{pkg_pi}"]["mad"] != first_pi["mad"]:
            raise Failure(f"pi.c built by CMake and by pkg-config + cc give MAD {first_pi['mad']} and "
                          f"{results[f'plugin:{pkg_pi}']['mad']}")
        # The first descriptor and the one chosen by #NAME are two different laws.
        gs = libraries["gain_scheduled_cpp"]
        if results[f"plugin:{gs}"]["mad"] == results[f"plugin:{gs}#gain-scheduled-pid"]["mad"]:
            raise Failure("plugin:PATH and plugin:PATH#gain-scheduled-pid gave the same run: #NAME was not used")

        log(f"== {', '.join(FAULT_CASES)} through hil test")
        faults_dir = work / "fault runs"  # hil test writes its test-results/ here
        faults_dir.mkdir()
        for spec, _ in runs[:-1]:
            p = run([hil, "test", *(source / c for c in FAULT_CASES), "--mode", "offline", "--controller", spec],
                    cwd=faults_dir)
            log(p.stdout.rstrip())

        log("== the C example scored by the benchmark (hil score, 2 seeds of the test split)")
        out = work / "score of pi c"
        p = run([hil, "score", "--controller", f"plugin:{libraries['pi_c']}", "--seeds", "2", "--out", str(out),
                 "--progress", "none", "--json"])
        score = json.loads(p.stdout)
        labels = [r["label"] for r in score["rows"]]
        if labels != ["reference_smc", "pi_c"] or not score["rows"][1]["plugin"]:
            raise Failure(f"hil score: rows {labels}, expected the reference and the plugin pi_c")
        pi_score = score["overall"]["pi_c"]["score"]
        if not (isinstance(pi_score, float) and 0 < pi_score < 1000 and pi_score != 100.0):
            raise Failure(f"hil score: the plugin's overall score is {pi_score}")
        log(f"  pi_c overall {pi_score:.1f} against the reference's 100 (score.json in {out})")

        log("== results")
        for spec, m in results.items():
            log(f"  MAD {m['mad']:.5f}  variance {m['variance']:.3g}  max dev {m['max_dev']:.4f}  "
                f"controller {m['controller']}  ({spec})")
    except Failure as e:
        print(f"FAIL: {e}", file=sys.stderr, flush=True)
        return 1
    log("PASS sdk_out_of_tree")
    return 0


if __name__ == "__main__":
    sys.exit(main())
