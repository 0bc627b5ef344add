"""No code runs from data: config strings, normalisation statistics, model zips and shipped policy folders."""

import contextlib
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from pickle_payloads import Touch, poison_model

import agents.controllers.learned as learned_mod
from agents.artifacts import ChecksumError, NormalizationStats, UnsafeFileError, load_ppo, verify_checksums
from agents.literals import LiteralError, parse_kwargs, parse_literal
from agents.policy import DEFAULT_POLICY_DIR, PPOPolicy
from agents.train import load_config, main

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "configs" / "ppo" / "smoke.yaml"


def escapes(marker: Path) -> list[str]:
    cmd = f"touch {marker}"
    return [
        f"__import__('os').system('{cmd}')",
        f"dict(net_arch=[64, 64], x=__import__('os').system('{cmd}'))",
        "().__class__.__bases__[0].__subclasses__()",
        f"dict(activation_fn=(lambda: __import__('os').system('{cmd}'))())",
        "[c for c in ().__class__.__base__.__subclasses__() if c.__name__ == 'catch_warnings'][0]()"
        f"._module.__builtins__['__import__']('os').system('{cmd}')",
        f"nn.Tanh.__init__.__globals__['sys'].modules['os'].system('{cmd}')",
        "getattr(nn, 'Tanh')",
        "dict(**{'net_arch': [64]})",
        f'f\'{{__import__("os").system("{cmd}")}}\'',
        "dict(x=9**9**9)",
        "'a' * 10**9",
        "dict(net_arch=[64, 64]) if __import__('os') else None",
        f"exec('import os; os.system(\"{cmd}\")')",
        "[" * 30 + "]" * 30,
        "dict(x=1" + ", x=2)",
    ]


@pytest.mark.parametrize("field", ["policy_kwargs", "env_kwargs", "normalize"])
def test_crafted_config_strings_are_refused_without_running(tmp_path, field, capsys):
    marker = tmp_path / "pwned"
    base = yaml.safe_load(SMOKE.read_text())
    for i, text in enumerate(escapes(marker)):
        cfg = {"MDEP-v0": {**base["MDEP-v0"], field: text}, "agents": base["agents"]}
        path = tmp_path / f"evil{i}.yaml"
        path.write_text(yaml.safe_dump(cfg))
        with pytest.raises(LiteralError, match=field):
            load_config(path)
        assert main(["--config", str(path), "--out", str(tmp_path / f"run{i}")]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("agents.train: error:") and field in err and "\n" not in err, (text, err)
        assert "Traceback" not in err
        assert not marker.exists(), text
        assert not (tmp_path / f"run{i}").exists()  # refused before the run folder is made


@pytest.mark.parametrize(
    "wrapper", ["os.system", "subprocess.Popen", "builtins.exec", "agents.baselines.FeedbackHeuristic", "antigravity.fly"]
)
def test_env_wrapper_must_be_a_gymnasium_wrapper_from_an_allowed_package(tmp_path, wrapper):
    cfg = yaml.safe_load(SMOKE.read_text())
    cfg["MDEP-v0"]["env_wrapper"] = [{wrapper: {"args": "true"}}]
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(cfg))
    with pytest.raises(ValueError, match="env_wrapper"):
        load_config(path)


def test_rl_zoo_strings_still_parse():
    import torch

    v = parse_kwargs(
        "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh, log_std_init=-1.0, "
        "ortho_init=False, optimizer_class=th.optim.Adam, optimizer_kwargs=dict(eps=1e-5), squash_output=None)"
    )
    assert v == {
        "net_arch": {"pi": [64, 64], "vf": [64, 64]},
        "activation_fn": torch.nn.Tanh,
        "log_std_init": -1.0,
        "ortho_init": False,
        "optimizer_class": torch.optim.Adam,
        "optimizer_kwargs": {"eps": 1e-5},
        "squash_output": None,
    }
    assert parse_kwargs("dict(overrides={'launch.t_final_s': 50.0})") == {"overrides": {"launch.t_final_s": 50.0}}
    assert parse_literal("[32, (1, 2), -3, +4.5, 'x', True]") == [32, (1, 2), -3, 4.5, "x", True]
    assert parse_literal({"already": "parsed"}) == {"already": "parsed"}
    with pytest.raises(LiteralError, match="keyword arguments"):
        parse_kwargs("[1, 2]", "x")


@pytest.mark.parametrize("name", ["default", "structured", "smoke"])
def test_shipped_configs_parse_safely(name):
    env_id, hp, agent = load_config(ROOT / "configs" / "ppo" / f"{name}.yaml")
    assert parse_kwargs(hp["policy_kwargs"])["net_arch"]


def _policy_copy(tmp_path: Path, src: Path = DEFAULT_POLICY_DIR) -> Path:
    dest = tmp_path / "policy"
    shutil.copytree(src, dest)
    return dest


def test_crafted_vecnormalize_pickle_is_never_unpickled(tmp_path):
    import pickle

    from agents.evaluate import load_policy

    marker = tmp_path / "pwned"
    folder = _policy_copy(tmp_path)
    (folder / "vecnormalize.npz").unlink()
    (folder / "SHA256SUMS").unlink()
    (folder / "vecnormalize.pkl").write_bytes(pickle.dumps(Touch(marker)))
    with pytest.raises(UnsafeFileError, match="vecnormalize.pkl is a pickle"):
        PPOPolicy(folder)
    with pytest.raises(UnsafeFileError):
        load_policy(f"ppo:{folder}")
    assert not marker.exists()
    pickle.loads((folder / "vecnormalize.pkl").read_bytes())  # the payload is live: the test can fail
    assert marker.exists()


def test_model_zip_pickles_are_replaced_not_unpickled(tmp_path):
    from stable_baselines3 import PPO

    marker = tmp_path / "pwned"
    folder = _policy_copy(tmp_path)
    (folder / "SHA256SUMS").unlink()
    poison_model(DEFAULT_POLICY_DIR / "model.zip", folder / "model.zip", "lr_schedule", marker)
    pol = PPOPolicy(folder)
    assert not marker.exists()
    ref = PPOPolicy(DEFAULT_POLICY_DIR)
    obs = np.random.default_rng(0).normal(size=(8, 20)).astype(np.float32)
    assert np.array_equal(pol.model.predict(obs, deterministic=True)[0], ref.model.predict(obs, deterministic=True)[0])
    with contextlib.suppress(Exception):
        PPO.load(str(folder / "model.zip"), device="cpu")  # SB3's own loader runs the payload: the test can fail
    assert marker.exists()


def test_model_zip_with_an_unknown_pickled_entry_is_refused(tmp_path):
    marker = tmp_path / "pwned"
    poison_model(DEFAULT_POLICY_DIR / "model.zip", tmp_path / "m.zip", "surprise", marker)
    with pytest.raises(UnsafeFileError, match="surprise"):
        load_ppo(tmp_path / "m.zip")
    assert not marker.exists()


def test_checksum_mismatch_is_refused(tmp_path, monkeypatch):
    folder = _policy_copy(tmp_path)
    assert "model.zip" in verify_checksums(folder)
    PPOPolicy(folder)  # intact copy loads
    raw = bytearray((folder / "model.zip").read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    (folder / "model.zip").write_bytes(bytes(raw))
    with pytest.raises(ChecksumError, match="model.zip: SHA-256 .* does not match"):
        PPOPolicy(folder)
    (folder / "model.zip").write_bytes((DEFAULT_POLICY_DIR / "model.zip").read_bytes())
    (folder / "vecnormalize.npz").write_bytes(b"x" + (DEFAULT_POLICY_DIR / "vecnormalize.npz").read_bytes())
    with pytest.raises(ChecksumError, match="vecnormalize.npz"):
        PPOPolicy(folder)


def test_a_shipped_folder_without_checksums_is_refused(tmp_path, monkeypatch):
    folder = _policy_copy(tmp_path)
    (folder / "SHA256SUMS").unlink()
    monkeypatch.setattr(learned_mod, "SHIPPED_POLICIES_DIR", folder.parent.resolve())
    with pytest.raises(ChecksumError, match="no SHA256SUMS"):
        PPOPolicy(folder)


@pytest.mark.parametrize("name", ["default", "structured"])
def test_shipped_policies_verify_and_hold_no_pickles(name):
    folder = DEFAULT_POLICY_DIR.parent / name
    checked = verify_checksums(folder, required=("model.zip", "vecnormalize.npz", "config.yaml"))
    assert set(checked) == {p.name for p in folder.iterdir() if p.name != "SHA256SUMS"}
    assert not list(folder.glob("*.pkl"))


def test_normalization_stats_round_trip_and_match_vecnormalize(tmp_path):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    venv = VecNormalize(make_vec_env("Pendulum-v1", n_envs=2, seed=0), gamma=0.97, clip_obs=3.0)
    venv.reset()
    for _ in range(50):
        venv.step(np.random.default_rng(0).uniform(-2, 2, (2, 1)))
    stats = NormalizationStats.from_vecnormalize(venv)
    back = NormalizationStats.load(stats.save(tmp_path / "s.npz"))
    obs = np.random.default_rng(1).normal(size=(16, 3)) * 5
    assert np.array_equal(back.normalize_obs(obs), venv.normalize_obs(obs))
    rebuilt = back.wrap(make_vec_env("Pendulum-v1", n_envs=2, seed=1), training=False)
    assert np.array_equal(rebuilt.normalize_obs(obs), venv.normalize_obs(obs))
    assert (rebuilt.gamma, rebuilt.clip_obs, rebuilt.ret_rms.count) == (0.97, 3.0, venv.ret_rms.count)
    # an object array (a pickle inside the npz) is refused
    np.savez(tmp_path / "bad.npz", format=np.int64(1), obs_mean=np.array([Touch(tmp_path / "x")], dtype=object))
    with pytest.raises(ValueError, match="not a normalisation statistics file"):
        NormalizationStats.load(tmp_path / "bad.npz")
    assert not (tmp_path / "x").exists()


def test_resume_refuses_a_pickled_checkpoint_statistics_file(tmp_path, capsys):
    import pickle

    marker = tmp_path / "pwned"
    ckpt = tmp_path / "old" / "checkpoints" / "rl_model_128_steps.zip"
    ckpt.parent.mkdir(parents=True)
    shutil.copy(DEFAULT_POLICY_DIR / "model.zip", ckpt)
    (ckpt.parent / "rl_model_vecnormalize_128_steps.pkl").write_bytes(pickle.dumps(Touch(marker)))
    assert main(["--config", str(SMOKE), "--resume", str(ckpt), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "rl_model_vecnormalize_128_steps.pkl is a pickle" in err and "agents.artifacts convert" in err
    assert err.count("\n") == 1 and not marker.exists()
