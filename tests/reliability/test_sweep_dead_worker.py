"""A sweep survives a killed Ray worker (loopback cluster): retried once, then a failed row; the rest finish."""

from __future__ import annotations

import functools
import os
import signal
import sys
from pathlib import Path

import pytest

os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"  # read when Ray is imported: keep it on 127.0.0.1
ray = pytest.importorskip("ray")

from ray.cluster_utils import Cluster  # noqa: E402

from mdep_env import sweep as msweep  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def _killing_launch(marks: str, launch: msweep.Launch) -> msweep.LaunchResult:
    """Launch 1's worker dies on its first attempt only; launch 2's on every attempt; the others run."""
    attempt = Path(marks) / f"{launch.index}.{len(list(Path(marks).glob(f'{launch.index}.*')))}"
    attempt.touch()
    if launch.index == 2 or (launch.index == 1 and attempt.name == "1.0"):
        os.kill(os.getpid(), signal.SIGKILL)
    return msweep.run_launch(launch)


@pytest.fixture(scope="module")
def cluster():
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 2})
    try:
        ray.init(address=c.address, log_to_driver=False)
        # the killing function is defined here: ship it by value (workers do not import the tests)
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
        yield c
    finally:
        ray.shutdown()
        c.shutdown()


@pytest.mark.slow
def test_a_killed_worker_is_retried_once_then_a_failed_row(cluster, tmp_path):
    grid = msweep.load_grid(ROOT / "configs" / "grids" / "tiny.yaml")
    launches = msweep.validate(grid)[:4]
    marks = tmp_path / "marks"
    marks.mkdir()
    results = msweep.run_ray(launches, 1.0, progress=False, fn=functools.partial(_killing_launch, str(marks)))
    assert [r.index for r in results] == [0, 1, 2, 3]
    assert not results[0].error and not results[1].error and not results[3].error
    assert "WorkerCrashedError" in results[2].error, results[2].error
    assert sorted(p.name for p in marks.iterdir() if p.name.startswith("2.")) == ["2.0", "2.1"]  # retried once
    assert sorted(p.name for p in marks.iterdir() if p.name.startswith("1.")) == ["1.0", "1.1"]
    paths = msweep.write_table(results, grid.keys, tmp_path / "out")
    rows = paths[0].read_text().splitlines()
    assert len(rows) == 5 and "WorkerCrashedError" in rows[3]
    serial = msweep.run_serial([launches[1]])
    assert results[1].physics() == serial[0].physics()  # the retried launch's numbers are the serial run's


@pytest.mark.slow
def test_an_embedded_sweep_starts_its_own_ray_while_another_cluster_runs(cluster, tmp_path):
    """``mdep sweep`` without --address while a Ray cluster runs on the machine: its own instance, not an attach
    (``ray.init(num_cpus=...)`` would attach to the running cluster and refuse the CPU count)."""
    import subprocess

    grid = tmp_path / "grid.yaml"
    grid.write_text("scenario: seed\nset:\n  launch.t_final_s: 5.0\ngrid:\n  ground_mirror.cutoff_ratio: [0.5, 0.6]\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("RAY_ADDRESS", None)
    r = subprocess.run(
        [sys.executable, "-m", "mdep_env.sweep", str(grid), "--num-cpus", "1", "--no-progress", "--out", "o"],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert len((tmp_path / "o" / "results.csv").read_text().splitlines()) == 3
