"""Hostile and careless inputs: each ends fast, in bounded memory, with a one-line error (exit code 2) or a
correct result; never a traceback, never silence.

The cases that could take unbounded memory if a guard regressed (alias bombs, huge files) run in a
subprocess under ``RLIMIT_AS``; the rest run in-process through the commands' ``main``.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mdep_env.cli import main as mdep
from mdep_env.scenario import DEFAULTS, SCHEMA, ScenarioError, build_scenario, load_scenario, short_repr

REPO = Path(__file__).resolve().parent.parent
MEMORY_LIMIT_BYTES = 500 * 2**20
CASE_SECONDS = 10.0

# runs commands one after the other in one interpreter under the memory cap; prints, per command, its
# exit code, its stderr and the seconds it took (imports excluded)
_RUNNER = textwrap.dedent(
    """
    import importlib, io, json, resource, sys, time
    resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
    from mdep_env.cli_errors import run_command
    out = []
    for module, args in json.loads(sys.argv[1]):
        main = importlib.import_module(module).main
        sys.stderr = err = io.StringIO()
        t0 = time.perf_counter()
        try:
            rc = run_command(main, "cmd", args)
        except SystemExit as exc:  # argparse's own exit
            rc = exc.code
        except MemoryError:
            rc = "MemoryError"
        out.append((rc, err.getvalue(), time.perf_counter() - t0))
        sys.stderr = sys.__stderr__
    print(json.dumps(out))
    """
).format(limit=MEMORY_LIMIT_BYTES)


def run_limited(cases: list[tuple[str, list[str]]]) -> list[tuple[int, str, float]]:
    """(exit code, stderr, seconds) of each ``module.main(args)``, run in a subprocess under the memory cap."""
    p = subprocess.run(
        [sys.executable, "-c", _RUNNER, json.dumps(cases)],
        capture_output=True,
        text=True,
        timeout=300,  # a hang guard only: each case's own time is measured inside
        env=dict(os.environ, PYTHONPATH=str(REPO)),
        cwd=REPO,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    return [tuple(r) for r in json.loads(p.stdout.splitlines()[-1])]


def assert_one_line_error(err: str, *needles: str) -> None:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], lines[0]


def mdep_rc(capsys, *argv: str) -> tuple[int, str, str]:
    """Exit code, stderr and stdout of ``mdep argv`` run in-process."""
    rc = mdep(list(argv))
    out, err = capsys.readouterr()
    return rc, err, out


def write(tmp_path: Path, text: str, name: str = "s.yaml") -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def bomb_yaml(levels: int = 9, width: int = 9) -> str:
    rows = ["&a0 [" + ", ".join(["lol"] * width) + "]"]
    rows += [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "[" + ", ".join(rows) + "]"


# ---------------------------------------------------------------- memory and time: subprocess, RLIMIT_AS


@pytest.fixture(scope="module")
def limited(tmp_path_factory):
    """The memory-sensitive cases, run once in a capped subprocess: {name: (exit code, stderr, seconds)}."""
    tmp = tmp_path_factory.mktemp("hostile")
    bomb = tmp / "bomb.yaml"
    bomb.write_text(f"sail:\n  mirror: {bomb_yaml()}\n")  # 9**9 = 387 million values expanded
    big = tmp / "big.yaml"
    with open(big, "w") as fh:
        fh.write("sail:\n  mass_kg: 0.01\n")
        fh.write(("# " + "x" * 98 + "\n") * 30_000)  # 3 MB
    design_bomb = tmp / "design_bomb.yaml"
    design_bomb.write_text(f"name: x\nlayers: {bomb_yaml()}\n")
    big_design = tmp / "big_design.yaml"
    big_design.write_text("name: x\n" + ("# " + "x" * 98 + "\n") * 30_000)
    grid_bomb = tmp / "grid_bomb.yaml"
    grid_bomb.write_text(f"scenario: seed\ngrid:\n  launch.q0_m: {bomb_yaml()}\n")
    cases = {
        "design_bomb": ("mdep_env.cli", ["simulate", "--set", f"sail.mirror={design_bomb}"]),
        "big_design": ("mdep_env.cli", ["simulate", "--set", f"ground_mirror.mirror={big_design}"]),
        "grid_bomb": ("mdep_env.cli", ["sweep", str(grid_bomb), "--serial"]),
        "bomb_file": ("mdep_env.cli", ["simulate", str(bomb)]),
        "bomb_set": ("mdep_env.cli", ["simulate", "--set", f"sail.mirror={bomb_yaml()}"]),
        "big_file": ("mdep_env.cli", ["simulate", str(big)]),
        "train_timesteps": ("agents.train", ["--config", "configs/ppo/smoke.yaml", "--n-timesteps", "-5"]),
    }
    results = run_limited(list(cases.values()))
    return {name: (*r, cases[name][1]) for name, r in zip(cases, results, strict=True)}


@pytest.mark.parametrize(
    ("case", "needles"),
    [
        ("design_bomb", ["sail.mirror: ", "design_bomb.yaml:2:", "expands to more than 100000 values"]),
        ("big_design", ["ground_mirror.mirror: ", "big_design.yaml: larger than 1000000 bytes"]),
        ("grid_bomb", ["grid_bomb.yaml:3:", "expands to more than 100000 values"]),
        ("bomb_file", ["bomb.yaml:2:", "expands to more than 100000 values"]),
        ("bomb_set", ["--set sail.mirror:1:", "expands to more than"]),
        ("big_file", ["big.yaml", "larger than 1000000 bytes"]),
        ("train_timesteps", ["--n-timesteps", "-5", "allowed [1,"]),
    ],
)
def test_memory_sensitive_cases_end_fast_in_bounded_memory(limited, case, needles):
    rc, err, took, _ = limited[case]
    assert rc == 2, err
    assert_one_line_error(err, *needles)
    assert took < CASE_SECONDS


def test_make_vec_without_main_guard_says_what_to_add(tmp_path):
    # only the multi-process env (num_workers) starts workers that re-run the script
    script = tmp_path / "noguard.py"
    script.write_text(
        "import gymnasium\nimport mdep_env\nenv = gymnasium.make_vec('MDEP-Seed-v0', num_envs=2, num_workers=2)\n"
    )
    p = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )
    assert p.returncode != 0
    last = p.stderr.strip().splitlines()[-1]
    assert "RuntimeError" in last and 'if __name__ == "__main__":' in last and "line 3" in last, last
    assert "died" not in p.stderr


def test_batched_make_vec_needs_no_main_guard(tmp_path):
    script = tmp_path / "noguard_batched.py"
    script.write_text(
        "import gymnasium\nimport mdep_env\nenv = gymnasium.make_vec('MDEP-Seed-v0', num_envs=2)\n"
        "env.reset(seed=0)\nprint(type(env.unwrapped).__name__)\nenv.close()\n"
    )
    p = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=300,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.strip().splitlines()[-1] == "MDEPBatchedVectorEnv"


@pytest.mark.parametrize(
    ("source", "line", "unguarded"),
    [
        ("import x\nenv = make()\n", 2, True),
        ('import x\nif __name__ == "__main__":\n    env = make()\n', 3, False),
        ('if "__main__" == __name__:\n    main()\n', 2, False),
        ('try:\n    if __name__ == "__main__":\n        main()\nexcept KeyboardInterrupt:\n    pass\n', 3, False),
        ("try:\n    main()\nexcept KeyboardInterrupt:\n    pass\n", 2, True),
        ('if __name__ == "__main__":\n    pass\nelse:\n    main()\n', 4, True),
        ("with ctx():\n    main()\n", 2, True),
    ],
)
def test_main_guard_reading(tmp_path, source, line, unguarded):
    from mdep_env.envs.main_guard import _unguarded_line

    script = tmp_path / "s.py"
    script.write_text(source)
    assert _unguarded_line(str(script), line) is unguarded


# ---------------------------------------------------------------- YAML: one line with file and line, exit 2


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("sail:\n  mass_kg: [1, 2\n", [":3:1:", "expected"]),
        ("sail:\n  mass_kg: !!python/object/apply:os.system ['echo pwned']\n", [":2:12:", "no !!python"]),
        ("sail:\n  mass_kg: 0.1\n  mass_kg: 0.2\n", [":3:3:", "duplicated key 'mass_kg'"]),
        ("sail:\n  mass_kg: 0.1\nlaser: {}\nsail:\n  mass_kg: 0.2\n", [":4:1:", "duplicated key 'sail'"]),
        ("sail:\n  mirror: &a [*a]\n", ["recursive alias"]),
        ("sail:\n  mass_kg: " + "9" * 5000 + "\n", ["4300 digits"]),
        ("sail:\n  mass_kg: heavy\n", [":2:", "sail.mass_kg = 'heavy' must be a number", "(0.0, 1000.0] kg"]),
        ("name: x\nsail:\n  colour: red\n", [":3:", "unknown scenario key 'sail.colour'", "sail.mass_kg"]),
        ("- 1\n- 2\n", ["must be a mapping of sections"]),
        ("\x00\x01", ["unacceptable character"]),
    ],
)
def test_yaml_errors_are_one_line_with_file_and_line(tmp_path, capsys, text, needles):
    path = write(tmp_path, text)
    t0 = time.perf_counter()
    rc, err, _ = mdep_rc(capsys, "simulate", path)
    assert time.perf_counter() - t0 < CASE_SECONDS
    assert rc == 2
    assert_one_line_error(err, path, *needles)


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("name: x\nlayers: [1, 2\n", [":3:1:", "expected"]),
        ("name: x\nname: y\nlayers: []\n", [":2:1:", "duplicated key 'name'"]),
        ("name: x\nlayers: !!python/object/apply:os.system ['echo pwned']\n", [":2:9:", "no !!python"]),
        ("name: x\nlayers: " + "[" * 200 + "]" * 200 + "\n", ["nesting deeper than 64 levels"]),
        ("name: x\nlayers:\n  - {material: unobtainium, thickness_nm: 10}\n",
         ["layers[0]: material = 'unobtainium' is unknown", "SiO2"]),
        ("name: x\nlayers:\n  - {material: SiO2, thickness_nm: -1}\n",
         ["layers[0]: thickness_nm = -1; allowed [0, inf) nm"]),
        ("name: x\nlayers:\n  - {material: [SiO2], thickness_nm: 1}\n", ["layers[0].material = ['SiO2']"]),
        ("name: x\nlayers:\n" + "  - {material: SiO2, thickness_nm: 1}\n" * 1001, ["1001 layers; allowed at most 1000"]),
        ("name: x\ncolour: red\nlayers: []\n", ["unknown keys ['colour']"]),
        ("- 1\n", ["a design must be a mapping"]),
    ],
)
@pytest.mark.parametrize("field", ["sail.mirror", "ground_mirror.mirror"])
def test_mirror_design_file_errors_are_one_line_with_field_and_file(tmp_path, capsys, field, text, needles):
    path = write(tmp_path, text, "design.yaml")
    t0 = time.perf_counter()
    rc, err, _ = mdep_rc(capsys, "simulate", "--set", f"{field}={path}")
    assert time.perf_counter() - t0 < CASE_SECONDS
    assert rc == 2
    assert_one_line_error(err, f"{field}: {path}", *needles)


def test_design_loader_reads_through_the_bounded_loader(tmp_path):
    from mdep_env.optics.stacks import DesignError, load_design
    from mdep_env.yaml_input import YAMLInputError

    with pytest.raises(YAMLInputError, match=r"design\.yaml:2:1: duplicated key 'name'"):
        load_design(write(tmp_path, "name: x\nname: y\nlayers: []\n", "design.yaml"))
    with pytest.raises(DesignError, match=r"does not exist"):
        load_design(str(tmp_path / "nothing.yaml"))
    assert load_design("M_S1").name == "M_S1"


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("scenario: seed\nscenario: seed\ngrid: {}\n", ["grid.yaml:2:1:", "duplicated key 'scenario'"]),
        ("scenario: seed\ngrid: {launch.q0_m: [1e8, 2e8\n", ["grid.yaml:"]),
        ("scenario: s2.yaml\ngrid: {launch.q0_m: [1.0e8]}\n", ["s2.yaml:3:3:", "duplicated key 'mass_kg'"]),
    ],
)
def test_sweep_grid_and_its_scenario_file_are_read_bounded(tmp_path, capsys, text, needles):
    write(tmp_path, "sail:\n  mass_kg: 0.1\n  mass_kg: 0.2\n", "s2.yaml")
    rc, err, _ = mdep_rc(capsys, "sweep", write(tmp_path, text, "grid.yaml"), "--serial")
    assert rc == 2
    assert_one_line_error(err, *needles)


def test_unknown_section_lists_every_section(tmp_path, capsys):
    rc, err, _ = mdep_rc(capsys, "simulate", write(tmp_path, "thermals: {}\n"))
    assert rc == 2
    assert_one_line_error(err, "unknown scenario section 'thermals'")
    for sec in [*SCHEMA, "thermal", "env", "randomization", "name"]:
        assert sec in err


def test_missing_file_and_directory(tmp_path, capsys):
    (tmp_path / "d.yaml").mkdir()
    for target in (str(tmp_path / "nothing.yaml"), str(tmp_path / "d.yaml")):
        rc, err, _ = mdep_rc(capsys, "simulate", target)
        assert rc == 2
        assert_one_line_error(err, "does not exist")


# ---------------------------------------------------------------- --set: nothing silently ignored


@pytest.mark.parametrize(
    ("sets", "needles"),
    [
        (["sail.reflectance=0.5"], ["sail.reflectance = 0.5 has no effect with sail.mirror = 'perfect'"]),
        (["sail.band_lo_ratio=0.3"], ["has no effect with sail.mirror = 'perfect'"]),
        (["sail.mirror=constant", "sail.band_hi_ratio=3"], ["sail.band_hi_ratio", "allowed only with sail.mirror 'band'"]),
        (["ground_mirror.reflectance=0.5"], ["has no effect with ground_mirror.mirror = 'highpass'"]),
        (["ground_mirror.mirror=none", "ground_mirror.cutoff_ratio=0.7"], ["ground_mirror.cutoff_ratio"]),
        (["ground_mirror.mirror=none", "ground_mirror.fill_factor=0.5"], ["ground_mirror.fill_factor"]),
        (["launch.focus_ratio=2"], ["launch.focus_ratio = 2.0 has no effect with model.diffraction = 'gaussian'"]),
        (["thermal.limit_K=-1"], ["thermal.limit_K = -1", "allowed [3.0, 5000.0]"]),
        (["thermal.model=plasma"], ["thermal.model", "allowed 'band', 'grey', 'multilayer'"]),
        (["thermal.colour=1"], ["unknown thermal key(s) ['colour']"]),
        (["env.spectrum_bins=0"], ["env.spectrum_bins = 0 is out of range; allowed [1, 64]"]),
        (["env.colour=1"], ["unknown env option(s) ['colour']", "spectrum_bins"]),
        (["randomization.q0=2"], ["randomization.q0 = 2 is out of range"]),
        (["laser.power_W=1e10", "laser.power_W=2e10"], ["--set 'laser.power_W' is given twice"]),
        (["laser.power_W=" + "1" * 20_000], ["allowed at most 10000"]),
        (["laser.power_W=" + "9" * 400], ["laser.power_W = <integer of", "is out of range"]),
        (["laser.power_W=[1, 2"], ["--set laser.power_W:1:"]),
        (["laser"], ["--set expects KEY=VALUE"]),
        (["env=3"], ["needs a field"]),
    ],
)
def test_set_errors(capsys, sets, needles):
    argv = ["simulate", "seed"]
    for item in sets:
        argv += ["--set", item]
    rc, err, _ = mdep_rc(capsys, *argv)
    assert rc == 2
    assert_one_line_error(err, *needles)


def test_thermal_band_model_replaces_sail_optics_so_setting_them_is_an_error():
    with pytest.raises(ScenarioError, match=r"sail\.reflectance has no effect with thermal\.model = 'band'"):
        load_scenario("mdep_default", {"sail.reflectance": 0.5})


def test_fields_used_by_the_chosen_model_are_accepted():
    s = load_scenario("seed", {"sail.mirror": "constant", "sail.reflectance": 0.5, "sail.absorptance": 0.1,
                               "thermal.model": "grey", "thermal.limit_K": 900.0, "env.spectrum_bins": 4})
    assert (s.sail.reflectance, s.sail.absorptance) == (0.5, 0.1)
    assert s.extra["thermal"] == {"model": "grey", "limit_K": 900.0} and s.extra["env"] == {"spectrum_bins": 4}
    # a round trip keeps it, and a field at its default value is never an error
    assert s.replace({}).to_dict() == s.to_dict()
    assert load_scenario("seed", {"sail.reflectance": 1.0}).sail.mirror == "perfect"


def test_replace_revalidates_the_sections_that_depend_on_a_changed_field():
    s = load_scenario("seed", {"env.control_interval_s": 50.0, "randomization.absorptance": 0.1,
                               "sail.mirror": "constant", "sail.reflectance": 0.8, "sail.absorptance": 0.1})
    assert s.replace({"launch.q0_m": 1e8}).extra == s.extra
    with pytest.raises(ScenarioError, match=r"env\.control_interval_s = 50.0 is out of range; allowed \(0, 10\]"):
        s.replace({"launch.t_final_s": 10.0})
    with pytest.raises(ScenarioError, match=r"randomization\.absorptance needs a sail with an absorptance"):
        s.replace({"sail.mirror": "perfect", "sail.reflectance": 1.0, "sail.absorptance": 0.0})


# ---------------------------------------------------------------- other commands


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["cutoff-study", "--points", "0"], ["--points", "0 is out of range; allowed [1, 200]"]),
        (["cutoff-study", "--t-final", "-3"], ["--t-final"]),
        (["robustness", "--scale", "-1"], ["--scale", "allowed [0.5, 1.5]"]),
        (["robustness", "--scale", "nan"], ["--scale"]),
        (["designs", "--rtol", "1"], ["--rtol", "allowed [1e-14, 0.01]"]),
        (["simulate", "--bogus"], ["unrecognized arguments: --bogus"]),
        (["nonsense"], ["invalid choice: 'nonsense'"]),
    ],
)
def test_command_argument_errors(capsys, argv, needles):
    rc, err, _ = mdep_rc(capsys, *argv)
    assert rc == 2
    assert_one_line_error(err, *needles)


_OPTICS_ARGUMENT_CASES = [
    (["design-mirror", "--maxiter", "0"], ["--maxiter", "0 is out of range; allowed [1, 100000]"]),
    (["design-mirror", "--popsize", "1e9"], ["--popsize", "'1e9' is not an integer; allowed [2, 200]"]),
    (["design-mirror", "--layers-per-stack", "7"], ["--layers-per-stack", "7 is odd"]),
    (["design-mirror", "--seed", "-1"], ["--seed", "allowed [0, 4294967295]"]),
    (["reflectance", "--points", "1"], ["--points", "1 is out of range; allowed [2, 1000000]"]),
    (["reflectance", "--points", "10000000000"], ["--points", "allowed [2, 1000000]"]),
    (["reflectance", "--wmin", "nan"], ["--wmin", "allowed (0, 100]"]),
    (["reflectance", "--wmin", "0.9", "--wmax", "0.5"], ["--wmin 0.9 and --wmax 0.5", "allowed --wmin < --wmax"]),
    (["reflectance", "--designs", "M_S9"], ["--designs", "design name = 'M_S9' is unknown", "M_S1"]),
    (["figures", "--only", "7"], ["--only", "7 is out of range; allowed [1, 6]"]),
    (["figures", "--only", "one"], ["--only", "'one' is not an integer"]),
    (["sweep", "configs/grids/tiny.yaml", "--num-cpus", "0"], ["--num-cpus", "0 is out of range; allowed [1, 4096]"]),
]


_COMMAND_MODULES = {"design-mirror": "mdep_env.optics.design", "reflectance": "mdep_env.optics.plots",
                    "figures": "mdep_env.figures", "sweep": "mdep_env.sweep"}


def test_optics_figures_and_sweep_argument_errors_in_a_subprocess():
    # each command's module is imported before its clock starts (scipy's import alone can take 10 s on busy cores)
    results = run_limited([(_COMMAND_MODULES[argv[0]], argv[1:]) for argv, _ in _OPTICS_ARGUMENT_CASES])
    for (argv, needles), (rc, err, took) in zip(_OPTICS_ARGUMENT_CASES, results, strict=True):
        assert rc == 2, (argv, err)
        assert_one_line_error(err, *needles)
        assert took < CASE_SECONDS


@pytest.mark.parametrize(
    ("module", "args", "needle"),
    [
        ("mdep_env.optics.plots", ["--points", "1"], "mdep reflectance: error: argument --points"),
        ("mdep_env.optics.design", ["--layers-per-stack", "3"], "mdep design-mirror: error: argument --layers-per-stack"),
        ("mdep_env.figures", ["--only", "0"], "mdep figures: error: argument --only"),
        ("mdep_env.sweep", ["nothing.yaml"], "mdep sweep: "),
    ],
)
def test_python_m_entry_points_give_one_line_and_exit_2(module, args, needle):
    p = subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, PYTHONPATH=str(REPO)), cwd=REPO)
    assert p.returncode == 2, p.stderr
    assert_one_line_error(p.stderr, needle)


def test_simulate_thermal_says_the_sail_is_destroyed(capsys):
    rc, err, out = mdep_rc(capsys, "simulate", "seed", "--thermal", "--json", "--set", "launch.t_final_s=2")
    assert rc == 0
    summary = json.loads(out)
    assert summary["sail_destroyed"] is True and summary["overheated"] is True
    assert summary["peak_temperature_K"] > summary["failure_K"] == 1500.0
    assert 0.0 < summary["failure_time_s"] <= 2.0
    assert_one_line_error(err, "warning: the sail is destroyed", "thermal.failure_K = 1500 K")


def test_simulate_thermal_safe_launch_has_no_warning(capsys):
    rc, err, out = mdep_rc(capsys, "simulate", "seed", "--thermal", "--json", "--set", "launch.t_final_s=2",
                           "--set", "laser.power_W=1e8")
    assert rc == 0
    summary = json.loads(out)
    assert summary["sail_destroyed"] is False and summary["failure_time_s"] is None
    assert summary["peak_temperature_K"] < summary["limit_K"]
    assert err == ""


# ---------------------------------------------------------------- bounded reprs


def _python_bomb(levels: int = 12) -> list:
    a: list = ["lol"] * 9
    for _ in range(levels):
        a = [a] * 9  # 9**13 leaves, a few hundred objects
    return a


def test_short_repr_is_bounded_for_shared_structures_and_huge_values():
    t0 = time.perf_counter()
    for v in (_python_bomb(), "x" * 10**7, 10**5000, {i: i for i in range(10**5)}, b"\x00" * 10**6):
        assert len(short_repr(v)) <= 80
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("where", ["sail.mirror", "sail.mass_kg", "model.convention", "thermal.limit_K",
                                   "env.control_interval_s", "randomization.q0", "name"])
def test_python_bomb_in_any_field_gives_a_short_error(where):
    sec, _, key = where.partition(".")
    data = {"name": _python_bomb()} if sec == "name" else {sec: {key: _python_bomb()}}
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError) as info:
        build_scenario(data)
    assert time.perf_counter() - t0 < 1.0
    assert len(str(info.value)) < 400 and "\n" not in str(info.value)


# ---------------------------------------------------------------- the environment: reset options and actions


@pytest.fixture(scope="module")
def env():
    from mdep_env.envs.mdep import MDEPEnv

    e = MDEPEnv("seed")
    e.reset(seed=0)
    return e


@pytest.mark.parametrize(
    ("options", "pattern"),
    [
        ("garbage", r"reset options = 'garbage' must be a dict"),
        (5, r"reset options = 5 must be a dict"),
        (["overrides"], r"must be a dict"),
        ({"bogus": 1}, r"unknown reset option\(s\) \['bogus'\]"),
        ({1: 1, "x": 2}, r"unknown reset option\(s\) \['1', 'x'\]"),
        ({"overrides": 5}, r"options\.overrides = 5 must be a mapping"),
        ({"overrides": {3: 1.0}}, r"options\.overrides key 3 is not a scenario field"),
        ({"overrides": {"env.spectrum_bins": 3}}, r"not a scenario field"),
        ({"overrides": {"launch.q0_m": -1}}, r"launch\.q0_m = -1 is out of range"),
        ({"overrides": {"sail.reflectance": 0.5}}, r"has no effect"),
        ({"randomization": "lots"}, r"options\.randomization must be a mapping"),
    ],
)
def test_reset_option_errors(env, options, pattern):
    with pytest.raises(ValueError, match=pattern):
        env.reset(options=options)


@pytest.mark.parametrize(
    ("action", "pattern"),
    [
        (np.zeros((1, 2)), r"action has shape \(1, 2\); expected shape \(2,\)"),
        (np.zeros(3), r"shape \(3,\)"),
        (0.0, r"shape \(\)"),
        (np.array([0.1 + 0.5j, 0.0]), r"is complex \(dtype complex128\)"),
        ([1j, 0], r"is complex"),
        (["0.5", "0"], r"is not numeric \(dtype <U3\)"),
        (np.array([True, False]), r"is boolean"),
        ([[0.0], [0.0, 1.0]], r"is not numeric \(not an array\)"),
        ([object(), 0.0], r"is not numeric \(dtype object\)"),
        ([math.nan, 0.0], r"not finite"),
        ([2.0, 0.0], r"out of range; allowed \[-1, 1\]"),
    ],
)
def test_action_errors(env, action, pattern):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=pattern):
        env.step(action)


# ---------------------------------------------------------------- hypothesis fuzz

_FIELDS = [f"{s}.{k}" for s in SCHEMA for k in SCHEMA[s]]
_leaf = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["perfect", "band", "constant", "M_S1", "highpass", "none", "seed", "gaussian_focus",
                     "1e10", "nan", "x" * 300, "a\x00b", "../../etc/passwd.yaml"]),
)
_value = st.recursive(_leaf, lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6),
                                                                                         inner, max_size=3),
                      max_leaves=6)
_section_body = st.one_of(
    _value,
    st.dictionaries(st.sampled_from([f.split(".")[1] for f in _FIELDS] + ["model", "limit_K", "spectrum_bins",
                                                                          "q0", "colour", "fixed"]),
                    _value, max_size=4),
)
_scenario = st.dictionaries(
    st.sampled_from([*SCHEMA, "thermal", "env", "randomization", "name", "extra"]) | st.text(max_size=5),
    _section_body,
    max_size=4,
)
_overrides = st.dictionaries(
    st.sampled_from(_FIELDS + ["thermal.limit_K", "thermal.model", "env.spectrum_bins", "env.fixed",
                               "randomization.q0", "env", "sail", "x.y", "sail.mass_kg.x"]) | st.text(max_size=8),
    _value,
    max_size=3,
)

# MDEP_FUZZ_EXAMPLES=2000 for a longer search (the default run stays at seconds)
_FUZZ = settings(
    max_examples=int(os.environ.get("MDEP_FUZZ_EXAMPLES", "80")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
)


@_FUZZ
@given(data=_scenario, overrides=_overrides, env_loader=st.booleans())
def test_fuzz_scenarios_raise_only_scenario_error(data, overrides, env_loader):
    from mdep_env.envs.config import load_env_scenario

    build = load_env_scenario if env_loader else build_scenario
    try:
        s = build(data, overrides)
    except ScenarioError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 2000
    else:
        # what is accepted is valid: typed like the defaults, and it reloads to itself
        assert build_scenario(s.to_dict()).to_dict() == s.to_dict()
        for sec, fields in SCHEMA.items():
            for key in fields:
                assert type(getattr(getattr(s, sec), key)) is type(DEFAULTS[sec][key])


_action = st.one_of(
    _value,
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=4),
    st.lists(st.floats(min_value=-1.0, max_value=1.0), min_size=2, max_size=2),
    st.lists(st.complex_numbers(max_magnitude=2.0), min_size=2, max_size=2).map(np.array),
    st.integers(0, 3).flatmap(lambda n: st.lists(st.floats(-1.5, 1.5), min_size=n, max_size=n)).map(
        lambda x: np.asarray(x, np.float32)),
)


@_FUZZ
@given(action=_action)
def test_fuzz_actions_raise_only_value_error(env, action):
    if env._done:
        env.reset(seed=0)
    try:
        env.step(action)
    except ValueError:
        return
    # accepted: a real array of the action shape, finite and in [-1, 1]
    a = np.asarray(action)
    assert a.dtype.kind in "iuf" and a.shape == env.action_space.shape
    assert np.all(np.abs(a.astype(float)) <= 1.0)


_options = st.one_of(
    _value,
    st.dictionaries(st.sampled_from(["randomization", "overrides", "seed"]), _value, max_size=2),
    st.fixed_dictionaries({"overrides": st.dictionaries(st.sampled_from(_FIELDS), _value, max_size=2)}),
    st.fixed_dictionaries({"randomization": st.dictionaries(
        st.sampled_from(["reflectance", "absorptance", "q0", "payload_ratio", "mass"]),
        _value | st.floats(0.0, 0.5), max_size=2)}),
)


@_FUZZ
@given(options=_options)
def test_fuzz_reset_options_raise_only_value_error(env, options):
    try:
        obs, _ = env.reset(seed=0, options=options)
    except ValueError as exc:  # ScenarioError is a ValueError
        assert "\n" not in str(exc)
        return
    assert env.observation_space.contains(obs)
