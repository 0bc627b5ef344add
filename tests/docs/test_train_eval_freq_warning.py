"""agents.train warns when agents.eval_freq exceeds the training budget (no evaluation would run)."""

from __future__ import annotations

import yaml

from agents.train import train

TINY = {
    "MDEP-v0": {
        "n_envs": 1, "n_timesteps": 64, "policy": "MlpPolicy", "n_steps": 32, "batch_size": 32, "n_epochs": 1,
        "normalize": True, "policy_kwargs": "dict(net_arch=[8])",
        "env_kwargs": "dict(overrides={'launch.t_final_s': 50.0}, control_interval_s=5.0)",
    },
    "agents": {"seed": 0, "vec_env": "dummy", "eval_freq": 1000, "n_eval_episodes": 1, "checkpoint_freq": 10_000},
}


def test_eval_freq_past_the_budget_warns_and_indeed_no_evaluation_runs(tmp_path, capsys):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(TINY))
    train(cfg, out=tmp_path / "run", progress_bar=False, verbose=0)
    err = capsys.readouterr().err
    assert "agents.eval_freq = 1000 env steps exceeds this run's training budget of 64 steps" in err
    assert not (tmp_path / "run" / "evaluations.npz").exists()
