"""A short PPO run completes, saves, resumes, loads and evaluates; the table's numbers come from the episodes."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import mdep_env  # noqa: F401
from agents.common import run_episode
from agents.evaluate import evaluate, markdown_table, summarise
from agents.policy import DEFAULT_POLICY_DIR, PPOPolicy
from agents.train import load_config, train

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "configs" / "ppo" / "smoke.yaml"


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    return train(SMOKE, out=out, progress_bar=False, verbose=0)


def test_smoke_run_writes_the_run_folder(smoke_run):
    for f in (
        "model.zip",
        "vecnormalize.npz",
        "config.yaml",
        "meta.json",
        "learning_curve.png",
        "evaluations.npz",
        "best_model.zip",
        "best_vecnormalize.npz",
    ):
        assert (smoke_run / f).exists(), f
    assert list((smoke_run / "checkpoints").glob("rl_model_*_steps.zip"))


def test_resume_from_checkpoint(smoke_run, tmp_path):
    ckpt = sorted((smoke_run / "checkpoints").glob("rl_model_*_steps.zip"))[0]
    out = train(SMOKE, out=tmp_path / "resumed", resume=ckpt, n_timesteps=3000, progress_bar=False, verbose=0)
    import json

    meta = json.loads((out / "meta.json").read_text())
    assert meta["timesteps"] >= 3000 and meta["resumed_from"] == str(ckpt)


def test_a_run_folders_config_trains_again_and_a_resumed_ones_needs_resume(smoke_run, tmp_path):
    from agents.train_config import ConfigError

    assert load_config(smoke_run / "config.yaml")[2]["resumed_from"] is None  # the file a run wrote loads as it is
    ckpt = sorted((smoke_run / "checkpoints").glob("rl_model_*_steps.zip"))[0]
    resumed = train(SMOKE, out=tmp_path / "resumed", resume=ckpt, n_timesteps=3000, progress_bar=False, verbose=0)
    with pytest.raises(ConfigError, match="agents.resumed_from = .*continue it with --resume"):
        train(resumed / "config.yaml", out=tmp_path / "again", progress_bar=False, verbose=0)


def test_a_resume_already_at_its_total_is_refused_before_anything_is_written(smoke_run):
    import json

    from agents.train_config import ConfigError

    before = {f: (smoke_run / f).read_bytes() for f in ("meta.json", "config.yaml", "model.zip")}
    done = json.loads(before["meta.json"])["timesteps"]
    with pytest.raises(ConfigError, match=f"at {done} env steps, already at or past the total of {done}"):
        train(SMOKE, out=smoke_run, resume=smoke_run / "model.zip", n_timesteps=done, progress_bar=False, verbose=0)
    ckpt = sorted((smoke_run / "checkpoints").glob("rl_model_*_steps.zip"))[0]
    n = int(ckpt.stem.split("_")[2])
    with pytest.raises(ConfigError, match="already at or past"):
        train(SMOKE, out=smoke_run, resume=ckpt, n_timesteps=n, progress_bar=False, verbose=0)
    assert {f: (smoke_run / f).read_bytes() for f in before} == before


def test_loaded_policy_reproduces_the_training_wrapper(smoke_run, short_kwargs):
    """PPOPolicy on a plain env == the model acting through the training wrapper."""
    from agents.common import StructuredActionWrapper

    pol = PPOPolicy(smoke_run)
    env = gym.make("MDEP-v0", overrides={"launch.t_final_s": 50.0})  # smoke.yaml's env
    rec = run_episode(env, pol, seed=0)
    wenv = StructuredActionWrapper(gym.make("MDEP-v0", overrides={"launch.t_final_s": 50.0}))
    obs, info = wenv.reset(seed=0)
    while True:
        obs, r, te, tr, info = wenv.step(pol.raw_action(obs))
        if te or tr:
            break
    assert info["delta_v_over_c"] == pytest.approx(rec.delta_v_over_c, rel=1e-6)  # float32 vs float64 actions


def test_evaluate_table_comes_from_the_episodes(smoke_run, short_kwargs, tmp_path):
    pols = [f"ppo:{smoke_run}", "feedback", "best_constant"]
    results, records = evaluate(
        pols, episodes=3, scenarios=["MDEP-Randomized-v0"], out=tmp_path, env_kwargs=short_kwargs, verbose=False
    )
    s = results["MDEP-Randomized-v0"]["feedback"]
    # recompute one entry from fresh episodes
    from agents.baselines import make_baseline

    env = gym.make("MDEP-Randomized-v0", **short_kwargs)
    dv = [run_episode(env, make_baseline("feedback"), seed).delta_v_over_c for seed in range(3)]
    assert s["delta_v_mean"] == pytest.approx(np.mean(dv), rel=1e-12)
    assert s["delta_v_std"] == pytest.approx(np.std(dv), rel=1e-12)
    recs = records["MDEP-Randomized-v0"]["best_constant"]
    assert results["MDEP-Randomized-v0"]["best_constant"]["violations"] == sum(
        r.T_peak_K > r.T_limit_K or r.terminated for r in recs
    )
    assert summarise(recs) == {k: v for k, v in results["MDEP-Randomized-v0"]["best_constant"].items() if k != "wall_s"}
    table = markdown_table(results)
    assert f"{np.mean(dv):.4f}" in table
    assert (tmp_path / "results.md").read_text() == table
    assert len(list(tmp_path.glob("*__MDEP-Randomized-v0.png"))) == 4  # 3 policies + the comparison


@pytest.mark.parametrize("name", ["default", "structured", "smoke"])
def test_load_config_reads_rl_zoo_format(name):
    from agents.train import make_wrapper, normalize_kwargs, ppo_kwargs, wrapper_spec

    env_id, hp, agent = load_config(ROOT / "configs" / "ppo" / f"{name}.yaml")
    assert make_wrapper(wrapper_spec(hp)) is not None and normalize_kwargs(hp) is not None
    assert "net_arch" in ppo_kwargs(hp)["policy_kwargs"]
    assert env_id.startswith("MDEP-") and hp["policy"] == "MlpPolicy" and float(hp["n_timesteps"]) > 0
    assert isinstance(hp["policy_kwargs"], str) and "seed" in agent


@pytest.mark.skipif(not (DEFAULT_POLICY_DIR / "model.zip").exists(), reason="no shipped policy")
def test_shipped_policy_is_small_and_runs(short_kwargs):
    size = sum(f.stat().st_size for f in DEFAULT_POLICY_DIR.iterdir())
    assert size < 1_000_000
    env = gym.make("MDEP-Randomized-v0", **short_kwargs)
    rec = run_episode(env, PPOPolicy(DEFAULT_POLICY_DIR), seed=0)
    assert rec.delta_v_over_c > 0


def test_residual_policy_reproduces_the_residual_wrapper(smoke_run):
    """The shipped policy's mapping (PPO residual on the feedback heuristic) == ResidualFeedbackWrapper."""
    from agents.baselines import FeedbackHeuristic
    from agents.wrappers import ResidualFeedbackWrapper

    pol = PPOPolicy(smoke_run)
    pol.wrapper, pol._heuristic = "ResidualFeedbackWrapper", FeedbackHeuristic()
    kw = {"overrides": {"launch.t_final_s": 100.0}, "control_interval_s": 5.0}
    rec = run_episode(gym.make("MDEP-Randomized-v0", **kw), pol, seed=5)
    wenv = ResidualFeedbackWrapper(gym.make("MDEP-Randomized-v0", **kw), shaping_penalty=20.0)
    obs, info = wenv.reset(seed=5)
    powers = []
    while True:
        obs, r, te, tr, info = wenv.step(pol.raw_action(obs))
        powers.append(info["controls"]["power_fraction"])
        assert info["env_reward"] >= r
        if te or tr:
            break
    # the policy hands the env float32 actions (the Box's dtype), the wrapper float64 ones
    assert info["delta_v_over_c"] == pytest.approx(rec.delta_v_over_c, rel=1e-6)
    assert np.allclose(powers, rec.power_fraction[1:], rtol=1e-6)
