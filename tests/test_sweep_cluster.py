"""Both sweeps on a real two-node Ray cluster on loopback: work on both nodes, numbers equal to the serial run,
and a training sweep interrupted after its first trial resumes without rerunning it."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest
import yaml

# Ray reads this when imported: in this process and every Ray process it starts, it keeps Ray on 127.0.0.1
os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
ray = pytest.importorskip("ray")

from ray import tune  # noqa: E402
from ray.cluster_utils import Cluster  # noqa: E402

from agents import sweep as asweep  # noqa: E402
from mdep_env import sweep as msweep  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def cluster():
    """Two raylets (1 CPU each) on one GCS, all on 127.0.0.1; stopped whatever happens."""
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    try:
        c.add_node(num_cpus=1)
        c.wait_for_nodes()
        ray.init(address=c.address, log_to_driver=False)
        yield c
    finally:
        ray.shutdown()
        c.shutdown()


def _node_ids() -> set[str]:
    return {n["NodeID"] for n in ray.nodes() if n["Alive"]}


def test_mdep_sweep_two_nodes_equals_serial(cluster):
    grid = msweep.load_grid(ROOT / "configs" / "grids" / "tiny.yaml")
    launches = msweep.validate(grid)
    assert len(launches) == 8
    assert not msweep.start_ray(cluster.address)  # already connected: the connection is kept
    on_ray = msweep.run_ray(launches, grid.cpus_per_launch, progress=False)
    assert len(_node_ids()) == 2
    assert msweep.ray_node_addresses() == ["127.0.0.1"]  # both raylets on loopback
    assert {r.node_id for r in on_ray} == _node_ids(), "both nodes ran launches"
    assert not any(r.error for r in on_ray)
    serial = msweep.run_serial(launches)
    assert [r.index for r in on_ray] == list(range(8))
    for a, b in zip(on_ray, serial, strict=True):
        assert a.overrides == b.overrides
        assert a.physics() == b.physics()  # bit for bit (all finite: the grid has a thermal model)


def _reports_of(result) -> list[dict]:
    with open(Path(result.path) / "result.json") as fh:
        return [json.loads(line) for line in fh if line.strip()]


def _same_numbers(tune_report: dict, serial_report: dict) -> None:
    skip = {*asweep.TIMING_KEYS, "run_dir"}
    keys = set(serial_report) - skip
    assert keys <= set(tune_report)
    assert {k: tune_report[k] for k in keys} == {k: serial_report[k] for k in keys}


def test_agents_sweep_two_nodes_equals_serial(cluster, tmp_path):
    cfg = ROOT / "configs" / "sweeps" / "tiny.yaml"
    table = asweep.run_sweep(cfg, out=tmp_path / "sweep", address=cluster.address)
    assert table["finished"] == table["expected"] == 2
    nodes = {t["metrics"]["node_id"] for t in table["trials"]}
    assert nodes == _node_ids(), "the two trials ran on the two nodes"
    assert (tmp_path / "sweep" / "results.md").exists() and (tmp_path / "sweep" / "results.json").exists()
    spec = asweep.load_sweep(cfg)
    grid = tune.Tuner.restore(str(tmp_path / "sweep" / "tune" / "tiny"), asweep.trial).get_results()
    assert len(grid) == 2
    for r in grid:
        run_dir = Path(r.metrics["run_dir"])
        for f in ("model.zip", "vecnormalize.npz", "config.yaml", "meta.json", "evaluations.npz", "learning_curve.png"):
            assert (run_dir / f).exists(), f
        reports: list[dict] = []
        asweep.run_trial(spec, r.config, tmp_path / "serial" / run_dir.name, lambda m, _f, out=reports: out.append(m))
        on_tune = _reports_of(r)
        assert [m["timesteps"] for m in reports] == [512, 1024, 1024]  # two intermediate evaluations, the final
        assert len(on_tune) == len(reports)
        for a, b in zip(on_tune, reports, strict=True):
            _same_numbers(a, b)


class _InterruptAfterFirstTrial(tune.Callback):
    """Press Ctrl-C (SIGINT to this process) once, as soon as the first trial has finished.

    Tuner.restore brings back the run's callbacks, so "once" is a file, not an attribute.
    """

    def __init__(self, once: Path) -> None:
        self.once = once

    def on_trial_complete(self, iteration, trials, trial, **info):
        if not self.once.exists():
            self.once.touch()
            os.kill(os.getpid(), signal.SIGINT)


def test_interrupted_sweep_resumes_without_rerunning(cluster, tmp_path):
    sweep_file = tmp_path / "resume.yaml"
    sweep_file.write_text(yaml.safe_dump({
        "name": "resume",
        "train_config": str(ROOT / "configs" / "sweeps" / "tiny_ppo.yaml"),
        "n_timesteps": 256,
        "param_space": {"seed": {"grid_search": [0, 1]}},
        "max_concurrent_trials": 1,
        "evaluation": {"episodes": 1, "every": 128},
    }))
    out = tmp_path / "sweep"
    first = asweep.run_sweep(sweep_file, out=out, callbacks=[_InterruptAfterFirstTrial(tmp_path / 'interrupted')])
    assert first["finished"] == 1 and first["expected"] == 2
    (done,) = first["trials"]
    done_dir = Path(done["metrics"]["run_dir"])
    marker = done_dir / "sweep_result.json"
    stamp = (marker.stat().st_mtime_ns, (done_dir / "model.zip").stat().st_mtime_ns)
    with pytest.raises(asweep.SweepError, match="exists: continue it with --resume"):
        asweep.run_sweep(sweep_file, out=out)
    second = asweep.run_sweep(sweep_file, out=out, resume=True)
    assert second["finished"] == 2
    again = [t for t in second["trials"] if t["metrics"]["run_dir"] == str(done_dir)]
    ours = set(json.loads(marker.read_text())) - {"params"}  # what run_trial reported (not Tune's bookkeeping)
    assert len(again) == 1
    assert {k: again[0]["metrics"][k] for k in ours} == {k: done["metrics"][k] for k in ours}
    assert (marker.stat().st_mtime_ns, (done_dir / "model.zip").stat().st_mtime_ns) == stamp, "trial 1 was rerun"
    grid = tune.Tuner.restore(str(out / "tune" / "resume"), asweep.trial).get_results()
    finished_first = [r for r in grid if r.metrics["run_dir"] == str(done_dir)]
    # its reports at 128 and 256 steps and the final one, not repeated
    assert [m["timesteps"] for m in _reports_of(finished_first[0])] == [128, 256, 256]
