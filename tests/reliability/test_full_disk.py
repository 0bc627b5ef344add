"""No work lost on a full disk: a write that fails leaves the previous file intact, and a training run says it failed.

The disk is "full" for a subprocess through ``RLIMIT_FSIZE`` (with SIGXFSZ ignored, a write past the
limit fails with EFBIG, as a write on a full disk fails with ENOSPC).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]

LIMITED = """
import resource, runpy, signal, sys
{warm}
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
{body}
"""


def _run_limited(body: str, limit: int, cwd: Path, warm: str = "", timeout: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "XDG_STATE_HOME": str(cwd / "state")}
    if warm:  # in its own process first: a cold cache's compile notices and cache writes stay out of the limited run
        subprocess.run([sys.executable, "-c", warm], check=True, capture_output=True, timeout=timeout, cwd=cwd, env=env)
    code = LIMITED.format(warm=warm, limit=int(limit), body=body)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, cwd=cwd, env=env)


def test_a_write_past_the_disk_leaves_the_previous_file_and_no_temporary(tmp_path):
    target = tmp_path / "results.json"
    target.write_text(json.dumps({"kept": [1, 2, 3]}))
    r = _run_limited(
        f"from mdep_env.safe_io import write_json_atomic\nwrite_json_atomic({str(target)!r}, {{'x': 'y' * 100000}})",
        limit=10_000, cwd=tmp_path,
    )
    assert r.returncode != 0 and "File too large" in r.stderr
    assert json.loads(target.read_text()) == {"kept": [1, 2, 3]}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]


def test_benchmark_update_on_a_full_disk_keeps_the_earlier_results(tmp_path):
    """``agents.benchmark --update`` replacing results.json: the kept rows survive a write that fails."""
    out = tmp_path / "bench"
    out.mkdir()
    earlier = {"MDEP-Delayed-v0": {"best_constant": {"safe_score_mean": 0.5}}}
    (out / "results.json").write_text(json.dumps(earlier))
    body = (
        "import agents.benchmark as b\n"
        "b.evaluate_task = lambda *a, **k: {'best_constant': {'safe_score_mean': 0.6, 'pad': 'x' * 200000}}\n"
        f"sys.exit(b.main(['--tasks', 'MDEP-v0', '--episodes', '1', '--out', {str(out)!r}, '--update']))"
    )
    r = _run_limited(body, limit=100_000, cwd=tmp_path, warm="import agents.benchmark, matplotlib.pyplot")
    assert r.returncode != 0, r.stderr
    assert json.loads((out / "results.json").read_text()) == earlier
    assert not [p for p in out.iterdir() if p.name.startswith(".")], list(out.iterdir())


TINY = {
    "MDEP-v0": {
        "n_envs": 2,
        "n_timesteps": 512,
        "policy": "MlpPolicy",
        "n_steps": 32,
        "batch_size": 64,
        "n_epochs": 1,
        "normalize": "dict(norm_obs=True, norm_reward=True, gamma=0.99)",
        "policy_kwargs": "dict(net_arch=[16, 16])",
        "env_kwargs": "dict(overrides={'launch.t_final_s': 50.0}, control_interval_s=5.0)",
    },
    "agents": {"seed": 0, "eval_freq": 128, "n_eval_episodes": 2, "checkpoint_freq": 128},
}
# a whole episode first: numba compiles (and caches) lazily, and its cache writes must not meet the limit
WARM_TRAIN = """import numpy as np, gymnasium as gym, mdep_env, agents.callbacks, agents.run_folder
env = gym.make('MDEP-v0', overrides={'launch.t_final_s': 50.0}, control_interval_s=5.0)
env.reset(seed=0)
while not any(env.step(env.action_space.sample())[2:4]):
    pass
# training steps the batched env (agents.vec_env: auto), whose kernels compile and cache on their own
from agents.vec_env import MDEPBatchedVecEnv
venv = MDEPBatchedVecEnv('MDEP-v0', 2, env_kwargs=dict(overrides={'launch.t_final_s': 50.0}, control_interval_s=5.0))
venv.reset()
while not venv.step(np.zeros((2, *venv.action_space.shape), np.float32))[2].any():
    pass"""


@pytest.fixture
def tiny(tmp_path) -> Path:
    p = tmp_path / "tiny.yaml"
    p.write_text(yaml.safe_dump(TINY))
    return p


def test_training_on_a_full_disk_is_marked_failed_with_one_line(tiny, tmp_path):
    run = tmp_path / "run"
    body = (
        f"sys.argv = ['agents.train', '--config', {str(tiny)!r}, '--out', {str(run)!r}, '--verbose', '0', '--no-progress']\n"
        "runpy.run_module('agents.train', run_name='__main__')"
    )
    # room for meta.json, config.yaml and the logs; not for a model zip (the first checkpoint, at 128 steps)
    r = _run_limited(body, limit=12_000, cwd=tmp_path, warm=WARM_TRAIN)
    assert r.returncode == 2, r.stderr[-3000:]
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr[-3000:]
    assert "File too large" in lines[0] and "disk is full" in lines[0], lines
    meta = json.loads((run / "meta.json").read_text())
    assert meta["status"] == "failed" and "File too large" in meta["error"] and "pid" not in meta
    leftovers = [p.relative_to(run) for p in run.rglob("*") if ".tmp" in p.name]
    assert not leftovers, leftovers


def _finished_run(tiny: Path, run: Path) -> Path:
    from agents.train import train

    train(tiny, out=run, n_timesteps=256, progress_bar=False, verbose=0)
    return run


def test_resume_with_a_truncated_evaluations_file_fails_with_one_line_and_seeds_nothing(tiny, tmp_path, capsys):
    from agents.train import main

    run = _finished_run(tiny, tmp_path / "run")
    ev = (run / "evaluations.npz").read_bytes()
    (run / "evaluations.npz").write_bytes(ev[: len(ev) // 2])  # a write cut short by SB3's in-place savez
    new = tmp_path / "new"
    assert main(["--config", str(tiny), "--resume", str(run / "model.zip"), "--out", str(new), "--n-timesteps", "512"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "evaluations.npz" in err and "move it aside" in err, err
    # nothing seeded: the same command works once the file is moved aside, without --force
    assert not new.exists() or not [p.name for p in new.iterdir() if not p.name.startswith(".")]
    (run / "evaluations.npz").rename(run / "evaluations.npz.broken")
    assert main(["--config", str(tiny), "--resume", str(run / "model.zip"), "--out", str(new), "--n-timesteps", "512",
                 "--verbose", "0", "--no-progress"]) == 0
    assert json.loads((new / "meta.json").read_text())["status"] == "finished"


def test_a_resume_that_fails_while_loading_leaves_no_half_seeded_folder(tiny, tmp_path, capsys):
    from agents.train import main

    run = _finished_run(tiny, tmp_path / "run")
    (run / "model.zip").write_bytes(b"PK\x03\x04 not a zip")  # a checkpoint that cannot be loaded
    new = tmp_path / "new"
    assert main(["--config", str(tiny), "--resume", str(run / "model.zip"), "--out", str(new)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "model.zip" in err, err
    assert not [p.name for p in new.iterdir() if not p.name.startswith(".")]  # no progress.csv, monitor, evaluations...


def test_evaluations_file_is_replaced_atomically(tiny, tmp_path):
    """EvalCallback's evaluations.npz is replaced, not rewritten in place: a write that fails keeps the last one."""
    run = tmp_path / "run"
    body = (
        f"sys.argv = ['agents.train', '--config', {str(tiny)!r}, '--out', {str(run)!r}, '--verbose', '0', '--no-progress']\n"
        "import agents.callbacks as cb, numpy as np\n"
        "real = np.savez\n"
        "calls = []\n"
        "def savez(path, **kw):\n"
        "    calls.append(path)\n"
        "    if len(kw.get('timesteps', [])) == 2:\n"
        "        real(path, **kw)\n"
        "        with open(str(path) if str(path).endswith('.npz') else str(path) + '.npz', 'r+b') as fh:\n"
        "            fh.truncate(40)\n"
        "        raise OSError(28, 'No space left on device')\n"
        "    return real(path, **kw)\n"
        "np.savez = savez\n"
        "runpy.run_module('agents.train', run_name='__main__')"
    )
    r = _run_limited(body, limit=1 << 30, cwd=tmp_path, warm=WARM_TRAIN)
    assert r.returncode == 2 and "No space left on device" in r.stderr, r.stderr[-3000:]
    with np.load(run / "evaluations.npz") as d:  # the first evaluation's file, whole
        assert list(d["timesteps"]) == [128]
    assert json.loads((run / "meta.json").read_text())["status"] == "failed"
