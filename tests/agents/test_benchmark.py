"""The benchmark's plumbing: the ground view, the controllers on it, the oracle's bookkeeping, the table."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch

import mdep_env  # noqa: F401
from agents.artifacts import write_checksums
from agents.controllers.ground import GroundPolicy, GroundView, run_ground_episode
from agents.controllers.mpc import MPC, fork

FAR_SHORT = {"launch.q0_m": 2.69e9, "launch.power_fraction": 0.3, "launch.t_final_s": 80.0}


def _delayed_short():
    return gym.make("MDEP-Delayed-v0", overrides=dict(FAR_SHORT), control_interval_s=5.0)


class Spy(GroundPolicy):
    name = "spy"

    def __init__(self):
        super().__init__()
        self.views = []

    def act(self, *args, **kwargs):
        assert not kwargs and len(args) == 1 and isinstance(args[0], GroundView)  # nothing but the view
        self.views.append(args[0])
        return np.asarray(
            self.setup.to_action({"power_fraction": 0.4, "cutoff_ratio": 0.6, "focus_ratio": 1.0}), np.float32
        )


def test_ground_view_is_the_observation_and_own_commands():
    env = gym.make("MDEP-v0", overrides={"launch.t_final_s": 50.0}, control_interval_s=5.0)
    pol = Spy()
    rec = run_ground_episode(env, pol, 0, "MDEP-v0")
    assert len(pol.views) == 10
    v = pol.views[5]
    # without delay the decoded telemetry is the present state (float32 observation)
    assert v.beta_seen == pytest.approx(rec.beta[5], rel=1e-6)
    assert v.T_peak_seen_K == pytest.approx(rec.T_peak_step_K[5], rel=1e-6)
    assert [c[0] for c in v.commands] == pytest.approx(rec.t_s[:5])
    assert all(c[1]["power_fraction"] == pytest.approx(0.4) for c in v.commands)


def test_delayed_view_lags_the_true_state():
    env = _delayed_short()
    pol = Spy()
    rec = run_ground_episode(env, pol, 2, "MDEP-Delayed-v0")
    v = pol.views[8]  # t = 40 s, light time ~9 s
    assert v.t_seen_s == pytest.approx(40.0 - v.light_time_seen_s)
    assert 8.9 < v.light_time_seen_s < 9.2
    # the seen beta is the beta of ~9 s ago, well below the present one
    assert v.beta_seen < rec.beta[8]
    assert v.beta_seen == pytest.approx(np.interp(v.t_seen_s, rec.t_s, rec.beta), rel=2e-2)


def test_fork_matches_the_original():
    env = _delayed_short().unwrapped
    env.reset(seed=0)
    a = env.controls_to_action({"power_fraction": 0.5, "cutoff_ratio": 0.6, "focus_ratio": 1.0})
    for _ in range(4):
        env.step(a)
    sim = env.simulator
    c = fork(sim)
    for s in (sim, c):
        s.set_controls(ground_time_s=20.0, power_fraction=0.9)
        s.advance_to(35.0)
    assert c.state.beta == sim.state.beta and c.pop_peak_temperature_K() == sim.pop_peak_temperature_K()
    c.set_controls(ground_time_s=35.0, power_fraction=0.0)
    c.advance_to(40.0)
    assert sim.state.t_s == 35.0  # the original did not move


def test_mpc_estimates_the_heating_ratio_from_telemetry():
    env = _delayed_short()
    pol = MPC(target=0.97)
    rec = run_ground_episode(env, pol, 0, "MDEP-Delayed-v0")
    a = rec.parameters["absorptance_in_band"]
    assert 2e-6 < a < 1e-5  # seed 0 draws a sail hotter than the model's
    # model: the nominal 1e-6 sail, so the ratio is A / 1e-6
    assert pol._r == pytest.approx(a / 1e-6, rel=0.1)
    assert not rec.violation


def test_summary_scores_a_violation_zero():
    from agents.benchmark import _summary, markdown

    rows = [
        {"seed": 1, "delta_v_over_c": 0.05, "T_peak_K": 990.0, "violation": False, "terminated": False},
        {"seed": 2, "delta_v_over_c": 0.09, "T_peak_K": 1010.0, "violation": True, "terminated": False},
    ]
    s = _summary(rows, {1: 0.1, 2: 0.1})
    assert s["safe_scores"] == pytest.approx([0.5, 0.0])
    assert s["violations"] == 1 and s["delta_v_mean"] == pytest.approx(0.07)
    res = {"T": {"a": {"privileged": False, "learned": False, "model_based": False, **s}, "_meta": {"seeds": [1, 2]}}}
    assert "0.250" in markdown(res)
    json.dumps(res)


def test_markdown_gives_a_group_the_mean_compute_of_its_runs():
    from agents.benchmark import markdown

    base = {"privileged": False, "learned": True, "model_based": False, "delta_v_mean": 0.05, "violations": 0}
    res = {
        "T": {
            "g": {**base, "aggregate": True, "training_seeds": 2, "safe_score_mean": 0.5, "episodes": 4},
            "g/g_s0": {**base, "aggregate": False, "safe_score_mean": 0.4, "episodes": 2, "cpu_s_per_decision": 0.002},
            "g/g_s1": {**base, "aggregate": False, "safe_score_mean": 0.6, "episodes": 2, "cpu_s_per_decision": 0.004},
            "g2": {**base, "aggregate": True, "training_seeds": 1, "safe_score_mean": 0.5, "episodes": 2},
            "g2/g2_s0": {**base, "aggregate": False, "safe_score_mean": 0.5, "episodes": 2, "cpu_s_per_decision": 0.1},
            "_meta": {"seeds": [1, 2]},
        }
    }
    row = next(line for line in markdown(res).splitlines() if line.startswith("| g (seeds: 2)"))
    assert row.rstrip().endswith("| 0.003 |")  # g2's run, whose name starts with "g", is not g's


def test_learning_curves_align_runs_on_their_common_steps():
    from agents.benchmark import _shared_curve

    a = {"timesteps": [10, 20, 30, 40], "eval_return_mean": [1.0, 2.0, float("nan"), 4.0]}
    b = {"timesteps": [20, 30, 40], "eval_return_mean": [20.0, 30.0, 40.0]}
    steps, y = _shared_curve([a, b])
    assert steps == [20, 40]  # 10: b has none; 30: a's return is not finite
    assert y.tolist() == [[2.0, 4.0], [20.0, 40.0]]
    steps, y = _shared_curve([a, {"timesteps": [15], "eval_return_mean": [0.0]}])
    assert steps == [] and y.shape == (2, 0)


def test_benchmark_cli_rejects_bad_arguments(capsys):
    from agents.benchmark import main

    for argv in (
        ["--tasks", "nope", "--out", "x"],
        ["--seed-offset", "5", "--out", "x"],
        ["--episodes", "0", "--out", "x"],
    ):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
    err = capsys.readouterr().err
    assert "--tasks" in err and "--seed-offset" in err and "--episodes" in err


def test_benchmark_end_to_end_with_a_cached_oracle(tmp_path, monkeypatch):
    """One nominal episode, two baselines; the oracle entry comes from a cache file."""
    from agents import benchmark
    from agents.controllers import oracle

    monkeypatch.setattr(oracle, "CACHE_DIR", tmp_path / "cache")
    (tmp_path / "cache").mkdir()
    (tmp_path / "cache" / "MDEP-v0.json").write_text(
        json.dumps({"10000": {"delta_v_over_c": 0.0531, "evals": 1, "cpu_s": 0.0}})
    )
    write_checksums(tmp_path / "cache")  # a shipped cache folder carries its checksums

    def few(env_id):
        from agents.controllers.constant import Constant

        return {"dep": lambda: Constant(1.0, 1.0)}

    monkeypatch.setattr(benchmark, "baselines", few)
    out = tmp_path / "out"
    torch.set_num_threads(2)  # conftest restores the count after the test
    assert (
        benchmark.main(["--tasks", "MDEP-v0", "--episodes", "3", "--out", str(out), "--runs", str(tmp_path / "none")])
        == 0
    )
    assert torch.get_num_threads() == 1  # policies act one observation at a time (use_one_torch_thread)
    res = json.loads((out / "results.json").read_text())["MDEP-v0"]
    dep = res["dep"]
    assert dep["episodes"] == 1  # the deterministic task runs once
    assert {"privileged", "learned", "model_based", "delta_v_mean", "violations", "safe_score_mean", "episodes"} <= set(
        dep
    )
    assert dep["safe_score_mean"] == pytest.approx(dep["delta_v_mean"] / 0.0531)
    assert (out / "results.md").exists()


def test_benchmark_keep_carries_rows_not_evaluated(tmp_path, monkeypatch, capsys):
    """--update --keep: rows left out by --policies, and learned groups whose runs are not in --runs, stay."""
    from agents import benchmark
    from agents.controllers import oracle

    monkeypatch.setattr(oracle, "CACHE_DIR", tmp_path / "cache")
    (tmp_path / "cache").mkdir()
    (tmp_path / "cache" / "MDEP-v0.json").write_text(
        json.dumps({"10000": {"delta_v_over_c": 0.0531, "evals": 1, "cpu_s": 0.0}})
    )
    write_checksums(tmp_path / "cache")  # a shipped cache folder carries its checksums

    def two(env_id):
        from agents.controllers.constant import Constant

        return {"full": lambda: Constant(1.0, 1.0), "half": lambda: Constant(0.5, 1.0)}

    monkeypatch.setattr(benchmark, "baselines", two)
    out = tmp_path / "out"
    base = ["--tasks", "MDEP-v0", "--episodes", "1", "--out", str(out), "--runs", str(tmp_path / "none")]
    assert benchmark.main(base) == 0
    first = json.loads((out / "results.json").read_text())
    ghost = {"privileged": False, "learned": True, "model_based": False, "delta_v_mean": 0.01, "violations": 0,
             "safe_score_mean": 0.2, "episodes": 1}
    first["MDEP-v0"]["ghost"] = {**ghost, "aggregate": True}
    curve = {"timesteps": [0, 10], "eval_return_mean": [0.1, 0.2]}
    first["MDEP-v0"]["ghost/ghost_s0"] = {**ghost, "aggregate": False, "learning_curve": curve}
    (out / "results.json").write_text(json.dumps(first))
    best = first["MDEP-v0"]["_meta"]["best_model_free_baseline"]
    other = ({"full", "half"} - {best}).pop()

    assert benchmark.main([*base, "--policies", other, "--update", "--keep"]) == 0
    again = json.loads((out / "results.json").read_text())["MDEP-v0"]
    assert again[best] == first["MDEP-v0"][best]  # kept, not re-run
    assert again[other]["safe_score_mean"] == first["MDEP-v0"][other]["safe_score_mean"]  # re-run, same episode
    assert again["_meta"]["best_model_free_baseline"] == best  # chosen across kept and new rows
    assert again["ghost"] == first["MDEP-v0"]["ghost"] and again["ghost/ghost_s0"]["learning_curve"] == curve
    assert (out / "learning_curves_MDEP-v0.png").exists()  # drawn from the kept run's row: its folder is gone

    assert benchmark.main([*base, "--policies", other, "--update"]) == 0  # without --keep: replaced
    assert set(json.loads((out / "results.json").read_text())["MDEP-v0"]) == {"oracle", other, "_meta"}

    for argv in ([*base, "--keep"], [*base, "--seed-offset", "10001", "--update", "--keep"]):
        with pytest.raises(SystemExit) as e:
            benchmark.main(argv)
        assert e.value.code == 2
    err = capsys.readouterr().err
    assert "--keep needs --update" in err and "holds MDEP-v0 for seeds [10000, 10000]" in err


def test_benchmark_keep_pairs_kept_groups_against_the_new_best(tmp_path, monkeypatch):
    """A kept learned group is re-paired when a new best baseline joins; a pairing against the old best goes."""
    from agents import benchmark
    from agents.controllers import oracle
    from agents.controllers.constant import Constant

    monkeypatch.setattr(oracle, "CACHE_DIR", tmp_path / "cache")
    (tmp_path / "cache").mkdir()
    (tmp_path / "cache" / "MDEP-v0.json").write_text(
        json.dumps({"10000": {"delta_v_over_c": 0.0531, "evals": 1, "cpu_s": 0.0}})
    )
    write_checksums(tmp_path / "cache")
    monkeypatch.setattr(benchmark, "baselines", lambda env_id: {"half": lambda: Constant(0.5, 1.0)})
    out = tmp_path / "out"
    base = ["--tasks", "MDEP-v0", "--episodes", "1", "--out", str(out), "--runs", str(tmp_path / "none")]
    assert benchmark.main(base) == 0
    res = json.loads((out / "results.json").read_text())
    task = res["MDEP-v0"]
    row = {"privileged": False, "learned": True, "model_based": False, "delta_v_mean": 0.01, "violations": 0,
           "safe_score_mean": 0.1, "safe_scores": [0.1], "episodes": 1}
    task["grp"] = {**row, "aggregate": True, "paired_vs_half": {"point": 0.0}}
    task["grp/grp_s0"] = {**row, "aggregate": False}
    task["strong"] = {"privileged": False, "learned": False, "model_based": False, "delta_v_mean": 0.05,
                      "violations": 0, "safe_score_mean": 0.99, "safe_scores": [0.99], "episodes": 1}
    (out / "results.json").write_text(json.dumps(res))

    assert benchmark.main([*base, "--policies", "half", "--update", "--keep"]) == 0
    again = json.loads((out / "results.json").read_text())["MDEP-v0"]
    assert again["_meta"]["best_model_free_baseline"] == "strong"
    assert "paired_vs_half" not in again["grp"]
    assert again["grp"]["paired_vs_strong"]["point"] == pytest.approx(0.1 - 0.99)
