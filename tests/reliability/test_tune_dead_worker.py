"""A training sweep (``agents.sweep``, Ray Tune) survives a killed trial worker: retried once, then a failed row.

The trainable here kills its own worker process (SIGKILL: no Python cleanup, as an OOM kill or a lost
node) instead of training, so the test costs Ray's start and a few actor restarts, not a training.
"""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

import pytest
import yaml

os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"  # read when Ray is imported: keep it on 127.0.0.1
ray = pytest.importorskip("ray")

from agents import sweep as asweep  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def _dying_trial(config: dict, spec: asweep.SweepSpec, runs_dir: str) -> None:
    """Seed 1's worker dies on its first attempt only, seed 2's on every attempt; seed 0 reports at once."""
    from ray import tune

    seed = config["agents.seed"]
    marks = Path(runs_dir).parent / "marks"
    marks.mkdir(parents=True, exist_ok=True)
    attempt = marks / f"{seed}.{len(list(marks.glob(f'{seed}.*')))}"
    attempt.touch()
    if seed == 2 or (seed == 1 and attempt.name == "1.0"):
        os.kill(os.getpid(), signal.SIGKILL)
    tune.report({"final": True, "delta_v_mean": 0.1 + 0.01 * seed, "violations": 0, "episodes": 1,
                 "run_dir": str(Path(runs_dir) / f"seed{seed}"), "timesteps": 1})


@pytest.mark.slow
def test_a_killed_trial_is_retried_once_then_a_failed_row(tmp_path):
    sweep_file = tmp_path / "dying.yaml"
    sweep_file.write_text(yaml.safe_dump({
        "name": "dying",
        "train_config": str(ROOT / "configs" / "sweeps" / "tiny_ppo.yaml"),
        "param_space": {"seed": {"grid_search": [0, 1, 2]}},
        "max_concurrent_trials": 1,
    }))
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers do not import the tests
    out = tmp_path / "sweep"
    table = asweep.run_sweep(sweep_file, out=out, num_cpus=1, trainable=_dying_trial)
    marks = sorted(p.name for p in (out / "marks").iterdir())
    assert marks == ["0.0", "1.0", "1.1", "2.0", "2.1"], marks  # each killed trial restarted once, not more
    assert table["finished"] == 2 and table["expected"] == 3
    assert sorted(t["params"]["agents.seed"] for t in table["trials"]) == [0, 1]
    (failed,) = table["failed"]
    assert failed["params"]["agents.seed"] == 2
    assert "died" in failed["error"].lower() or "ActorError" in failed["error"], failed["error"]
    md = (out / "results.md").read_text()
    assert "2 of 3 trials finished" in md and "1 trial(s) failed" in md and "agents.seed=2" in md
    assert asweep.markdown(table) == md
