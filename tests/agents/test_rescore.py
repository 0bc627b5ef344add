"""Re-scoring benchmark rows against a new oracle without running any policy (agents.benchmark --rescore)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents.artifacts import write_checksums
from agents.benchmark import rescore_task

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "benchmark_results" / "results.json"


def test_the_published_rows_rescored_against_the_shipped_oracle_come_back_exactly():
    """Every published row was scored against the shipped oracle, and re-scoring it changes nothing."""
    from agents.controllers.oracle import load_cache

    published = json.loads(RESULTS.read_text())
    for task, res in published.items():
        again = json.loads(json.dumps(rescore_task(task, res, load_cache(task))))
        assert again == res, task


def _row(scores, learned=False, aggregate=None):
    row = {"privileged": False, "learned": learned, "model_based": False, "delta_v_mean": 0.05, "violations": 0,
           "episodes": len(scores), "safe_scores": list(scores), "safe_score_mean": float(np.mean(scores))}
    if aggregate is not None:
        row["aggregate"] = aggregate
    return row


def _task():
    """Three launches: two baselines, a learned group of two runs, and the oracle they were scored against."""
    old = [0.10, 0.05, 0.08]
    res = {
        "oracle": {"privileged": True, "learned": False, "model_based": True, "delta_v_mean": float(np.mean(old)),
                   "violations": 0, "safe_score_mean": 1.0, "episodes": 3},
        "a": _row([0.5, 0.0, 0.9]),
        "b": _row([0.6, 0.7, 0.2]),
        "g/g_s0": _row([0.4, 0.4, 0.4], True, False),
        "g/g_s1": _row([0.8, 0.0, 0.6], True, False),
        "g": {"privileged": False, "learned": True, "model_based": False, "aggregate": True, "safe_score_mean": 0.0,
              "delta_v_mean": 0.05, "violations": 1, "episodes": 6},
        "_meta": {"seeds": [10000, 10002], "oracle_delta_v": old},
    }
    return res, old


def _cache(dv):
    return {str(10000 + i): {"delta_v_over_c": v, "evals": 80, "cpu_s": 1.0} for i, v in enumerate(dv)}


def test_a_moved_oracle_rescales_each_launch_and_everything_derived_from_it():
    res, old = _task()
    new = [0.10, 0.10, 0.04]  # launch 0 unchanged, launch 1 twice the old oracle, launch 2 half
    out = rescore_task("MDEP-Delayed-v0", res, _cache(new))
    assert out["a"]["safe_scores"][0] == res["a"]["safe_scores"][0]  # the same oracle value: bit for bit
    assert out["b"]["safe_scores"] == pytest.approx([0.6, 0.35, 0.4])
    assert out["a"]["safe_scores"][1] == 0.0  # an overheated launch stays 0
    assert out["b"]["safe_score_mean"] == pytest.approx(np.mean([0.6, 0.35, 0.4]))
    assert out["b"]["safe_score_interval"]["n"] == 3
    assert out["g"]["safe_score_mean"] == pytest.approx(np.mean([np.mean([0.4, 0.2, 0.8]), np.mean([0.8, 0.0, 1.2])]))
    assert out["g"]["safe_score_iqm"]["n"] == 2
    assert out["_meta"]["best_model_free_baseline"] == "a"  # a 0.767 against b 0.45 now (b led before: 0.5 > 0.467)
    assert res["_meta"]["oracle_delta_v"] == old and out["_meta"]["oracle_delta_v"] == new
    assert set(out["g"]) >= {"paired_vs_a"} and "paired_vs_b" not in out["g"]
    assert out["oracle"]["delta_v_mean"] == pytest.approx(np.mean(new))
    assert out["a"]["delta_v_mean"] == res["a"]["delta_v_mean"]  # the policies' own figures stay


def test_a_row_that_cannot_be_rescored_is_refused():
    res, old = _task()
    with pytest.raises(ValueError, match="no oracle entry"):
        rescore_task("MDEP-Delayed-v0", res, _cache(old[:2]))
    res["_meta"]["oracle_delta_v"] = [0.0, 0.05, 0.08]  # no safe oracle episode then: the launch scored 0
    with pytest.raises(ValueError, match="had no oracle value"):
        rescore_task("MDEP-Delayed-v0", res, _cache(old))
    res, old = _task()
    del res["b"]["safe_scores"]
    with pytest.raises(ValueError, match="no per-launch safe scores"):
        rescore_task("MDEP-Delayed-v0", res, _cache(old))


def test_the_rescore_command_rewrites_the_out_folder(tmp_path, monkeypatch, capsys):
    from agents import benchmark
    from agents.controllers import oracle

    monkeypatch.setattr(oracle, "CACHE_DIR", tmp_path / "cache")
    (tmp_path / "cache").mkdir()
    new = [0.10, 0.025, 0.08]
    (tmp_path / "cache" / "MDEP-Delayed-v0.json").write_text(json.dumps(_cache(new)))
    write_checksums(tmp_path / "cache")
    monkeypatch.setattr(benchmark, "draw_all", lambda results, out: None)  # rliable's figures: tested elsewhere
    out = tmp_path / "out"
    out.mkdir()
    res, _ = _task()
    (out / "results.json").write_text(json.dumps({"MDEP-Delayed-v0": res}))
    assert benchmark.main(["--rescore", "--out", str(out)]) == 0
    again = json.loads((out / "results.json").read_text())["MDEP-Delayed-v0"]
    assert again["_meta"]["oracle_delta_v"] == new and again["b"]["safe_scores"] == pytest.approx([0.6, 1.4, 0.2])
    assert again["b"]["safe_scores"][0] == 0.6 and again["a"]["safe_scores"][1] == 0.0
    assert "| b |" in (out / "results.md").read_text()

    from mdep_env.cli_errors import run_command

    bad = (["--rescore", "--out", str(out), "--policies", "a"], ["--rescore", "--out", str(out), "--tasks", "MDEP-v0"],
           ["--rescore", "--out", str(tmp_path / "empty")])
    (tmp_path / "empty").mkdir()
    for argv in bad:
        assert run_command(benchmark.main, "python -m agents.benchmark", argv) == 2
    err = capsys.readouterr().err
    assert "--rescore runs no policy" in err and "MDEP-v0 is not in" in err and "no such file to re-score" in err
    assert len(err.strip().splitlines()) == 3 + err.count("usage:")  # one line each (argparse adds its usage)
