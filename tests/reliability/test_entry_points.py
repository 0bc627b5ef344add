"""Every command: ``--help`` exits 0; a bad input is one line on stderr, exit 2, no traceback; an internal failure is
one line naming a log file that holds the traceback.

The commands run in-process as ``python -m`` runs them (``runpy`` with ``__main__``), which is what the
command line executes, at a fraction of the cost of a subprocess each.
"""

from __future__ import annotations

import json
import runpy
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]

MODULES = [
    "agents.train",
    "agents.evaluate",
    "agents.benchmark",
    "agents.sweep",
    "agents.artifacts",
    "agents.distill",
    "agents.selection",
    "agents.baselines",
    "agents.controllers.tuning",
    "agents.controllers.oracle",
    "mdep_env.cli",
    "mdep_env.sweep",
    "mdep_env.figures",
    "mdep_env.optics.design",
    "mdep_env.optics.plots",
    "mdep_env.studies.cutoff",
    "mdep_env.studies.robustness",
    "mdep_env.studies.designs",
]
MDEP_COMMANDS = ["simulate", "design-mirror", "reflectance", "figures", "cutoff-study", "robustness", "designs", "sweep"]


def _run(module: str, argv: list[str], capsys) -> tuple[int, str, str]:
    """``python -m module *argv`` in this process: (exit code, stdout, stderr)."""
    old = sys.argv
    sys.argv = [module, *argv]
    code = 0
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # runpy's "found in sys.modules" for a module already imported
            runpy.run_module(module, run_name="__main__", alter_sys=False)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        sys.argv = old
    out, err = capsys.readouterr()
    return code, out, err


def _one_line(err: str) -> str:
    text = err.strip()
    assert text and "\n" not in text and "Traceback" not in text, err
    return text


@pytest.mark.parametrize("module", MODULES)
def test_help_exits_0(module, capsys):
    code, out, err = _run(module, ["--help"], capsys)
    assert code == 0 and "usage:" in out and not err.strip(), (out, err)


@pytest.mark.parametrize("module", MODULES)
def test_an_unknown_option_is_one_line_and_exit_2(module, capsys):
    code, _, err = _run(module, ["--no-such-option", "1"], capsys)
    assert code == 2, err
    line = _one_line(err)
    assert "error:" in line and ("--no-such-option" in line or "required" in line or "invalid choice" in line), line


@pytest.mark.parametrize("command", MDEP_COMMANDS)
def test_mdep_subcommands_help_and_bad_option(command, capsys):
    code, out, err = _run("mdep_env.cli", [command, "--help"], capsys)
    assert code == 0 and "usage:" in out, (out, err)
    code, _, err = _run("mdep_env.cli", [command, "--no-such-option", "1"], capsys)
    line = _one_line(err)
    assert code == 2 and "error:" in line and ("--no-such-option" in line or "required" in line), line


def _policy_copy(tmp_path: Path) -> Path:
    src = ROOT / "agents" / "policies" / "default"
    dest = tmp_path / "policy"
    dest.mkdir(parents=True)
    for f in src.iterdir():
        (dest / f.name).write_bytes(f.read_bytes())
    return dest


def _bad_folders(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """A policy folder per way of breaking it, and a word its error must contain."""
    out = {}
    trunc = _policy_copy(tmp_path / "trunc")
    (trunc / "SHA256SUMS").unlink()
    data = (trunc / "model.zip").read_bytes()
    (trunc / "model.zip").write_bytes(data[: len(data) // 2])
    out["truncated model"] = (trunc, "not a readable SB3 model zip")
    mism = _policy_copy(tmp_path / "mism")
    (mism / "config.yaml").write_text((mism / "config.yaml").read_text() + "\n# changed\n")
    out["checksum mismatch"] = (mism, "does not match")
    for name, change, word in (
        ("nan stats", lambda d: d["obs_var"].__setitem__(0, np.nan), "finite"),
        ("wrong-shape stats", lambda d: d.update(obs_mean=d["obs_mean"][:3], obs_var=d["obs_var"][:3]), "shape"),
    ):
        f = _policy_copy(tmp_path / name.replace(" ", "_"))
        (f / "SHA256SUMS").unlink()
        d = {k: v.copy() for k, v in np.load(f / "vecnormalize.npz").items()}
        change(d)
        np.savez(f / "vecnormalize.npz", **d)
        out[name] = (f, word)
    return out


def test_agents_evaluate_bad_policies_and_ids_are_one_line(tmp_path, capsys):
    base = ["--episodes", "1", "--no-figures", "--out", str(tmp_path / "out")]
    code, _, err = _run("agents.evaluate", ["--policies", "no_such_policy", *base], capsys)
    assert code == 2 and "unknown policy" in _one_line(err)
    code, _, err = _run("agents.evaluate", ["--policies", "seed", "--scenarios", "MDEP-v99", *base], capsys)
    assert code == 2 and "MDEP-v99" in _one_line(err)
    for what, (folder, word) in _bad_folders(tmp_path).items():
        code, _, err = _run("agents.evaluate", ["--policies", str(folder), "--scenarios", "MDEP-v0", *base], capsys)
        assert code == 2, (what, err)
        assert word in _one_line(err), (what, err)


def test_out_folders_that_cannot_be_written_are_refused_before_any_work(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    for module, argv in (
        ("agents.evaluate", ["--policies", "seed", "--episodes", "1", "--out", str(a_file)]),
        ("agents.train", ["--config", str(ROOT / "configs" / "ppo" / "smoke.yaml"), "--out", str(a_file)]),
        ("agents.benchmark", ["--tasks", "MDEP-v0", "--episodes", "1", "--out", str(a_file)]),
        ("mdep_env.sweep", [str(ROOT / "configs" / "grids" / "tiny.yaml"), "--serial", "--out", str(a_file)]),
    ):
        code, _, err = _run(module, argv, capsys)
        assert code == 2, (module, err)
        assert "a_file" in _one_line(err) and "not a folder" in err, (module, err)


def test_benchmark_refuses_a_malformed_results_file_with_one_line(tmp_path, capsys):
    out = tmp_path / "bench"
    out.mkdir()
    argv = ["--tasks", "MDEP-v0", "--episodes", "1", "--out", str(out), "--update", "--keep"]
    for bad in (["not", "a", "mapping"], {"MDEP-v0": {"_meta": {"seeds": [10000, 10000]}, "best_constant": 5}}):
        (out / "results.json").write_text(json.dumps(bad))
        code, _, err = _run("agents.benchmark", argv, capsys)
        assert code == 2 and "results.json" in _one_line(err), err


def test_an_internal_failure_is_one_line_and_a_log_with_the_traceback(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    import agents.evaluate as ev

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(ev, "evaluate", broken)
    from mdep_env.cli_errors import run_command

    code = run_command(ev.main, "python -m agents.evaluate", ["--policies", "seed", "--out", str(tmp_path / "o")])
    line = _one_line(capsys.readouterr().err)
    err = line
    assert code == 1 and "internal error: ZeroDivisionError: a bug" in line, err
    log = Path(line.rsplit("traceback in ", 1)[1].rstrip(")"))
    assert log.is_relative_to(tmp_path / "state") and "Traceback (most recent call last)" in log.read_text()
