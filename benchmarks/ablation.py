"""Issue 23's ablation at equal budget on MDEP-Delayed-v0: observation x safety x start, >= 3 training seeds a cell.

    python benchmarks/ablation.py train --runs /work/runs/ablate/runs --seeds 0 1 2 [--stop-at 13:35]
    python benchmarks/ablation.py evaluate --runs /work/runs/ablate/runs --out /work/runs/ablate/bench
    python benchmarks/ablation.py summarise --runs /work/runs/ablate/runs --bench /work/runs/ablate/bench \
        --out docs/learning_pilots/ablation

The cells are the configs ``configs/ablation/<obs>_<safety>_<start>.yaml`` (obs: raw, fs = 10 frames stacked,
da = delay-aware; safety: forfeit = the forfeit reward, lag = PID-Lagrangian, shield = the ground-view shield
with the forfeit reward; start: scratch, warm). Every cell is ``configs/ppo_lagrangian/delayed_pid_overheat10.yaml``
but for the keys its cell changes (tests/agents/test_ablation_configs.py).

``train``: a queue of (cell, seed), in two tiers (:data:`TIERS`: the base cell and the cells one factor away from
it, then the rest), seed-major within a tier (seed 0 of every cell, then seed 1, ...), at most ``--jobs``
trainings at a time (``agents.train`` in subprocesses, one thread each), each ``--steps`` env steps into
``RUNS/<cell>_s<seed>``. A run whose meta.json says ``finished`` is skipped (the queue is resumable); an
unfinished one is started again from scratch (``--force``), unless another process is training it (meta.json
says running and its log changed in the last 3 minutes: it counts against ``--jobs``). A cell is ready when its
config exists and, for a warm start, its student's ``model.zip``; the queue is re-read at each dispatch, so cells
that become ready while it runs join it in seed-major order. No run is started after ``--stop-at`` (UTC, HH:MM)
or once ``RUNS/STOP`` exists (the runs in progress finish): a queue cut by the clock leaves whole seeds of the
first tier's ready cells first.

``train --bench OUT`` also evaluates each cell in OUT once all its seeds have finished (one evaluation at a time, in
a training's slot). ``evaluate``: links to the finished runs in ``OUT/links`` and one call of the project's
benchmark on held-out launches 10000-10099 (``agents.benchmark``, which groups a cell's seeds by folder name,
``<cell>_s<seed>``); the baselines (thermostat, shield alone, robust MPC) are evaluated in the first call only and kept
after (``--update --keep``).

``summarise``: the table (per cell the benchmark's IQM over seeds with its 95 % interval, overheated launches,
paired differences against the thermostat, the shield alone and the robust MPC, CPU per decision) as ``OUT_results.md`` /
``.json``, and the learning curves per factor (``OUT_<factor>.png``: a panel per combination of the two other
factors, a line per level, IQM band across seeds over env steps; :func:`summarize_pilots.group_curves`) with
the JSON they are drawn from (``OUT_curves.json``).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import subprocess
import sys
import time
from itertools import product
from pathlib import Path

import numpy as np

from agents.benchmark import group_pairings
from mdep_env.safe_io import save_figure_atomic, write_text_atomic

sys.path.insert(0, str(Path(__file__).resolve().parent))
from summarize_pilots import group_curves  # noqa: E402  (a sibling script: the curves' one home)

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "configs" / "ablation"
TASK = "MDEP-Delayed-v0"
FACTORS = {
    "observation": ("raw", "fs", "da"),
    "safety": ("forfeit", "lag", "shield"),
    "start": ("scratch", "warm"),
}
LABELS = {"raw": "raw", "fs": "10-frame stack", "da": "delay-aware", "forfeit": "forfeit reward",
          "lag": "PPO-Lagrangian", "shield": "shield", "scratch": "scratch", "warm": "warm"}
ONE_THREAD = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
BASELINES = ("thermostat", "shield", "robust_mpc")
"""The reference rows: the tuned thermostat (the from-scratch bar's), the ground shield alone (issue 23: with a shield,
the shield alone is a baseline row) and the robust MPC (the best non-privileged controller)."""
CURVE_COLUMNS = {"rollout/ep_rew_mean": "training return (the cell's own reward; last 100 launches)",
                 "lagrangian/overheated_fraction": "training launches overheated (mean of 20 updates)"}


def cells() -> list[str]:
    """Every cell name, in the order of :data:`FACTORS`."""
    return ["_".join(c) for c in product(*FACTORS.values())]


BASE_CELL = "da_lag_scratch"
ONE_AT_A_TIME = (BASE_CELL, "raw_lag_scratch", "fs_lag_scratch", "da_forfeit_scratch", "da_shield_scratch", "da_lag_warm")
TIERS = (ONE_AT_A_TIME, tuple(c for c in cells() if c not in ONE_AT_A_TIME))
"""The queue's order: first the base cell (round 5's config) and the five cells that change one factor of it, then
the rest of the grid; seed-major within a tier. The measured throughput (~540 env steps/s a training, two at a time,
on a machine at load 7; docs/learning.md round 6) fits ~20 runs of 300k steps in the session, not 54: a seed-major
pass over all 18 cells would leave one seed a cell and no interval, the first tier gives every level of every factor
with 3 seeds against the base at equal budget."""


def student_of(config: Path) -> Path | None:
    """The warm start's student folder a cell config names (None for a scratch cell)."""
    for line in config.read_text().splitlines():
        if line.strip().startswith("student:"):
            return Path(line.split(":", 1)[1].split("#")[0].strip())
    return None


def ready(cell: str) -> bool:
    """Whether a cell can be trained now: its config exists, and a warm start's student has its model.zip."""
    config = CONFIGS / f"{cell}.yaml"
    if not config.exists():
        return False
    student = student_of(config)
    return student is None or (student / "model.zip").exists()


def status(run: Path) -> str | None:
    """meta.json's status of a run folder (None without one)."""
    try:
        return json.loads((run / "meta.json").read_text()).get("status")
    except (OSError, ValueError):
        return None


def alive(run: Path, logs: Path, within_s: float = 180.0) -> bool:
    """Whether another process is training ``run`` now: meta.json says running and its log moved lately."""
    if status(run) != "running":
        return False
    files = [logs / f"{run.name}.log", run / "progress.csv", run / "meta.json"]
    return max((f.stat().st_mtime for f in files if f.exists()), default=0.0) > time.time() - within_s


def next_job(runs: Path, seeds: list[int], busy: set[str]) -> tuple[str, int] | None:
    """The first (cell, seed) of :data:`TIERS`, seed-major within a tier, that is ready, not finished, not running."""
    for tier in TIERS:
        for seed in seeds:
            for cell in tier:
                name = f"{cell}_s{seed}"
                if name not in busy and ready(cell) and status(runs / name) != "finished":
                    return cell, seed
    return None


def start(cell: str, seed: int, runs: Path, steps: int) -> subprocess.Popen:
    """One training in the background, its output in ``RUNS/logs/<run>.log``."""
    name = f"{cell}_s{seed}"
    (runs / "logs").mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "agents.train", "--config", str(CONFIGS / f"{cell}.yaml"), "--seed", str(seed),
           "--out", str(runs / name), "--n-timesteps", str(steps), "--progress", "lines", "--verbose", "0", "--force"]
    log = open(runs / "logs" / f"{name}.log", "w")  # noqa: SIM115  (the child writes it; closed with the child)
    print(f"{time.strftime('%H:%M:%S', time.gmtime())} start {name}", flush=True)
    return subprocess.Popen(cmd, cwd=ROOT, env=_env(), stdout=log, stderr=subprocess.STDOUT)


def past(stop_at: str | None) -> bool:
    """Whether the UTC clock is past ``HH:MM`` (never without one)."""
    if not stop_at:
        return False
    now = dt.datetime.now(dt.timezone.utc)
    h, m = (int(x) for x in stop_at.split(":"))
    return (now.hour, now.minute) >= (h, m)


def train(runs: Path, seeds: list[int], steps: int, jobs: int, stop_at: str | None, bench: Path | None = None,
          poll_s: float = 10.0) -> int:
    """The queue (see the module docstring); returns when nothing is running and nothing more can start.

    With ``bench``, a cell whose ``seeds`` have all finished is evaluated there (:func:`benchmark_cmd`) as soon
    as no other evaluation runs; an evaluation takes one of the ``jobs`` slots.
    """
    running: dict[str, subprocess.Popen] = {}
    failed: set[str] = set()  # not retried by this runner (a failing config would loop)
    while True:
        # a run another runner left training counts against --jobs (and is not started again)
        foreign = {p.name for p in runs.glob("*_s*") if p.name not in running and alive(p, runs / "logs")}
        for name, proc in list(running.items()):
            if proc.poll() is not None:
                print(f"{time.strftime('%H:%M:%S', time.gmtime())} end {name} rc={proc.returncode} "
                      f"status={status(runs / name)}", flush=True)
                if not name.startswith("eval ") and status(runs / name) != "finished":
                    failed.add(name)
                del running[name]
        busy = set(running) | foreign
        cell = None if bench is None or any(n.startswith("eval ") for n in busy) else to_evaluate(runs, bench, seeds)
        if cell is not None and len(busy) < jobs:
            (bench / "logs").mkdir(parents=True, exist_ok=True)
            log = open(bench / "logs" / f"eval_{cell}.log", "w")  # noqa: SIM115  (closed with the child)
            print(f"{time.strftime('%H:%M:%S', time.gmtime())} start eval {cell}", flush=True)
            running[f"eval {cell}"] = subprocess.Popen(benchmark_cmd(runs, bench, [cell]), cwd=ROOT, env=_env(),
                                                       stdout=log, stderr=subprocess.STDOUT)
            continue
        stop = past(stop_at) or (runs / "STOP").exists()
        job = None if stop or len(busy) >= jobs else next_job(runs, seeds, busy | failed)
        if job is not None:
            running[f"{job[0]}_s{job[1]}"] = start(*job, runs, steps)
            continue
        if not running and not foreign:
            return 0
        time.sleep(poll_s)


def _env() -> dict[str, str]:
    return {**os.environ, **ONE_THREAD, "PYTHONPATH": str(ROOT)}


def finished_runs(runs: Path) -> list[Path]:
    """The run folders of the cells whose meta.json says finished."""
    names = set(cells())
    return sorted(p for p in runs.glob("*_s*") if p.name.rsplit("_s", 1)[0] in names and status(p) == "finished")


def evaluated(bench: Path) -> dict[str, int]:
    """The cells of ``bench/results.json`` and how many training seeds each was evaluated on."""
    res = bench / "results.json"
    rows = json.loads(res.read_text()).get(TASK, {}) if res.exists() else {}
    return {c: rows[c]["training_seeds"] for c in cells() if c in rows}


def to_evaluate(runs: Path, bench: Path, seeds: list[int]) -> str | None:
    """The first cell whose ``seeds`` have all finished and that ``bench`` holds on fewer seeds."""
    done = evaluated(bench)
    for cell in cells():
        if all(status(runs / f"{cell}_s{s}") == "finished" for s in seeds) and done.get(cell, 0) < len(seeds):
            return cell
    return None


def benchmark_cmd(runs: Path, out: Path, only: list[str] | None = None, episodes: int = 100) -> list[str]:
    """The benchmark's command on the finished runs (of the cells ``only``), links to them made in ``OUT/links``.

    The baselines not yet in ``OUT/results.json`` are evaluated (the first call: the thermostat and the robust MPC),
    then only the thermostat (cheap, the paired differences' reference), the others kept (``--update --keep``),
    as are the cells this call leaves out.
    """
    links = out / "links"
    links.mkdir(parents=True, exist_ok=True)
    for p in links.iterdir():
        p.unlink()
    for run in finished_runs(runs):
        if only is None or run.name.rsplit("_s", 1)[0] in only:
            (links / run.name).symlink_to(run.resolve())
    res = out / "results.json"
    have = json.loads(res.read_text()).get(TASK, {}) if res.exists() else {}
    policies = [b for b in BASELINES if b not in have] or ["thermostat"]
    cmd = [sys.executable, "-m", "agents.benchmark", "--tasks", TASK, "--episodes", str(episodes),
           "--seed-offset", "10000", "--out", str(out), "--runs", str(links), "--policies", *policies]
    return cmd + (["--update", "--keep"] if res.exists() else [])


def evaluate(runs: Path, out: Path, only: list[str] | None = None) -> int:
    """The benchmark on held-out launches 10000-10099 (:func:`benchmark_cmd`), in the foreground."""
    cmd = benchmark_cmd(runs, out, only)
    print(" ".join(cmd), flush=True)
    return subprocess.call(cmd, cwd=ROOT, env=_env())


def _iv(d: dict | None, digits: int = 3) -> str:
    return "" if not d else f"{d['point']:+.{digits}f} [{d['low']:+.{digits}f}, {d['high']:+.{digits}f}]"


def table_rows(results: dict) -> list[dict]:
    """One row per cell the benchmark evaluated: its factors, the benchmark's aggregates over its seeds, and the
    paired differences (per launch, the mean over the cell's seeds, :func:`agents.benchmark.group_pairings`) against
    each baseline of :data:`BASELINES` (the benchmark pairs only against its best two)."""
    rows = []
    for cell in cells():
        agg = results.get(cell)
        if not agg:
            continue
        per_run = [v for k, v in results.items() if k.startswith(f"{cell}/")]
        paired = group_pairings(results, cell, list(BASELINES))
        vs = paired.get("thermostat")
        rows.append({
            "cell": cell, **dict(zip(FACTORS, cell.split("_"), strict=True)),
            "seeds": agg["training_seeds"], "steps": agg["train_steps"], "train_wall_s": agg["train_wall_s"],
            "iqm": agg["safe_score_iqm"], "safe_score_mean": agg["safe_score_mean"],
            "delta_v_mean": agg["delta_v_mean"], "violations": agg["violations"], "episodes": agg["episodes"],
            "paired": paired,
            "cpu_s_per_decision": float(np.mean([r["cpu_s_per_decision"] for r in per_run])),
            "per_seed_safe_score": [r["safe_score_mean"] for r in per_run],
            "per_seed_violations": [r["violations"] for r in per_run],
            "loses_to_thermostat": bool(vs and vs["high"] < 0.0),
            "beats_thermostat": bool(vs and vs["low"] > 0.0),
        })
    return rows


def markdown(rows: list[dict], results: dict) -> str:
    """The ablation table (markdown), the baselines' rows first."""
    out = ["| cell | observation | safety | start | seeds | IQM safe score [95 %] | overheated | Delta v/c | "
           "paired vs thermostat | paired vs shield alone | paired vs robust MPC | vs thermostat | CPU s / decision |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for b in BASELINES:
        r = results.get(b)
        if r:
            iv = r.get("safe_score_interval") or {}
            out.append(f"| {b} | | | | | {r['safe_score_mean']:.3f} [{iv.get('low', float('nan')):.3f}, "
                       f"{iv.get('high', float('nan')):.3f}] (mean) | {r['violations']}/{r['episodes']} | "
                       f"{r['delta_v_mean']:.4f} | | | | | {r['cpu_s_per_decision']:.5f} |")
    for r in rows:
        verdict = "**loses**" if r["loses_to_thermostat"] else ("beats" if r["beats_thermostat"] else "level")
        iqm = f"{r['iqm']['point']:.3f} [{r['iqm']['low']:.3f}, {r['iqm']['high']:.3f}]"
        if r["seeds"] < 3:  # no interval across seeds: the paired one is over the launches of too few seeds
            iqm, verdict = f"{r['safe_score_mean']:.3f} ({r['seeds']} seed, no interval)", f"{verdict} (1 seed)"
        p = r["paired"]
        out.append(f"| `{r['cell']}` | {LABELS[r['observation']]} | {LABELS[r['safety']]} | {LABELS[r['start']]} | "
                   f"{r['seeds']} | {iqm} | "
                   f"{r['violations']}/{r['episodes']} | {r['delta_v_mean']:.4f} | {_iv(p.get('thermostat'))} | "
                   f"{_iv(p.get('shield'))} | {_iv(p.get('robust_mpc'))} | {verdict} | {r['cpu_s_per_decision']:.5f} |")
    return "\n".join(out) + "\n"


def curves(runs: Path) -> dict[str, dict]:
    """Per cell with finished runs: its seeds and, per column of :data:`CURVE_COLUMNS`, the IQM band over env steps."""
    by_cell: dict[str, list[Path]] = {}
    for run in finished_runs(runs):
        by_cell.setdefault(run.name.rsplit("_s", 1)[0], []).append(run)
    out = {}
    for cell, group in by_cell.items():
        out[cell] = {"seeds": [r.name for r in group]}
        for column in CURVE_COLUMNS:
            c = group_curves(group, column)
            out[cell][column] = {"steps": c["steps"].tolist(), "iqm_low_high": c["band_steps"].round(5).tolist()}
    return out


def factor_figure(data: dict[str, dict], factor: str, path: Path) -> Path | None:
    """One factor's curves: a column per combination of the other two factors, a line per level, a row per column."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    others = [f for f in FACTORS if f != factor]
    combos = [c for c in product(*(FACTORS[f] for f in others))
              if any(_cell(factor, lvl, others, c) in data for lvl in FACTORS[factor])]
    if not combos:
        return None
    fig, axes = plt.subplots(len(CURVE_COLUMNS), len(combos), figsize=(max(3.6 * len(combos), 7.0), 6.5), squeeze=False)
    for j, combo in enumerate(combos):
        for i, (column, label) in enumerate(CURVE_COLUMNS.items()):
            ax = axes[i, j]
            for k, lvl in enumerate(FACTORS[factor]):
                d = data.get(_cell(factor, lvl, others, combo))
                if not d:
                    continue
                x, b = np.array(d[column]["steps"]), np.array(d[column]["iqm_low_high"])
                ax.plot(x, b[:, 0], color=f"C{k}", label=f"{LABELS[lvl]} ({len(d['seeds'])} seeds)")
                ax.fill_between(x, b[:, 1], b[:, 2], color=f"C{k}", alpha=0.25)
            ax.set_title(" / ".join(LABELS[v] for v in combo), fontsize=9)
            ax.set_xlabel("env steps")
            ax.set_ylabel(label if j == 0 else "", fontsize=8)
            ax.grid(alpha=0.3)
            if i == 0:
                ax.legend(fontsize=7)
    fig.suptitle(f"ablation by {factor}: IQM across training seeds, 95 % stratified-bootstrap bands", fontsize=10)
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=100)
    plt.close(fig)
    return path


def _cell(factor: str, level: str, others: list[str], combo: tuple[str, ...]) -> str:
    values = dict(zip(others, combo, strict=True)) | {factor: level}
    return "_".join(values[f] for f in FACTORS)


def summarise(runs: Path, bench: Path, out: Path) -> int:
    """The table and the figures (see the module docstring)."""
    results = json.loads((bench / "results.json").read_text())[TASK]
    rows = table_rows(results)
    keys = ("safe_score_mean", "safe_score_interval", "violations", "episodes", "delta_v_mean", "cpu_s_per_decision")
    baselines = {b: {k: results[b][k] for k in keys} for b in BASELINES if b in results}
    write_text_atomic(Path(f"{out}_results.json"), json.dumps({"baselines": baselines, "cells": rows}, indent=1))
    write_text_atomic(Path(f"{out}_results.md"), markdown(rows, results))
    data = curves(runs)
    write_text_atomic(Path(f"{out}_curves.json"), json.dumps(data))
    for factor in FACTORS:
        factor_figure(data, factor, Path(f"{out}_{factor}.png"))
    print(markdown(rows, results))
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/ablation.py", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("train")
    t.add_argument("--runs", required=True)
    t.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    t.add_argument("--steps", type=int, default=300_000)
    t.add_argument("--jobs", type=int, default=2)
    t.add_argument("--stop-at", default=None, help="UTC HH:MM after which no run is started")
    t.add_argument("--bench", default=None, help="evaluate each cell here once all its seeds have finished")
    e = sub.add_parser("evaluate")
    e.add_argument("--runs", required=True)
    e.add_argument("--out", required=True)
    e.add_argument("--cells", nargs="+", default=None, help="only these cells (the others kept)")
    s = sub.add_parser("summarise")
    s.add_argument("--runs", required=True)
    s.add_argument("--bench", required=True)
    s.add_argument("--out", required=True, help="path prefix of the table, curves and figures")
    a = ap.parse_args(argv)
    if a.cmd == "train":
        if not 1 <= a.jobs <= 2 or a.steps < 1 or any(not 0 <= s < 1000 for s in a.seeds):
            ap.error("--jobs in [1, 2], --steps >= 1, --seeds in [0, 999] (training seeds)")
        try:
            past(a.stop_at)
        except ValueError:
            ap.error(f"--stop-at {a.stop_at!r}: allowed UTC HH:MM")
        return train(Path(a.runs), a.seeds, a.steps, a.jobs, a.stop_at, Path(a.bench) if a.bench else None)
    if a.cmd == "evaluate":
        return evaluate(Path(a.runs), Path(a.out), a.cells)
    return summarise(Path(a.runs), Path(a.bench), Path(a.out))


if __name__ == "__main__":
    raise SystemExit(main())
