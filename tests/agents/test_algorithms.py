"""SAC and RecurrentPPO through agents.train and everything downstream, loaded without unpickling."""

import contextlib
import json
import os
import signal
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from pickle_payloads import Touch, poison_model

from agents.artifacts import UnsafeFileError, load_model, load_replay_buffer, save_replay_buffer
from agents.train import main, train
from agents.train_config import ConfigError, load_config

ROOT = Path(__file__).resolve().parents[2]
SMOKE = {"sac": ROOT / "configs" / "sac" / "smoke.yaml", "recurrent_ppo": ROOT / "configs" / "recurrent_ppo" / "smoke.yaml"}
ALGOS = tuple(SMOKE)


def _sb3_class(algo):
    if algo == "sac":
        from stable_baselines3 import SAC

        return SAC
    from sb3_contrib import RecurrentPPO

    return RecurrentPPO


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One smoke training per algorithm (a few hundred steps of 10-step launches)."""
    base = tmp_path_factory.mktemp("runs")
    return {a: train(SMOKE[a], out=base / f"{a}_smoke_s0", progress_bar=False, verbose=0) for a in ALGOS}


def _zip_data(path: Path) -> dict:
    with zipfile.ZipFile(path) as z:
        return json.loads(z.read("data"))


@pytest.mark.parametrize("algo", ALGOS)
def test_smoke_train_writes_the_run_folder(runs, algo):
    run = runs[algo]
    for f in ("model.zip", "vecnormalize.npz", "config.yaml", "meta.json", "evaluations.npz", "best_model.zip"):
        assert (run / f).exists(), f
    meta = json.loads((run / "meta.json").read_text())
    assert meta["algo"] == algo and meta["status"] == "finished"
    assert meta["timesteps"] >= yaml.safe_load(SMOKE[algo].read_text())["MDEP-v0"]["n_timesteps"]
    assert yaml.safe_load((run / "config.yaml").read_text())["agents"]["algo"] == algo
    assert list((run / "checkpoints").glob("rl_model_*_steps.zip"))
    assert (run / "replay_buffer.npz").exists() == (algo == "sac")
    assert not list(run.rglob("*.pkl"))
    expected = {"sac": "SAC", "recurrent_ppo": "RecurrentPPO"}[algo]
    assert type(load_model(run / "model.zip", algo, hp=_hp(run, algo))).__name__ == expected


def _hp(run: Path, algo: str) -> dict:
    from agents.policy import model_hyperparameters, run_hyperparameters

    return model_hyperparameters(run_hyperparameters(run / "config.yaml"), algo)


@pytest.mark.parametrize("algo", ALGOS)
def test_safe_loader_reproduces_sb3_load(runs, algo):
    """The rebuilt model predicts what SB3's own (unpickling) load of the same, trusted, zip predicts."""
    run = runs[algo]
    data = _zip_data(run / "model.zip")
    # the smoke configs make the policy kwargs (activation_fn) and, for RecurrentPPO, the learning rate
    # (lin_) pickled entries, so that this test covers rebuilding them from the config
    assert ":serialized:" in data["policy_kwargs"]
    if algo == "recurrent_ppo":
        assert ":serialized:" in data["learning_rate"]
    else:
        assert ":serialized:" in data["train_freq"]
    ours = load_model(run / "model.zip", algo, hp=_hp(run, algo))
    ref = _sb3_class(algo).load(str(run / "model.zip"), device="cpu")
    assert ours.policy_kwargs == ref.policy_kwargs
    if algo == "sac":
        assert ours.train_freq == ref.train_freq
    sd_ours, sd_ref = ours.policy.state_dict(), ref.policy.state_dict()
    assert sd_ours.keys() == sd_ref.keys() and all(np.array_equal(sd_ours[k], sd_ref[k]) for k in sd_ref)
    obs = np.random.default_rng(0).normal(size=(12, *ref.observation_space.shape)).astype(np.float32)
    if algo == "sac":
        assert np.array_equal(ours.predict(obs, deterministic=True)[0], ref.predict(obs, deterministic=True)[0])
        return
    s1 = s2 = None
    for t in range(len(obs)):
        start = np.array([t in (0, 7)])  # a new episode at step 7
        a1, s1 = ours.predict(obs[t], state=s1, episode_start=start, deterministic=True)
        a2, s2 = ref.predict(obs[t], state=s2, episode_start=start, deterministic=True)
        assert np.array_equal(a1, a2)


def test_recurrent_learned_policy_carries_and_resets_the_lstm_state(runs):
    """LearnedPolicy's actions over two episodes equal model.predict driven with state and episode_start."""
    from agents.controllers.learned import LearnedPolicy

    pol = LearnedPolicy(runs["recurrent_ppo"])
    model = pol.model
    rng = np.random.default_rng(1)
    episodes = [rng.normal(size=(6, 20)).astype(np.float32) for _ in range(2)]
    got, want, stateless = [], [], []
    state = None
    for ep in episodes:
        pol.actor.reset()
        for t, o in enumerate(ep):
            got.append(pol.actor.act(o))
            z = pol.vecnorm.normalize_obs(o[None])[0]
            a, state = model.predict(z, state=state, episode_start=np.array([t == 0]), deterministic=True)
            want.append(a)
            stateless.append(model.predict(z, state=None, episode_start=np.array([True]), deterministic=True)[0])
    assert np.array_equal(np.array(got), np.array(want, dtype=np.float64))
    # the state matters (otherwise the comparison above could not tell carrying from resetting)
    assert not np.array_equal(np.array(got)[1:6], np.array(stateless, dtype=np.float64)[1:6])
    # after reset the first action is the fresh-state one again
    assert np.array_equal(got[6], np.asarray(stateless[6], dtype=np.float64))


@pytest.mark.parametrize("algo", ALGOS)
def test_a_pickle_payload_in_the_zip_is_never_executed(runs, algo, tmp_path):
    run = runs[algo]
    marker = tmp_path / "pwned"
    ref = load_model(run / "model.zip", algo, hp=_hp(run, algo))
    obs = np.random.default_rng(3).normal(size=(4, *ref.observation_space.shape)).astype(np.float32)
    rebuilt = ("lr_schedule", "policy_class", "_last_obs", "ep_info_buffer", "learning_rate", "policy_kwargs")
    rebuilt += ("train_freq", "replay_buffer_class") if algo == "sac" else ("clip_range",)
    for key in rebuilt:
        poison_model(run / "model.zip", tmp_path / "m.zip", key, marker)
        model = load_model(tmp_path / "m.zip", algo, hp=_hp(run, algo))
        assert not marker.exists(), key
        assert np.array_equal(model.predict(obs, deterministic=True)[0], ref.predict(obs, deterministic=True)[0]), key
    # a space whose plain fields are gone cannot be rebuilt: refused, not unpickled
    poison_model(run / "model.zip", tmp_path / "s.zip", "observation_space", marker)
    with pytest.raises(UnsafeFileError, match="only Box spaces"):
        load_model(tmp_path / "s.zip", algo, hp=_hp(run, algo))
    assert not marker.exists()
    with contextlib.suppress(Exception):
        _sb3_class(algo).load(str(tmp_path / "m.zip"), device="cpu")  # SB3's own load runs it: the test can fail
    assert marker.exists()
    marker.unlink()
    poison_model(run / "model.zip", tmp_path / "u.zip", "surprise", marker)
    with pytest.raises(UnsafeFileError, match="surprise"):
        load_model(tmp_path / "u.zip", algo)
    assert not marker.exists()


@pytest.mark.parametrize("algo", ALGOS)
def test_resume_continues_the_run(runs, algo, tmp_path):
    run = runs[algo]
    first = json.loads((run / "meta.json").read_text())
    total = first["timesteps"] + 128
    out = train(
        SMOKE[algo], out=tmp_path / "resumed", resume=run / "model.zip", n_timesteps=total, progress_bar=False, verbose=0
    )
    meta = json.loads((out / "meta.json").read_text())
    assert meta["algo"] == algo and meta["status"] == "finished"
    assert meta["timesteps"] >= first["timesteps"] + 128 and len(meta["segments"]) == 2
    assert meta["segments"][1]["timesteps_start"] == first["timesteps"]
    if algo == "sac":
        # the replay buffer comes back: every transition of the first run (n_envs x its rows)
        with np.load(run / "replay_buffer.npz") as d:
            restored = d["actions"].shape[0] * d["actions"].shape[1]
        assert meta["segments"][1]["replay_buffer_transitions_restored"] == restored > 0
    a = load_model(run / "model.zip", algo, hp=_hp(run, algo)).policy.state_dict()
    b = load_model(out / "model.zip", algo, hp=_hp(out, algo)).policy.state_dict()
    assert any(not np.array_equal(a[k], b[k]) for k in a)  # it trained on


def test_replay_buffer_round_trip_and_refusals(tmp_path):
    import gymnasium as gym
    from stable_baselines3.common.buffers import ReplayBuffer

    obs_space, act_space = gym.spaces.Box(-1, 1, (3, 4)), gym.spaces.Box(-1, 1, (2,))
    rng = np.random.default_rng(0)
    for size, transitions, full in ((100, 60, False), (50, 50, True)):  # 30 adds of 2 envs; the second wraps
        buf = ReplayBuffer(size, obs_space, act_space, device="cpu", n_envs=2)
        for _ in range(30):
            o, o2 = rng.normal(size=(2, 3, 4)), rng.normal(size=(2, 3, 4))
            buf.add(o, o2, rng.normal(size=(2, 2)), rng.normal(size=2), rng.random(2) < 0.1, [{}, {}])
        path = save_replay_buffer(buf, tmp_path / "rb.npz")
        fresh = ReplayBuffer(size, obs_space, act_space, device="cpu", n_envs=2)
        assert load_replay_buffer(fresh, path) == transitions
        assert (fresh.pos, fresh.full) == (buf.pos, buf.full) and fresh.full == full
        for k in ("observations", "next_observations", "actions", "rewards", "dones", "timeouts"):
            assert np.array_equal(getattr(fresh, k), getattr(buf, k)), k
    with pytest.raises(ValueError, match="buffer_size"):
        load_replay_buffer(ReplayBuffer(40, obs_space, act_space, device="cpu", n_envs=2), path)
    np.savez(tmp_path / "bad.npz", format=np.int64(1), actions=np.array([Touch(tmp_path / "x")], dtype=object))
    with pytest.raises(ValueError, match="not a replay buffer file"):
        load_replay_buffer(fresh, tmp_path / "bad.npz")
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("algo", ALGOS)
def test_sigterm_stops_and_saves(algo, tmp_path):
    from stable_baselines3.common.callbacks import BaseCallback

    class TermAt(BaseCallback):
        def _on_step(self):
            if self.num_timesteps >= 130:
                os.kill(os.getpid(), signal.SIGTERM)
            return True

    run = train(
        SMOKE[algo], out=tmp_path / "run", n_timesteps=100000, progress_bar=False, verbose=0, callbacks=[TermAt()]
    )
    meta = json.loads((run / "meta.json").read_text())
    assert meta["status"] == "interrupted" and meta["signal"] == "SIGTERM" and meta["algo"] == algo
    assert 130 <= meta["timesteps"] <= 132  # the next env step (2 envs)
    assert (run / "model.zip").exists() and (run / "vecnormalize.npz").exists()
    load_model(run / "model.zip", algo, hp=_hp(run, algo))


def test_benchmark_and_evaluate_run_each_algorithm(runs, tmp_path, monkeypatch, short_kwargs):
    from agents import benchmark
    from agents.controllers import oracle
    from agents.controllers.learned import LearnedPolicy
    from agents.evaluate import evaluate, load_policy

    rdir = tmp_path / "runs"
    rdir.mkdir()
    for run in runs.values():
        (rdir / run.name).symlink_to(run)
    groups = benchmark._training_runs(rdir, "MDEP-v0")
    assert {k: [p.name for p in v] for k, v in groups.items()} == {f"{a}_smoke": [f"{a}_smoke_s0"] for a in ALGOS}

    monkeypatch.setattr(oracle, "CACHE_DIR", tmp_path / "cache")
    (tmp_path / "cache").mkdir()
    cache = {"10000": {"delta_v_over_c": 0.0531, "evals": 1, "cpu_s": 0.0}}
    (tmp_path / "cache" / "MDEP-v0.json").write_text(json.dumps(cache))
    monkeypatch.setattr(benchmark, "baselines", lambda env_id: {})
    out = tmp_path / "out"
    assert benchmark.main(["--tasks", "MDEP-v0", "--episodes", "1", "--out", str(out), "--runs", str(rdir)]) == 0
    res = json.loads((out / "results.json").read_text())["MDEP-v0"]
    for a in ALGOS:
        row = res[f"{a}_smoke"]
        assert row["learned"] and row["algo"] == a and row["training_seeds"] == 1 and row["episodes"] == 1
        assert np.isfinite(row["safe_score_mean"])
        z = np.load(runs[a] / "evaluations.npz")  # the run's curve travels in its row
        assert res[f"{a}_smoke/{a}_smoke_s0"]["learning_curve"]["timesteps"] == z["timesteps"].tolist()
    assert (out / "learning_curves_MDEP-v0.png").exists()

    # agents.evaluate reads the same folders (PPOPolicy) and acts as LearnedPolicy does on the same observations
    specs = [f"{a}:{runs[a]}" for a in ALGOS]
    results, _ = evaluate(specs, 1, ["MDEP-v0"], env_kwargs=short_kwargs, figures=False, verbose=False)
    assert set(results["MDEP-v0"]) == {f"{a}:{a}_smoke_s0" for a in ALGOS}
    obs = np.random.default_rng(2).normal(size=(5, 20)).astype(np.float32)
    for a in ALGOS:
        p, q = load_policy(str(runs[a])), LearnedPolicy(runs[a])
        assert p.algo == a
        p.actor.reset()
        q.actor.reset()
        assert np.array_equal([p.raw_action(o) for o in obs], [q.actor.act(o) for o in obs])


@pytest.mark.parametrize(
    "algo, key, value, message",
    [
        ("sac", "buffer_siz", 10, "unknown keys ['buffer_siz']"),
        ("sac", "n_epochs", 3, "unknown keys ['n_epochs']"),  # a PPO key
        ("sac", "buffer_size", 0, "buffer_size = 0 is invalid for sac; allowed an integer >= 1"),
        ("sac", "train_freq", [1, "hour"], "train_freq"),
        ("sac", "ent_coef", "autox", "ent_coef = 'autox' is invalid for sac"),
        ("sac", "tau", 0.0, "tau"),
        ("sac", "gradient_steps", 0, "gradient_steps"),
        ("sac", "learning_rate", "cos_3e-4", "lin_"),
        ("sac", "policy", "MlpLstmPolicy", "policy = 'MlpLstmPolicy' is invalid for sac"),
        ("recurrent_ppo", "buffer_size", 10, "unknown keys ['buffer_size']"),
        ("recurrent_ppo", "policy", "MlpPolicy", "allowed MlpLstmPolicy"),
        ("recurrent_ppo", "policy_kwargs", "dict(lstm_hidden_sizes=8)", "['lstm_hidden_sizes'] are not keywords"),
        ("recurrent_ppo", "policy_kwargs", "dict(lstm=__import__('os'))", "policy_kwargs"),
        ("recurrent_ppo", "n_epochs", 0, "n_epochs"),
    ],
)
def test_bad_config_values_are_one_line_errors(tmp_path, capsys, algo, key, value, message):
    cfg = yaml.safe_load(SMOKE[algo].read_text())
    cfg["MDEP-v0"][key] = value
    cfg["agents"]["algo"] = algo
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(cfg))
    assert main(["--config", str(path), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err, err
    assert not (tmp_path / "run" / "meta.json").exists()


def test_the_algorithm_comes_from_agents_algo_or_the_folder(tmp_path):
    cfg = yaml.safe_load(SMOKE["sac"].read_text())
    assert "algo" not in cfg["agents"]
    (tmp_path / "sac").mkdir()
    (tmp_path / "sac" / "x.yaml").write_text(yaml.safe_dump(cfg))
    assert load_config(tmp_path / "sac" / "x.yaml")[2]["algo"] == "sac"  # rl-zoo3's folder convention
    (tmp_path / "ppo_lstm").mkdir()
    rp = yaml.safe_load(SMOKE["recurrent_ppo"].read_text())
    (tmp_path / "ppo_lstm" / "x.yaml").write_text(yaml.safe_dump(rp))
    assert load_config(tmp_path / "ppo_lstm" / "x.yaml")[2]["algo"] == "recurrent_ppo"
    (tmp_path / "x.yaml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(ConfigError, match="unknown keys"):  # elsewhere the default is PPO, which has no buffer_size
        load_config(tmp_path / "x.yaml")
    cfg["agents"]["algo"] = "SAC"
    assert load_config(cfg)[2]["algo"] == "sac"
    cfg["agents"]["algo"] = "td3"
    with pytest.raises(ConfigError, match="agents.algo = 'td3' is not a known algorithm"):
        load_config(cfg)
    cfg["agents"]["algo"] = "ppo"
    (tmp_path / "sac" / "y.yaml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(ConfigError, match="folder names 'sac'"):
        load_config(tmp_path / "sac" / "y.yaml")


@pytest.mark.parametrize("name", ["sac/delayed", "sac/identify", "recurrent_ppo/delayed", "recurrent_ppo/identify"])
def test_task_configs_are_raw_action_and_parse(name):
    env_id, hp, agent = load_config(ROOT / "configs" / f"{name}.yaml")
    assert agent["algo"] == name.split("/")[0] and env_id in ("MDEP-Delayed-v0", "MDEP-Identify-v0")
    wrappers = [next(iter(w)) for w in hp["env_wrapper"]]
    assert wrappers[0] == "agents.wrappers.SafetyMarginReward"  # reward only: the action is the env's
    ppo = yaml.safe_load((ROOT / "configs" / "ppo" / f"{name.split('/')[1]}.yaml").read_text())[env_id]
    assert hp["env_wrapper"][0] == ppo["env_wrapper"][0]  # the same training reward as the PPO rows
    stack = "gymnasium.wrappers.FrameStackObservation" in wrappers
    assert stack == (agent["algo"] == "sac") and len(wrappers) == 1 + stack
