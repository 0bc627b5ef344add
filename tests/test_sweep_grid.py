"""mdep sweep and agents.sweep without Ray: grid files, validation before anything runs, one launch = mdep simulate."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from mdep_env import sweep
from mdep_env.cli import main as mdep_main

ROOT = Path(__file__).resolve().parents[1]
SHORT = {"launch.t_final_s": 20.0, "solver.rtol": 1e-8}


def _write(tmp_path: Path, data: dict, name: str = "grid.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def _no_launch(*_a, **_k):
    raise AssertionError("a launch (or Ray) started although a grid point failed validation")


def test_failing_points_listed_before_anything_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sweep, "start_ray", _no_launch)
    monkeypatch.setattr(sweep, "run_launch", _no_launch)
    monkeypatch.setattr(sweep, "run_serial", _no_launch)
    grid = _write(tmp_path, {
        "scenario": "seed",
        "set": SHORT,
        "grid": {"laser.power_W": [1e10, -1.0], "ground_mirror.cutoff_ratio": [0.5, 20.0]},
    })
    out = tmp_path / "out"
    assert mdep_main(["sweep", str(grid), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    # points in product order: (1e10, 0.5) ok, (1e10, 20) bad cut-off, (-1, 0.5) and (-1, 20) bad power
    assert len(err) == 3, err
    assert err[0].startswith("mdep sweep: grid point 1 (laser.power_W=10000000000.0, ground_mirror.cutoff_ratio=20.0): ")
    assert "ground_mirror.cutoff_ratio = 20.0 is out of range; allowed [0.0, 10.0]" in err[0]
    assert err[1].startswith("mdep sweep: grid point 2 (laser.power_W=-1.0, ground_mirror.cutoff_ratio=0.5): ")
    assert err[2].startswith("mdep sweep: grid point 3 (")
    assert all("laser.power_W = -1.0 is out of range" in e for e in err[1:])
    assert "Traceback" not in "\n".join(err)
    assert not out.exists()


def test_thermal_key_of_a_point_is_validated(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sweep, "start_ray", _no_launch)
    grid = _write(tmp_path, {"set": SHORT, "thermal": {"model": "band"},
                             "grid": {"thermal.variant": ["nominal", "bogus"]}})
    assert mdep_main(["sweep", str(grid), "--out", str(tmp_path / "o")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("mdep sweep: grid point 1 (thermal.variant='bogus'): thermal.variant = 'bogus' is not allowed")


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ({"start": 0.3, "stop": 1.0}, "grid.ground_mirror.cutoff_ratio = "),
        ({"start": 0.3, "stop": 1.0, "num": 0}, "grid.ground_mirror.cutoff_ratio.num = 0 must be an integer"),
        ({"start": 0.0, "stop": 1.0, "num": 3, "log": True}, "a log range needs start > 0"),
        ([], "grid.ground_mirror.cutoff_ratio is an empty list"),
    ],
)
def test_malformed_range_is_one_line_exit_2(tmp_path, capsys, entry, message):
    grid = _write(tmp_path, {"grid": {"ground_mirror.cutoff_ratio": entry}})
    assert mdep_main(["sweep", str(grid)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert message in line


def test_unknown_grid_key_and_size_bound(tmp_path):
    with pytest.raises(sweep.GridError, match=r"unknown grid key\(s\) \['gird'\]"):
        sweep.load_grid({"gird": {}})
    n = int(math.isqrt(sweep.MAX_LAUNCHES)) + 1
    big = {"grid": {"laser.power_W": {"start": 1e9, "stop": 1e10, "num": n},
                    "launch.q0_m": {"start": 1e7, "stop": 1e8, "num": n}}}
    with pytest.raises(sweep.GridError, match="allowed at most"):
        sweep.load_grid(big)


def test_ranges_lists_points_and_shared_overrides():
    g = sweep.load_grid({
        "set": {"solver.rtol": 1e-8},
        "points": [{"laser.power_W": 1e10}, {"laser.power_W": 5e10}],
        "grid": {"ground_mirror.cutoff_ratio": {"start": 0.4, "stop": 0.7, "num": 4},
                 "launch.q0_m": {"start": 1e6, "stop": 1e8, "num": 3, "log": True},
                 "model.convention": ["einstein", "seed"]},
    })
    assert len(g.points) == 2 * 4 * 3 * 2
    assert g.keys == ["laser.power_W", "ground_mirror.cutoff_ratio", "launch.q0_m", "model.convention"]
    assert all(p["solver.rtol"] == 1e-8 for p in g.points)
    cut = sorted({p["ground_mirror.cutoff_ratio"] for p in g.points})
    np.testing.assert_allclose(cut, [0.4, 0.5, 0.6, 0.7])
    q0 = sorted({p["launch.q0_m"] for p in g.points})
    np.testing.assert_allclose(q0, [1e6, 1e7, 1e8])
    # the first key varies slowest: point 0 .. 11 have power 1e10
    assert [p["laser.power_W"] for p in g.points[:12]] == [1e10] * 12


def test_a_launch_is_mdep_simulate(tmp_path, capsys):
    """One row's numbers equal `mdep simulate --thermal --json` of the same scenario."""
    g = sweep.load_grid({"set": SHORT, "thermal": {"model": "band"}, "grid": {"ground_mirror.cutoff_ratio": [0.6]}})
    (launch,) = sweep.validate(g)
    row = sweep.run_launch(launch)
    sets = [f"{k}={v}" for k, v in {**SHORT, "ground_mirror.cutoff_ratio": 0.6}.items()]
    argv = ["simulate", "seed", "--thermal", "--json"] + [a for s in sets for a in ("--set", s)]
    assert mdep_main(argv) == 0
    ref = json.loads(capsys.readouterr().out)
    assert row.delta_v_over_c == ref["delta_v_over_c"]
    assert row.peak_temperature_K == ref["peak_temperature_K"]
    assert row.ledger_relative_residual == ref["ledger"]["relative_residual"]
    assert abs(row.ledger_relative_residual) < 1e-6  # einstein convention: the ledger closes


def test_table_csv_and_parquet(tmp_path):
    g = sweep.load_grid({"set": SHORT, "grid": {"model.convention": ["einstein", "seed"]}})
    rows = sweep.run_serial(sweep.validate(g))
    paths = sweep.write_table(rows, g.keys, tmp_path)
    text = paths[0].read_text().splitlines()
    assert text[0] == ("index,model.convention,delta_v_over_c,peak_temperature_K,ledger_relative_residual,"
                       "wall_time_s,node_id,error")
    assert len(text) == 3
    assert text[1].split(",")[3] == ""  # no thermal section: no peak temperature
    assert float(text[1].split(",")[2]) == rows[0].delta_v_over_c  # written with repr: exact
    pq = pytest.importorskip("pyarrow.parquet")
    t = pq.read_table(tmp_path / "results.parquet").to_pydict()
    assert t["model.convention"] == ["einstein", "seed"]
    assert t["delta_v_over_c"] == [r.delta_v_over_c for r in rows]


def test_sweep_file_errors_name_the_field(tmp_path, capsys):
    from agents import sweep as asweep

    base = {"train_config": str(ROOT / "configs" / "sweeps" / "tiny_ppo.yaml")}
    bad = [
        ({"param_space": {"learning_rat": {"grid_search": [1e-4]}}}, "param_space.learning_rat: not a PPO"),
        ({"param_space": {"agents.sed": 0}}, "param_space.agents.sed: unknown agents setting"),
        ({"param_space": {"seed": {"grid": [0, 1]}}}, "param_space.seed = {'grid': [0, 1]}: a search-space entry"),
        ({"evaluation": {"episodes": 0}}, "evaluation.episodes = 0 must be an integer in [1, 100]"),
        ({"cpus_per_trial": 0}, "cpus_per_trial = 0 is out of range"),
        ({"trian_config": "x"}, "unknown sweep key(s) ['trian_config']"),
    ]
    for extra, message in bad:
        p = _write(tmp_path, {**base, **extra}, "sweep.yaml")
        assert asweep.main(["--config", str(p), "--out", str(tmp_path / "o")]) == 2
        (line,) = capsys.readouterr().err.strip().splitlines()
        assert line.startswith("agents.sweep: ") and message in line, line
    assert not (tmp_path / "o").exists()


def test_trial_config_applies_parameters():
    from agents import sweep as asweep

    spec = asweep.load_sweep(ROOT / "configs" / "sweeps" / "tiny.yaml")
    data = asweep.trial_config(spec, {"agents.seed": 3, "learning_rate": 1e-3, "agents.vec_env": "mdep"})
    assert data["agents"]["seed"] == 3 and data["agents"]["vec_env"] == "mdep"
    assert data["MDEP-v0"]["learning_rate"] == 1e-3
    assert data["MDEP-v0"]["n_timesteps"] == 1024


def test_ray_up_cluster_file_matches_rays_schema():
    jsonschema = pytest.importorskip("jsonschema")
    autoscaler = pytest.importorskip("ray.autoscaler")
    schema = json.loads((Path(autoscaler.__file__).parent / "ray-schema.json").read_text())
    cfg = yaml.safe_load((ROOT / "configs" / "ray" / "cluster.yaml").read_text())
    jsonschema.validate(cfg, schema)
    assert cfg["provider"]["type"] == "local"


def test_cutoff_grid_file_is_the_cutoff_study():
    """configs/grids/cutoff.yaml runs the launches of mdep cutoff-study (now itself a grid of mdep_env.sweep)."""
    from mdep_env.studies.cutoff import study

    g = sweep.load_grid(ROOT / "configs" / "grids" / "cutoff.yaml")
    assert len(g.points) == 30
    launches = sweep.validate(g)
    wc = np.linspace(0.3, 1.0, 15)
    picked = [launches[15 + 0], launches[15 + 6]]  # q0 = 5e-7 l_rel, w_c / w_L = 0.3 and 0.6
    rows = sweep.run_serial(picked)
    ref = study(wc[[0, 6]], 5e-7, t_final_s=2000.0)
    assert [r.overrides["ground_mirror.cutoff_ratio"] for r in rows] == list(wc[[0, 6]])
    assert [r.delta_v_over_c for r in rows] == list(ref["delta_v_over_c"])
    assert [r.peak_temperature_K for r in rows] == list(ref["peak_T_K"])


def test_sweep_trains_the_train_configs_algorithm(tmp_path):
    """A SAC config named by its folder (configs/sac/): its keys are the swept ones, and the trial trains SAC."""
    from agents import sweep as asweep

    folder = tmp_path / "sac"
    folder.mkdir()
    shutil.copy(ROOT / "configs" / "sac" / "smoke.yaml", folder / "smoke.yaml")  # no agents.algo: the folder says
    base = {"train_config": str(folder / "smoke.yaml"), "evaluation": {"episodes": 1, "every": 10**9}}
    p = _write(tmp_path, {**base, "param_space": {"n_epochs": 3}}, "bad.yaml")
    with pytest.raises(asweep.SweepError, match=r"param_space.n_epochs: not a SAC or rl-zoo3 hyper-parameter"):
        asweep.load_sweep(p)
    spec = asweep.load_sweep(_write(tmp_path, {**base, "param_space": {"tau": 0.01, "seed": 1}}, "ok.yaml"))
    assert spec.algo == "sac"
    data = asweep.trial_config(spec, {"tau": 0.01, "agents.seed": 1})
    assert data["agents"]["algo"] == "sac" and data["MDEP-v0"]["tau"] == 0.01
    reports = []
    final = asweep.run_trial(spec, {"tau": 0.01, "agents.seed": 1}, tmp_path / "trial",
                             lambda m, f: reports.append(m))
    meta = json.loads((tmp_path / "trial" / "meta.json").read_text())
    assert meta["algo"] == "sac" and meta["timesteps"] >= 300
    assert final["final"] and final["episodes"] == 1 and reports[-1] is final
