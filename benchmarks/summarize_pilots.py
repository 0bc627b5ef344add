"""Summarise pilot training runs (issue 23) into one small JSON: learning curves and the multiplier, per run.

    python benchmarks/summarize_pilots.py runs/pilots/lag_da_s0 runs/pilots/lag_raw_s0 ... --out docs/learning_pilots.json \
        [--figure docs/learning_pilots/curves.png]

Per run: the config's algo and input wrapper, steps, wall time, steps/s, the training return at half the
run's steps and at its end, the means over the last 50 updates of the overheated fraction and the multiplier,
and every 8th update of
``progress.csv`` (env steps, training episode return of the last 100 launches, ``lagrangian/lambda``,
``lagrangian/ep_cost_mean``, the action std, and where logged the PID integral and the fraction of training
launches overheated) plus the evaluation callback's means.

``--heldout BENCH/results.json --group NAME``: a learned group of the benchmark's held-out results against a
baseline or another learned group (``--against``, default the thermostat; from ``--against-heldout FILE`` when
given, on the same launches) in raw safe Delta v/c (the safe score times the oracle's
Delta v/c of the launch: 0 for an overheated launch), paired per launch (the mean over the group's seeds),
and the mean safe score on the launches with a below- and an above-median oracle Delta v (hot and cool
sails), printed as one JSON line; the runs are then optional.

``--figure``: the learning curves across training seeds, the runs grouped by name (``lag_pid_ov_s3`` ->
``lag_pid_ov``): the training return (SB3's mean over the last 100 training launches) against env steps and
against wall time (``time/time_elapsed``, the run's own clock: shared-machine time, not a speed
measurement), and the fraction of the rollout's training launches that overheated, each the interquartile
mean over the group's seeds with its 95 % stratified-bootstrap band (:func:`agents.stats.iqm_interval`); the
overheated fraction first as a trailing mean over 20 updates (:data:`SMOOTH_UPDATES`).
Every update of every run is used; the runs of a group are aligned on their common env steps (on wall
time: interpolated on a common grid up to the shortest run's end).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from agents.stats import iqm_interval
from mdep_env.safe_io import save_figure_atomic, write_text_atomic

KEYS = {
    "steps": "time/total_timesteps",
    "ep_return": "rollout/ep_rew_mean",
    "lambda": "lagrangian/lambda",
    "ep_cost": "lagrangian/ep_cost_mean",
    "std": "train/std",
    "pid_integral": "lagrangian/pid_integral",
    "overheated_fraction": "lagrangian/overheated_fraction",
    "imitation_coef": "warm_start/imitation_coef",
}
WALL_POINTS = 60  # the common wall-time grid of a group's curves
SMOOTH_UPDATES = {"lagrangian/overheated_fraction": 20}
"""Trailing means over this many updates before the IQM: a rollout ends ~10 launches, so one update's
overheated fraction moves in steps of ~0.1 (SB3's return is already a mean over 100 launches)."""


def _rows(run: Path) -> list[dict[str, str]]:
    with open(run / "progress.csv", newline="") as f:
        return [r for r in csv.DictReader(f) if r.get("lagrangian/lambda")]


def summary(run: Path, every: int = 8) -> dict:
    meta = json.loads((run / "meta.json").read_text())
    rows = _rows(run)
    logged = [r for r in rows if r.get("rollout/ep_rew_mean")]
    half = [r for r in logged if float(r["time/total_timesteps"]) <= (meta.get("timesteps") or 0) / 2]
    tail = logged[-50:]

    def mean_of(column: str) -> float | None:
        vals = [float(r[column]) for r in tail if r.get(column)]
        return round(float(np.mean(vals)), 4) if vals else None

    curve = [
        {k: (float(r[c]) if r.get(c) not in (None, "") else None) for k, c in KEYS.items()}
        for i, r in enumerate(rows)
        if i % every == 0 or i == len(rows) - 1
    ]
    return {
        "run": run.name,
        "algo": meta.get("algo"),
        "wrapper": meta.get("wrapper"),
        "warm_start": (meta.get("warm_start") or {}).get("student"),
        "status": meta.get("status"),
        "timesteps": meta.get("timesteps"),
        "wall_time_s": round(meta.get("wall_time_s") or 0.0, 1),
        "steps_per_s": round(meta.get("steps_per_s") or 0.0, 1),
        "eval_timesteps": meta.get("eval_timesteps"),
        "eval_return_mean": [round(x, 4) for x in meta.get("eval_return_mean") or []],
        "ep_return_at_half": round(float(half[-1]["rollout/ep_rew_mean"]), 4) if half else None,
        "ep_return_final": round(float(logged[-1]["rollout/ep_rew_mean"]), 4) if logged else None,
        "last_50_updates": {"overheated_fraction": mean_of("lagrangian/overheated_fraction"),
                            "lambda": mean_of("lagrangian/lambda")},
        "curve": curve,
    }


def _series(run: Path, column: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(env steps, wall s, values) of one progress.csv column over the updates that logged it."""
    pts = [
        (float(r["time/total_timesteps"]), float(r["time/time_elapsed"]), float(r[column]))
        for r in _rows(run)
        if r.get(column) not in (None, "") and r.get("time/time_elapsed") not in (None, "")
    ]
    arr = np.array(pts, dtype=float).reshape(-1, 3)
    w = SMOOTH_UPDATES.get(column, 1)
    values = np.array([arr[max(0, i - w + 1) : i + 1, 2].mean() for i in range(len(arr))])
    return arr[:, 0], arr[:, 1], values


def _band(values: np.ndarray) -> np.ndarray:
    """(IQM, low, high) over the runs (rows of ``values``) at every column."""
    return np.array([[iv.point, iv.low, iv.high] for iv in (iqm_interval(values[:, j]) for j in range(values.shape[1]))])


def group_curves(runs: list[Path], column: str) -> dict[str, np.ndarray]:
    """One column's IQM band across ``runs``: against the env steps all runs logged, and on a wall-time grid."""
    series = [_series(r, column) for r in runs]
    common = sorted(set.intersection(*(set(s[0].tolist()) for s in series)))
    by_step = np.array([[dict(zip(s[0].tolist(), s[2].tolist(), strict=True))[t] for t in common] for s in series])
    end = min(float(s[1][-1]) for s in series)
    grid = np.linspace(0.0, end, WALL_POINTS)
    by_wall = np.array([np.interp(grid, s[1], s[2], left=np.nan) for s in series])
    keep = ~np.isnan(by_wall).any(axis=0)
    return {
        "steps": np.array(common),
        "band_steps": _band(by_step.reshape(len(runs), len(common))),
        "wall_s": grid[keep],
        "band_wall": _band(by_wall[:, keep]),
    }


def _groups(runs: list[Path]) -> dict[str, list[Path]]:
    out: dict[str, list[Path]] = {}
    for r in runs:
        out.setdefault(r.name.rsplit("_s", 1)[0], []).append(r)
    return out


def figure(runs: list[Path], path: Path) -> Path:
    """The learning-curve figure of ``--figure`` (see the module docstring)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    panels = (("rollout/ep_rew_mean", "steps", "training return (last 100 launches)"),
              ("rollout/ep_rew_mean", "wall", "training return (last 100 launches)"),
              ("lagrangian/overheated_fraction", "steps", "training launches overheated (mean of 20 updates)"))
    for i, (name, group) in enumerate(_groups(runs).items()):
        for ax, (column, axis, label) in zip(axes, panels, strict=True):
            c = group_curves(group, column)
            x = c["steps"] if axis == "steps" else c["wall_s"] / 60.0
            b = c["band_steps"] if axis == "steps" else c["band_wall"]
            ax.plot(x, b[:, 0], color=f"C{i % 10}", label=f"{name} (IQM of {len(group)} seeds)")
            ax.fill_between(x, b[:, 1], b[:, 2], color=f"C{i % 10}", alpha=0.25)
            ax.set_xlabel("env steps" if axis == "steps" else "wall time (min, shared machine)")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("learning curves across training seeds, 95 % stratified-bootstrap bands", fontsize=10)
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=110)
    plt.close(fig)
    return path


def _per_launch(res: dict, name: str) -> np.ndarray | None:
    """A row's per-launch safe scores: a learned group's mean over its runs, else the row's own."""
    runs = [k for k in res if k.startswith(f"{name}/")]
    if runs:
        return np.mean([res[k]["safe_scores"] for k in runs], axis=0)
    return np.array(res[name]["safe_scores"]) if "safe_scores" in res.get(name, {}) else None


def heldout_split(results: Path, group: str, against: str = "thermostat", task: str = "MDEP-Delayed-v0",
                  against_results: Path | None = None) -> dict:
    """The ``--heldout`` figures of a group (see the module docstring) from a benchmark results.json.

    ``against`` is a row of ``against_results`` (default: the same file), a baseline or a learned group
    (its per-launch mean over its runs); the two files must hold the same launches and oracle.
    """
    from agents.stats import paired_difference

    res = json.loads(results.read_text())[task]
    other = json.loads(against_results.read_text())[task] if against_results else res
    oracle = np.array(res["_meta"]["oracle_delta_v"])
    if other["_meta"].get("seeds") != res["_meta"].get("seeds") or other["_meta"]["oracle_delta_v"] != list(oracle):
        raise ValueError(f"{against_results}: not the launches and oracle of {results}")
    seeds = sum(k.startswith(f"{group}/") for k in res)
    score, ref = _per_launch(res, group), _per_launch(other, against)
    if not seeds or ref is None:
        raise ValueError(f"{results}: no runs of {group!r} or no row {against!r} for {task}")
    diff, wins = paired_difference(score * oracle, ref * oracle)
    hot = oracle < np.median(oracle)
    return {
        "group": group, "against": against, "seeds": seeds, "launches": len(oracle),
        "safe_delta_v": float(np.mean(score * oracle)), f"{against}_safe_delta_v": float(np.mean(ref * oracle)),
        "paired_safe_delta_v": diff.as_dict(), "better_fraction": wins,
        "paired_safe_score": paired_difference(score, ref)[0].as_dict(),
        "safe_score_hot_half": float(score[hot].mean()), f"{against}_hot_half": float(ref[hot].mean()),
        "safe_score_cool_half": float(score[~hot].mean()), f"{against}_cool_half": float(ref[~hot].mean()),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/summarize_pilots.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="*")
    ap.add_argument("--out", default=None, help="the runs' summary (JSON); needed with runs")
    ap.add_argument("--figure", default=None, help="also draw the learning curves across seeds (PNG)")
    ap.add_argument("--heldout", default=None, help="a benchmark results.json (with --group)")
    ap.add_argument("--group", default=None, help="a learned group of --heldout")
    ap.add_argument("--against", default="thermostat", help="the row of --heldout (a baseline or a learned group)")
    ap.add_argument("--against-heldout", default=None, help="read --against from this results.json (same launches)")
    a = ap.parse_args(argv)
    if a.heldout:
        try:
            other = Path(a.against_heldout) if a.against_heldout else None
            print(json.dumps(heldout_split(Path(a.heldout), a.group or "", a.against, against_results=other)))
        except (OSError, KeyError, ValueError) as exc:
            print(f"summarize_pilots: error: {exc}", file=sys.stderr)
            return 2
    if not a.runs:
        return 0
    if not a.out:
        print("summarize_pilots: error: --out is needed with run folders", file=sys.stderr)
        return 2
    runs = [Path(r) for r in a.runs]
    missing = [str(r) for r in runs if not (r / "progress.csv").is_file() or not (r / "meta.json").is_file()]
    if missing:
        print(f"summarize_pilots: error: no progress.csv or meta.json in {', '.join(missing)}", file=sys.stderr)
        return 2
    write_text_atomic(Path(a.out), json.dumps([summary(r) for r in runs], indent=1))
    if a.figure:
        figure(runs, Path(a.figure))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
