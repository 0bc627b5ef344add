"""Training loses nothing: interrupts save and resume appends, run folders are locked, logs are written."""

import csv
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.run_folder import LOCK_FILE, RunFolderError, RunLock
from agents.train import main, train

ROOT = Path(__file__).resolve().parents[2]

# 10-step launches, 64 env steps per update, an evaluation and a checkpoint every 128 env steps
TINY = {
    "MDEP-v0": {
        "n_envs": 2,
        "n_timesteps": 256,
        "policy": "MlpPolicy",
        "n_steps": 32,
        "batch_size": 64,
        "n_epochs": 1,
        "normalize": "dict(norm_obs=True, norm_reward=True, gamma=0.99)",
        "policy_kwargs": "dict(net_arch=[16, 16], activation_fn=nn.Tanh)",
        "env_kwargs": "dict(overrides={'launch.t_final_s': 50.0}, control_interval_s=5.0)",
        "env_wrapper": [{"agents.common.StructuredActionWrapper": {"shaping_penalty": 20.0, "shaping_margin": 0.985}}],
    },
    "agents": {"seed": 0, "eval_freq": 128, "n_eval_episodes": 2, "checkpoint_freq": 128},
}


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    return path


def _monitor_rows(run: Path) -> tuple[list[str], list[list[float]]]:
    lines = (run / "monitor" / "vec.monitor.csv").read_text().splitlines()
    return lines, [list(map(float, ln.split(","))) for ln in lines[2:]]


def _progress_steps(run: Path) -> list[int]:
    with open(run / "progress.csv") as fh:
        return [int(r["time/total_timesteps"]) for r in csv.DictReader(fh)]


def test_sigint_saves_the_run_and_resume_keeps_the_whole_history(tiny, tmp_path):
    run = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "agents.train", "--config", str(tiny), "--out", str(run), "--n-timesteps", "100000"]
    # stdout is a pipe: progress "auto" gives plain lines; verbose 1 (default) prints SB3's logger table
    cmd += ["--progress-every-steps", "64", "--progress-every-s", "1000"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    try:
        seen = []
        for line in proc.stdout:
            seen.append(line)
            steps = int(line.split()[1].split("/")[0]) if line.startswith("progress:") else 0
            # halfway: after the first checkpoint and evaluation
            if steps >= 320 and list((run / "checkpoints").glob("*.zip")) and (run / "evaluations.npz").exists():
                break
        else:
            pytest.fail(f"training ended before the interrupt: {seen} {proc.stderr.read()}")
        assert (run / LOCK_FILE).exists()
        prog = [ln for ln in seen if ln.startswith("progress: ")]
        assert prog[0].startswith("progress: 64/100000 steps (0.1 %)") and "steps/s" in prog[0]
        assert any("total_timesteps" in ln for ln in seen)  # SB3's logger table
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=300)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert err.strip().count("\n") == 0 and err.startswith("agents.train: interrupted by SIGINT"), err
    RunLock(run).acquire().release()  # free again (the file stays: unlinking a held lock lets two processes hold it)
    meta = json.loads((run / "meta.json").read_text())
    n1 = meta["timesteps"]
    assert meta["status"] == "interrupted" and meta["signal"] == "SIGINT" and 320 <= n1 < 100000
    for f in ("model.zip", "vecnormalize.npz", "progress.csv", "evaluations.npz", "config.yaml"):
        assert (run / f).exists(), f
    ev1 = dict(np.load(run / "evaluations.npz"))
    lines1, rows1 = _monitor_rows(run)
    steps1 = _progress_steps(run)
    assert len(ev1["timesteps"]) >= 2 and rows1 and steps1

    # a folder holding a run is not trained over
    assert main(["--config", str(tiny), "--out", str(run)]) == 2

    out = train(tiny, resume=run / "model.zip", n_timesteps=n1 + 256, progress_bar=False, verbose=0)
    assert out == run
    meta = json.loads((run / "meta.json").read_text())
    assert meta["status"] == "finished" and meta["timesteps"] >= n1 + 256
    assert [(s["status"], s["timesteps_start"]) for s in meta["segments"]] == [("interrupted", 0), ("finished", n1)]
    assert meta["segments"][0]["timesteps_end"] == n1
    ev = dict(np.load(run / "evaluations.npz"))
    k = len(ev1["timesteps"])
    assert np.array_equal(ev["timesteps"][:k], ev1["timesteps"]) and np.array_equal(ev["results"][:k], ev1["results"])
    assert len(ev["timesteps"]) > k and ev["timesteps"][k] > n1
    lines, rows = _monitor_rows(run)
    assert lines[:2] == lines1[:2] and sum(ln.startswith("#") for ln in lines) == 1  # one header
    assert rows[: len(rows1)] == rows1 and len(rows) > len(rows1)
    t = [r[2] for r in rows]
    assert t == sorted(t)  # the t column continues from the first start
    steps = _progress_steps(run)
    assert steps[: len(steps1)] == steps1 and steps[len(steps1)] > n1 and steps == sorted(steps)
    assert meta["eval_timesteps"] == [int(x) for x in ev["timesteps"]]


def test_sigterm_in_process_saves_and_marks_the_run(tiny, tmp_path):
    from stable_baselines3.common.callbacks import BaseCallback

    class TermAt(BaseCallback):
        def _on_step(self):
            if self.num_timesteps >= 130:
                os.kill(os.getpid(), signal.SIGTERM)
            return True

    previous = signal.getsignal(signal.SIGTERM)
    run = train(tiny, out=tmp_path / "run", n_timesteps=100000, progress_bar=False, verbose=0, callbacks=[TermAt()])
    meta = json.loads((run / "meta.json").read_text())
    assert meta["status"] == "interrupted" and meta["signal"] == "SIGTERM"
    assert 130 <= meta["timesteps"] <= 132  # stopped at the next env step
    assert signal.getsignal(signal.SIGTERM) is previous
    assert (run / "model.zip").exists() and (run / "vecnormalize.npz").exists()
    assert list((run / "checkpoints").glob("rl_model_128_steps.zip"))
    assert list((run / "checkpoints").glob("rl_model_vecnormalize_128_steps.npz"))


def test_report_hook_sees_evaluations_and_can_stop(tiny, tmp_path):
    reports = []

    def hook(r):
        reports.append(r)
        return r["timesteps"] < 150

    run = train(tiny, out=tmp_path / "run", progress_bar=False, verbose=0, report=hook, report_every_steps=64)
    meta = json.loads((run / "meta.json").read_text())
    assert meta["status"] == "stopped" and meta["timesteps"] == 192
    evals = [r for r in reports if r["evaluated"]]
    assert evals and evals[0]["eval_timesteps"] == 128 and np.isfinite(evals[0]["eval_return_mean"])
    assert [r["timesteps"] for r in reports] == sorted(r["timesteps"] for r in reports)
    assert meta["eval_return_mean"][0] == pytest.approx(evals[0]["eval_return_mean"])


def test_lock_refuses_a_second_training_and_stale_locks_are_taken_over(tiny, tmp_path, capsys):
    run = tmp_path / "run"
    with RunLock(run):
        assert main(["--config", str(tiny), "--out", str(run)]) == 2
        err = capsys.readouterr().err
        assert "in use by another training" in err and f"pid {os.getpid()}" in err and err.count("\n") == 1
        with pytest.raises(RunFolderError):
            RunLock(run).acquire()
    RunLock(run).acquire().release()  # free again (the file stays: unlinking a held lock lets two processes hold it)
    # a lock left by a process that died (no flock held any more) is taken over
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (run / LOCK_FILE).write_text(f"pid {dead.pid} on {os.uname().nodename}\n")
    lock = RunLock(run).acquire()
    assert (run / LOCK_FILE).read_text().startswith(f"pid {os.getpid()} ")
    lock.release()


def test_a_finished_run_is_overwritten_only_with_force(tiny, tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "meta.json").write_text(json.dumps({"status": "finished", "timesteps": 999}))
    (run / "model.zip").write_bytes(b"old")
    (run / "notes.txt").write_text("mine")
    assert main(["--config", str(tiny), "--out", str(run)]) == 2
    assert "holds a run (finished" in capsys.readouterr().err
    assert (run / "model.zip").read_bytes() == b"old"
    train(tiny, out=run, n_timesteps=64, progress_bar=False, verbose=0, force=True)
    meta = json.loads((run / "meta.json").read_text())
    assert meta["status"] == "finished" and meta["timesteps"] == 64
    assert (run / "notes.txt").read_text() == "mine"  # --force removes only the run's own files


def test_tensorboard_events_are_written(tiny, tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run = train(tiny, out=tmp_path / "run", n_timesteps=128, tensorboard=True, progress_bar=False, verbose=0)
    events = list((run / "tb").glob("events.out.tfevents.*"))
    assert events
    acc = EventAccumulator(str(run / "tb"))
    acc.Reload()
    tags = acc.Tags()["scalars"]
    assert "train/value_loss" in tags and "eval/mean_reward" in tags
    assert [e.step for e in acc.Scalars("eval/mean_reward")] == [128]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--n-timesteps", "-5"], "--n-timesteps: -5 is out of range; allowed [1, "),
        (["--n-timesteps", "0"], "--n-timesteps: 0 is out of range; allowed [1, "),
        (["--checkpoint-minutes", "nan"], "--checkpoint-minutes: nan is out of range; allowed (0, "),
        (["--resume", "nope/model.zip"], "nope/model.zip: no such checkpoint file"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(tiny, tmp_path, capsys, args, message):
    try:
        code = main(["--config", str(tiny), "--out", str(tmp_path / "run"), *args])
    except SystemExit as exc:  # argparse
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err


def test_resume_names_the_missing_statistics_file(tiny, tmp_path, capsys):
    ckpt = tmp_path / "old" / "checkpoints" / "rl_model_128_steps.zip"
    ckpt.parent.mkdir(parents=True)
    ckpt.write_bytes(b"not read")
    assert main(["--config", str(tiny), "--resume", str(ckpt), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "rl_model_vecnormalize_128_steps.npz do not exist" in err and err.count("\n") == 1


@pytest.mark.parametrize(
    "section, key, value, message",
    [
        ("MDEP-v0", "n_timesteps", -5, "n_timesteps = -5 must be an integer >= 1"),
        ("MDEP-v0", "frame_stack", 4, "not supported"),
        ("MDEP-v0", "learning_rat", 1e-3, "unknown keys ['learning_rat']"),
        ("agents", "eval_freq", 0, "agents.eval_freq = 0"),
        ("agents", "checkpoint_minutes", -1, "agents.checkpoint_minutes"),
        ("agents", "vec_env", "threads", "agents.vec_env"),
    ],
)
def test_bad_config_values_are_one_line_errors(tmp_path, capsys, section, key, value, message):
    cfg = json.loads(json.dumps(TINY))
    cfg[section][key] = value
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(cfg))
    assert main(["--config", str(path), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and str(path) in err
