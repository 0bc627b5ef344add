"""The training reward's forfeit of an overheated launch, and the choice of the shipped policy."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401
from agents.selection import _seed_range, replaces, select
from agents.wrappers import SafetyMarginReward


def _run(env, action):
    env.reset(seed=0)
    rewards, infos = [], []
    while True:
        _, r, term, trunc, info = env.step(action)
        rewards.append(r)
        infos.append(info)
        if term or trunc:
            return np.array(rewards), infos, term


def test_forfeit_takes_back_an_overheated_launchs_return():
    # full power with a 1e-5 absorptance on the long-light-time launch overheats the sail
    kw = {"randomization": {"absorptance": [1.0e-5, 1.0e-5]}}
    env = SafetyMarginReward(gym.make("MDEP-Delayed-v0", **kw), penalty=0.0, forfeit=True, violation_penalty=0.5)
    full = env.unwrapped.controls_to_action({"power_fraction": 1.0, "cutoff_ratio": 0.5})
    r, infos, term = _run(env, full)
    over = [i["T_peak_step_K"] > i["T_limit_K"] for i in infos]
    assert term and over[-1] and not any(over[:-1]), "the episode ends at the first step past the limit"
    earned = sum(i["env_reward"] for i in infos)
    assert r.sum() == pytest.approx(earned - earned - 0.5, abs=1e-9)


def test_forfeit_leaves_a_safe_launch_alone():
    kw = {"randomization": {"absorptance": [1.0e-6, 1.0e-6]}}
    env = SafetyMarginReward(gym.make("MDEP-Delayed-v0", **kw), penalty=0.0, forfeit=True, violation_penalty=0.5)
    low = env.unwrapped.controls_to_action({"power_fraction": 0.1, "cutoff_ratio": 1.0})
    r, infos, term = _run(env, low)
    assert not term and max(i["T_peak_step_K"] for i in infos) < infos[0]["T_limit_K"]
    np.testing.assert_allclose(r, [i["env_reward"] for i in infos], rtol=0, atol=0)


def test_bad_reward_settings_are_refused():
    with pytest.raises(ValueError, match="margin"):
        SafetyMarginReward(gym.make("MDEP-Delayed-v0"), margin=1.5)


def test_select_prefers_fewer_violations_then_more_delta_v():
    rows = [
        {"run": "a", "violations": 1, "safe_delta_v_mean": 0.09},
        {"run": "b", "violations": 0, "safe_delta_v_mean": 0.04},
        {"run": "c", "violations": 0, "safe_delta_v_mean": 0.05},
    ]
    assert select(rows)["run"] == "c"


@pytest.mark.parametrize("text", ["0-99", "9990-10010", "10000-10099", "5-3"])
def test_selection_seeds_stay_off_tuning_and_held_out_seeds(text):
    with pytest.raises(ValueError, match="below the held-out"):
        _seed_range(text)


def test_replaces_only_when_not_worse_by_the_selection_rule():
    shipped = {"violations": 0, "safe_delta_v_mean": 0.02}
    assert replaces({"violations": 0, "safe_delta_v_mean": 0.03}, shipped)
    assert replaces({"violations": 0, "safe_delta_v_mean": 0.02}, shipped), "a tie may replace (same score)"
    assert not replaces({"violations": 0, "safe_delta_v_mean": 0.01}, shipped)
    assert not replaces({"violations": 1, "safe_delta_v_mean": 0.09}, shipped), "violations count first"
    assert replaces({"violations": 5, "safe_delta_v_mean": 0.0}, None), "nothing shipped yet"


def _ship_setup(tmp_path, monkeypatch, scores):
    """A run group and a shipped policy as dummy files; score_runs replaced by fixed scores per folder name."""
    import agents.selection as selection

    for name in ("grp_s0", "grp_s1"):
        (tmp_path / "runs" / name).mkdir(parents=True)
        (tmp_path / "runs" / name / "model.zip").write_bytes(name.encode())
    dest = tmp_path / "shipped"
    dest.mkdir()
    (dest / "model.zip").write_bytes(b"old")

    def fake_scores(env_id, dirs, seeds):
        return [
            {
                "run": str(d),
                "violations": scores[Path(d).name][0],
                "episodes": len(seeds),
                "safe_delta_v_mean": scores[Path(d).name][1],
                "cpu_s": 0.0,
            }
            for d in dirs
        ]

    monkeypatch.setattr(selection, "score_runs", fake_scores)
    argv = [
        "--task",
        "MDEP-Identify-v0",
        "--runs",
        str(tmp_path / "runs"),
        "--group",
        "grp",
        "--seeds",
        "1000-1001",
        "--ship",
        str(dest),
    ]
    return dest, argv


def test_ship_refuses_to_replace_a_better_shipped_policy_unless_forced(tmp_path, monkeypatch, capsys):
    from agents.selection import main
    from mdep_env.cli_errors import run_command

    scores = {"grp_s0": (1, 0.05), "grp_s1": (2, 0.06), "shipped": (0, 0.02)}
    dest, argv = _ship_setup(tmp_path, monkeypatch, scores)
    assert run_command(main, "sel", argv) == 2
    err = capsys.readouterr().err
    assert "--ship" in err and "not replaced" in err and len(err.strip().splitlines()) == 1
    assert (dest / "model.zip").read_bytes() == b"old" and not (dest / "selection.json").exists()

    assert run_command(main, "sel", [*argv, "--force"]) == 0
    assert (dest / "model.zip").read_bytes() == b"grp_s0", "forced: the best of the group is shipped"
    record = json.loads((dest / "selection.json").read_text())
    assert record["forced"] and record["replaced"]["violations"] == 0


def test_ship_replaces_a_worse_shipped_policy(tmp_path, monkeypatch):
    from agents.selection import main
    from mdep_env.cli_errors import run_command

    scores = {"grp_s0": (0, 0.03), "grp_s1": (0, 0.04), "shipped": (0, 0.02)}
    dest, argv = _ship_setup(tmp_path, monkeypatch, scores)
    assert run_command(main, "sel", argv) == 0
    assert (dest / "model.zip").read_bytes() == b"grp_s1"
    record = json.loads((dest / "selection.json").read_text())
    assert record["chosen"].endswith("grp_s1") and not record["forced"]
    assert (dest / "SHA256SUMS").exists()


def test_ship_leaves_no_file_of_the_policy_it_replaces(tmp_path):
    from agents.run_folder import ship

    old, new, dest = tmp_path / "old", tmp_path / "new", tmp_path / "dest"
    old.mkdir()
    new.mkdir()
    for f in ("model.zip", "vecnormalize.npz", "learning_curve.png", "evaluations.npz", "meta.json"):
        (old / f).write_bytes(b"old")
    (new / "model.zip").write_bytes(b"new")
    (new / "meta.json").write_bytes(b"new")
    ship(old, dest)
    ship(new, dest)
    assert sorted(p.name for p in dest.iterdir()) == ["SHA256SUMS", "meta.json", "model.zip"]
    assert "learning_curve" not in (dest / "SHA256SUMS").read_text()
