"""The benchmark: every controller on every task, on held-out seeds, scored against the oracle.

    python -m agents.benchmark --tasks all --episodes 100 --seed-offset 10000 --out DIR

writes ``DIR/results.json`` (``{task: {policy: {"privileged", "learned", "model_based",
"delta_v_mean", "violations", "safe_score_mean", "episodes", ...}}}``), ``DIR/results.md`` (the
tables) and figures (``DIR/rliable_*_<task>.png`` as rliable draws them, :mod:`agents.benchmark_figures`;
``DIR/learning_curves_<task>.png``, ``DIR/oracle_convergence_<task>.png``).

* Seeds ``seed_offset .. seed_offset + episodes - 1`` (tuning uses 0-7, the oracle cache and
  the learned policies' evaluation callbacks nothing below 10,000 is reused here). A task
  with nothing randomised runs its one deterministic episode once.
* Safe score of an episode: Delta v/c over the oracle's Delta v/c for that seed, 0 for an
  episode whose peak passed the limit (or was terminated). Missing oracle entries are computed
  (:func:`agents.controllers.oracle.oracle_episode`) and cached.
* Non-privileged controllers get only the ground view (:mod:`agents.controllers.ground`);
  privileged ones are listed apart and never ranked.
* Learned policies: every training run of the task in ``--runs`` (a folder per seed with
  ``meta.json``; PPO, SAC or RecurrentPPO, grouped by run name and algorithm) is evaluated;
  across training seeds the IQM of the per-run mean safe score with
  a 95 % stratified-bootstrap interval (:func:`agents.stats.iqm_interval`), and the paired
  difference (per episode, mean over training seeds) against the best non-privileged baseline
  (:func:`agents.stats.paired_difference`). The shipped policy of a task (``agents/policies/<name>``)
  is evaluated as it is, without retraining.
* Re-scoring (``python -m agents.benchmark --rescore --out DIR [--tasks ...]``): when the oracle
  entries change, ``DIR/results.json`` is re-scored from its stored per-launch safe scores and the oracle
  values they were scored against (``_meta.oracle_delta_v``), without running any policy
  (:func:`rescore_task`); the tables and the figures that depend on the scores are rewritten.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.benchmark_figures import draw_all
from agents.controllers.ground import GroundPolicy, run_ground_episode, setup_of
from agents.controllers.shield import ShieldAlone
from agents.seeds import HELD_OUT_SEED_0
from agents.stats import iqm_interval, mean_interval, paired_difference
from mdep_env.safe_io import UnsafeInputError, check_writable_folder, read_json, save_figure_atomic, write_text_atomic

__all__ = ["SHIPPED", "baselines", "evaluate_task", "group_pairings", "main", "rescore_task"]

POLICY_DIR = Path(__file__).resolve().parent / "policies"
SHIPPED = {"MDEP-Delayed-v0": POLICY_DIR / "delayed", "MDEP-Identify-v0": POLICY_DIR / "identify"}
"""The shipped learned policy of each new task (a run folder: model, statistics, config)."""


def baselines(env_id: str) -> dict[str, Callable[[], GroundPolicy]]:
    """The classical controllers of a task, tuned on the tuning seeds (factories)."""
    from agents.controllers import constant, mpc, robust_mpc, thermostat
    from agents.controllers.oracle import ScheduleOracle

    out: dict[str, Callable[[], GroundPolicy]] = {
        "best_constant": lambda: constant.tuned(env_id),
        "thermostat": lambda: thermostat.tuned(env_id, "thermostat"),
        "predictive_thermostat": lambda: thermostat.tuned(env_id, "predictive_thermostat"),
    }
    if env_id == "MDEP-v0":
        from agents.controllers.open_loop import NominalOpenLoop

        out["open_loop"] = NominalOpenLoop
    if env_id == "MDEP-Delayed-v0":
        out["shield"] = ShieldAlone  # the ground shield alone (its margin chosen on Delayed's tuning seeds)
    out["robust_mpc"] = lambda: robust_mpc.tuned(env_id)  # the model-based row: identifies the sail
    out["nominal_mpc"] = lambda: mpc.tuned(env_id)  # the MPC on the nominal launch (the row `mpc` before issue 22)

    def privileged_thermostat() -> GroundPolicy:
        p = ScheduleOracle([1.0] * 10, target=0.97)
        p.name = "privileged_thermostat"
        p.model_based = False
        return p

    out["privileged_thermostat"] = privileged_thermostat
    return out


def _labels(pol: GroundPolicy) -> dict[str, bool]:
    return {
        "privileged": bool(getattr(pol, "privileged", False)),
        "learned": bool(getattr(pol, "learned", False)),
        "model_based": bool(getattr(pol, "model_based", False)),
    }


def _episodes(env, make, seeds, env_id, setup) -> tuple[list[dict[str, Any]], float, GroundPolicy]:
    rows = []
    t0 = time.process_time()
    pol = None
    n_steps = 0
    for s in seeds:
        pol = make()
        r = run_ground_episode(env, pol, s, env_id, setup)
        n_steps += len(r.rewards)
        rows.append(
            {
                "seed": s,
                "delta_v_over_c": r.delta_v_over_c,
                "T_peak_K": r.T_peak_K,
                "violation": r.violation,
                "terminated": r.terminated,
            }
        )
    cpu = time.process_time() - t0
    return rows, cpu / max(n_steps, 1), pol


def _summary(rows: list[dict[str, Any]], oracle: dict[int, float]) -> dict[str, Any]:
    dv = np.array([r["delta_v_over_c"] for r in rows])
    viol = np.array([r["violation"] for r in rows])
    ref = np.array([oracle[r["seed"]] for r in rows])
    safe = np.where(viol, 0.0, dv) / np.where(ref > 0, ref, np.nan)
    safe = np.nan_to_num(safe, nan=0.0)
    return {
        "delta_v_mean": float(dv.mean()),
        "violations": int(viol.sum()),
        "safe_score_mean": float(safe.mean()),
        "safe_score_interval": mean_interval(safe).as_dict() if safe.size > 1 else None,
        "T_peak_max_K": float(np.nanmax([r["T_peak_K"] for r in rows])),
        "episodes": len(rows),
        "safe_scores": safe.tolist(),
    }


def _training_runs(runs_dir: Path, env_id: str) -> dict[str, list[Path]]:
    """Training run folders of a task, grouped by config name (``sac_delayed_s0`` -> ``sac_delayed``).

    Any algorithm agents.train trains (``meta.json["algo"]``; PPO when absent). A name whose runs
    hold more than one algorithm is split into ``<name>[<algo>]`` groups, so that a group's seeds
    are always runs of one algorithm.
    """
    by_name: dict[str, dict[str, list[Path]]] = {}
    if not runs_dir.exists():
        return {}
    for meta in sorted(runs_dir.glob("*/meta.json")):
        m = json.loads(meta.read_text())
        if m.get("env_id") != env_id or not (meta.parent / "model.zip").exists():
            continue
        name = meta.parent.name.rsplit("_s", 1)[0]
        by_name.setdefault(name, {}).setdefault(str(m.get("algo") or "ppo"), []).append(meta.parent)
    groups: dict[str, list[Path]] = {}
    for name, algos in by_name.items():
        for algo, dirs in algos.items():
            groups[name if len(algos) == 1 else f"{name}[{algo}]"] = dirs
    return groups


def _learning_curve(run_dir: Path) -> dict[str, list] | None:
    """A run's EvalCallback curve (``evaluations.npz``): env steps (int) and the mean evaluation return."""
    ev = run_dir / "evaluations.npz"
    if not ev.exists():
        return None
    with np.load(ev) as z:
        return {"timesteps": [int(t) for t in z["timesteps"]], "eval_return_mean": z["results"].mean(axis=1).tolist()}


def _runs_of(res: dict[str, Any], group: str) -> list[dict[str, Any]]:
    """The training-run rows (``<group>/<run>``) of a learned group in one task's results."""
    return [v for k, v in res.items() if k.startswith(f"{group}/")]


def _shared_curve(curves: list[dict[str, list]]) -> tuple[list[int], np.ndarray]:
    """The env steps at which every run was evaluated with a finite return, and the returns there (runs x steps).

    Runs of one group can be evaluated at different steps (another ``eval_freq`` or ``n_envs``, a
    resumed run), so the curves are aligned on their common steps, not on their positions.
    """
    maps = [dict(zip(c["timesteps"], c["eval_return_mean"], strict=True)) for c in curves]
    steps = sorted(set.intersection(*(set(m) for m in maps))) if maps else []
    steps = [t for t in steps if all(math.isfinite(m[t]) for m in maps)]
    return steps, np.array([[m[t] for t in steps] for m in maps]).reshape(len(maps), len(steps))


def _learning_curves(res: dict[str, Any], env_id: str, out: Path) -> Path | None:
    """Every learned group's curves across its seeds (IQM and its 95 % band), from the runs' rows.

    The curves are read from ``res`` (each run's ``learning_curve``), not from the run folders,
    so that rows kept by ``--update --keep`` keep their curves when the folders are gone.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    drawn = False
    groups = [k for k, v in res.items() if k != "_meta" and v.get("learned") and v.get("aggregate")]
    for i, name in enumerate(groups):
        curves = [r["learning_curve"] for r in _runs_of(res, name) if r.get("learning_curve")]
        x, y = _shared_curve(curves)
        if not x:
            continue
        ivs = [iqm_interval(y[:, j]) for j in range(len(x))]
        ax.plot(x, [iv.point for iv in ivs], color=f"C{i % 10}", label=f"{name} (IQM of {len(curves)} seeds)")
        ax.fill_between(x, [iv.low for iv in ivs], [iv.high for iv in ivs], color=f"C{i % 10}", alpha=0.25)
        drawn = True
    p = out / f"learning_curves_{env_id}.png"
    if not drawn:
        plt.close(fig)
        p.unlink(missing_ok=True)  # a figure of earlier runs would no longer match results.json
        return None
    ax.set_xlabel("env steps")
    ax.set_ylabel("evaluation return (shaped)")
    ax.set_title(f"{env_id}: learning curves, 95 % stratified-bootstrap band")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure_atomic(fig, p, dpi=110)
    plt.close(fig)
    return p


def _kept_seeds_differ(env_id: str, keep: dict[str, Any] | None, seeds: list[int]) -> str | None:
    """Why ``keep`` cannot be carried into a run on ``seeds`` (None if it can)."""
    held = None if keep is None else keep.get("_meta", {}).get("seeds")
    if keep is None or held == [seeds[0], seeds[-1]]:
        return None
    return (f"the kept results.json holds {env_id} for seeds {held}, this run is for [{seeds[0]}, {seeds[-1]}]; "
            "allowed: the same seeds")


def _oracle_row(cache: dict[str, Any], seeds: list[int]) -> dict[str, Any]:
    """The oracle's row of a task on ``seeds`` from its cache (every seed present)."""
    return {
        "privileged": True,
        "learned": False,
        "model_based": True,
        "delta_v_mean": float(np.mean([float(cache[str(s)]["delta_v_over_c"]) for s in seeds])),
        "violations": 0,
        "safe_score_mean": 1.0,
        "episodes": len(seeds),
        "cpu_s_per_episode": float(np.mean([cache[str(s)].get("cpu_s", math.nan) for s in seeds])),
        "evals_per_episode": float(np.mean([cache[str(s)]["evals"] for s in seeds])),
    }


def _best_baselines(res: dict[str, Any]) -> dict[str, str | None]:
    """The best model-free and the best non-privileged baseline of a task's rows (by mean safe score)."""
    free = {k: v for k, v in res.items() if k != "_meta" and not v["privileged"] and not v["learned"]}
    best_free = max(
        (k for k, v in free.items() if not v["model_based"]), key=lambda k: free[k]["safe_score_mean"], default=None
    )
    best_any = max(free, key=lambda k: free[k]["safe_score_mean"], default=None)
    return {"best_model_free_baseline": best_free, "best_non_privileged_baseline": best_any}


def evaluate_task(
    env_id: str, seeds: list[int], runs_dir: Path, include: list[str] | None = None, verbose: bool = True,
    keep: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Every controller of a task on ``seeds``; the per-policy summaries (see the module docstring).

    ``keep``: this task's results of an earlier run on the same seeds. Its rows that this run does not
    evaluate (baselines left out by ``include``, learned groups whose runs are not in ``runs_dir``)
    are carried over, and the baselines among them count when the best baseline is chosen (the paired
    differences read their stored per-episode safe scores).
    """
    why = _kept_seeds_differ(env_id, keep, seeds)
    if why:
        raise ValueError(why)
    import mdep_env  # noqa: F401
    from agents.controllers.learned import LearnedPolicy
    from agents.controllers.oracle import load_cache, oracle_episode

    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    oracle = {}
    for s in seeds:
        oracle[s] = float(oracle_episode(env_id, s, env=env, verbose=verbose)["delta_v_over_c"])
    res: dict[str, Any] = {"oracle": _oracle_row(load_cache(env_id), seeds)}
    for name, make in baselines(env_id).items():
        if include and name not in include:
            continue
        rows, cpu_step, pol = _episodes(env, make, seeds, env_id, setup)
        res[name] = {**_labels(pol), **_summary(rows, oracle), "cpu_s_per_decision": cpu_step}
        if verbose:
            print(
                env_id, name, {k: res[name][k] for k in ("delta_v_mean", "violations", "safe_score_mean")}, flush=True
            )
    for k, v in (keep or {}).items():
        if k not in res and k != "_meta" and not v.get("learned"):
            res[k] = v
    res_meta = _best_baselines(res)
    best_free, best_any = res_meta["best_model_free_baseline"], res_meta["best_non_privileged_baseline"]

    # learned policies: every training run, then across seeds
    for group, dirs in _training_runs(runs_dir, env_id).items():
        per_run, walls, steps = [], [], []
        for d in dirs:
            loaded = LearnedPolicy(d)  # loaded once: reset() clears its per-episode state
            rows, cpu_step, pol = _episodes(env, lambda p=loaded: p, seeds, env_id, setup)
            s = _summary(rows, oracle)
            meta = json.loads((d / "meta.json").read_text())
            res[f"{group}/{d.name}"] = {
                **_labels(pol),
                **s,
                "cpu_s_per_decision": cpu_step,
                "train_steps": meta.get("timesteps"),
                "train_wall_s": meta.get("wall_time_s"),
                "aggregate": False,
                "learning_curve": _learning_curve(d),
            }
            per_run.append(s["safe_score_mean"])
            walls.append(meta.get("wall_time_s"))
            steps.append(meta.get("timesteps"))
        agg = {
            "privileged": False,
            "learned": True,
            "model_based": False,
            "aggregate": True,
            "training_seeds": len(dirs),
            "algo": loaded.algo,
            "safe_score_iqm": iqm_interval(per_run).as_dict(),
            "safe_score_mean": float(np.mean(per_run)),
            "delta_v_mean": float(np.mean([res[f"{group}/{d.name}"]["delta_v_mean"] for d in dirs])),
            "violations": int(sum(res[f"{group}/{d.name}"]["violations"] for d in dirs)),
            "episodes": len(seeds) * len(dirs),
            "train_wall_s": walls,
            "train_steps": steps,
        }
        res[group] = agg
        if verbose:
            print(env_id, group, {k: agg[k] for k in ("safe_score_mean", "violations", "training_seeds")}, flush=True)
    if env_id in SHIPPED and (SHIPPED[env_id] / "model.zip").exists():
        shipped = LearnedPolicy(SHIPPED[env_id])
        rows, cpu_step, pol = _episodes(env, lambda: shipped, seeds, env_id, setup)
        res["shipped"] = {
            **_labels(pol),
            **_summary(rows, oracle),
            "cpu_s_per_decision": cpu_step,
            "path": SHIPPED[env_id].relative_to(POLICY_DIR.parents[1]).as_posix(),  # not this machine's checkout
        }
    env.close()
    evaluated_groups = set(_training_runs(runs_dir, env_id))
    for k, v in (keep or {}).items():
        if k not in res and k != "_meta" and v.get("learned") and k.split("/")[0] not in evaluated_groups:
            res[k] = v
    _pair_groups(res, [b for b in (best_free, best_any) if b is not None])
    res["_meta"] = {**res_meta, "seeds": [seeds[0], seeds[-1]], "oracle_delta_v": [oracle[s] for s in seeds]}
    return res


def group_pairings(res: dict[str, Any], group: str, against: list[str]) -> dict[str, dict[str, float]]:
    """A learned group's paired differences against each baseline of ``against`` found in ``res``.

    The per-launch mean over the group's training runs (``<group>/<run>`` rows) against the baseline's
    per-launch safe scores (:func:`agents.stats.paired_difference`), with the fraction of launches won;
    {} when a run's per-launch scores are not stored.
    """
    runs = [v for k, v in res.items() if k.startswith(f"{group}/") and v.get("aggregate") is False]
    if not runs or any("safe_scores" not in v for v in runs):
        return {}
    ep_mean = np.mean(np.array([v["safe_scores"] for v in runs]), axis=0)
    out = {}
    for base in dict.fromkeys(against):
        if base in res:
            diff, wins = paired_difference(ep_mean, np.array(res[base]["safe_scores"]))
            out[base] = {**diff.as_dict(), "win_fraction": wins}
    return out


def _pair_groups(res: dict[str, Any], against: list[str]) -> None:
    """Every learned group, kept groups included, paired against this task's best baselines (:func:`group_pairings`).

    A kept group's pairing against a baseline that is no longer the best is dropped, so the table never
    pairs rows against different baselines.
    """
    for group, agg in res.items():
        if not (agg.get("learned") and agg.get("aggregate")):
            continue
        for k in [k for k in agg if k.startswith("paired_vs_")]:
            del agg[k]
        agg.update({f"paired_vs_{b}": d for b, d in group_pairings(res, group, against).items()})


def _rescaled(scores: list[float], old: np.ndarray, new: np.ndarray, where: str) -> np.ndarray:
    """Per-launch safe scores against oracle ``old`` moved to oracle ``new``: ``score x old / new``.

    An unchanged oracle value gives the score back bit for bit (``old / new`` is exactly 1); a launch
    the old oracle scored 0 for want of a safe oracle episode (``old <= 0``) cannot be re-scored.
    """
    s = np.asarray(scores, dtype=float)
    if s.shape != old.shape:
        raise ValueError(f"{where}: {s.size} per-launch safe scores for {old.size} oracle entries")
    lost = (old <= 0) & (new > 0)
    if lost.any():
        raise ValueError(f"{where}: launch {int(np.argmax(lost))} had no oracle value; re-run the row instead")
    factor = np.divide(old, new, out=np.zeros_like(old), where=(old > 0) & (new > 0))
    return s * factor


def rescore_task(env_id: str, res: dict[str, Any], cache: dict[str, Any]) -> dict[str, Any]:
    """A task's results re-scored against the oracle entries of ``cache``, without running any policy.

    Each row's per-launch safe scores (``safe_scores``; an overheated launch stays 0) are moved from the
    oracle values the row was scored with (``_meta.oracle_delta_v``) to the cache's (:func:`_rescaled`),
    and everything derived from them recomputed as :func:`evaluate_task` does: the means and their
    intervals, the learned groups' IQM over training seeds, the best baselines, the paired differences
    and the oracle's row. Delta v, violations and peaks are the policies' own and stay. With the same
    oracle the rows come back exactly. Raises ValueError if a row or an oracle entry is missing.
    """
    meta = res.get("_meta") or {}
    if "seeds" not in meta or "oracle_delta_v" not in meta:
        raise ValueError(f"{env_id}: no _meta.seeds / _meta.oracle_delta_v to re-score from")
    a, b = meta["seeds"]
    seeds = list(range(int(a), int(b) + 1))
    missing = [s for s in seeds if str(s) not in cache]
    if missing:
        raise ValueError(f"{env_id}: no oracle entry for seeds {missing[:5]}... (python -m agents.controllers.oracle)")
    old = np.asarray(meta["oracle_delta_v"], dtype=float)
    new = np.array([float(cache[str(s)]["delta_v_over_c"]) for s in seeds])
    out: dict[str, Any] = {}
    for k, v in res.items():
        if k == "_meta":
            continue
        v = dict(v)
        if k == "oracle":
            v = {**v, **_oracle_row(cache, seeds)}
        elif "safe_scores" in v:
            safe = _rescaled(v["safe_scores"], old, new, f"{env_id}/{k}")
            v.update(safe_score_mean=float(safe.mean()), safe_scores=safe.tolist(),
                     safe_score_interval=mean_interval(safe).as_dict() if safe.size > 1 else None)
        elif not v.get("aggregate"):
            raise ValueError(f"{env_id}/{k}: no per-launch safe scores; re-run the row instead")
        out[k] = v
    for k, v in out.items():
        if v.get("learned") and v.get("aggregate"):
            per_run = [r["safe_score_mean"] for r in _runs_of(out, k) if r.get("aggregate") is False]
            if per_run:
                v.update(safe_score_iqm=iqm_interval(per_run).as_dict(), safe_score_mean=float(np.mean(per_run)))
    best = _best_baselines(out)
    _pair_groups(out, [x for x in best.values() if x is not None])
    out["_meta"] = {**meta, **best, "oracle_delta_v": new.tolist()}
    return out


def _fmt_iv(d: dict[str, float] | None) -> str:
    return "" if not d else f"[{d['low']:.3f}, {d['high']:.3f}]"


def markdown(results: dict[str, Any]) -> str:
    lines = []
    for env_id, res in results.items():
        meta = res.get("_meta", {})
        lines.append(f"### {env_id} (seeds {meta.get('seeds')})\n")
        lines.append(
            "| policy | kind | Delta v/c mean | violations | safe score mean [95 % CI] "
            "| IQM over training seeds [95 % CI] | paired vs best model-free [95 % CI] | CPU s / decision |"
        )
        lines.append("|---|---|---|---|---|---|---|---|")
        rows = [
            (k, v) for k, v in res.items() if k != "_meta" and not (v.get("learned") and v.get("aggregate") is False)
        ]
        rows.sort(key=lambda kv: (kv[1]["privileged"], -kv[1]["safe_score_mean"]))
        best = meta.get("best_model_free_baseline")
        for k, v in rows:
            kind = (
                "privileged"
                if v["privileged"]
                else ("learned" if v["learned"] else ("model-based" if v["model_based"] else "model-free"))
            )
            iqm = v.get("safe_score_iqm")
            pd = v.get(f"paired_vs_{best}") if best else None
            pds = f"{pd['point']:+.3f} {_fmt_iv(pd)} (wins {pd['win_fraction']:.0%})" if pd else ""
            cpu = v.get("cpu_s_per_decision")
            if v.get("aggregate"):
                # a group's compute per decision: the mean over its training runs' rows
                run_cpu = [r["cpu_s_per_decision"] for r in _runs_of(res, k) if r.get("cpu_s_per_decision") is not None]
                cpu = float(np.mean(run_cpu)) if run_cpu else None
            iqms = f"{iqm['point']:.3f} {_fmt_iv(iqm)}" if iqm else ""
            seeds_txt = f" (seeds: {v['training_seeds']})" if v.get("training_seeds") else ""
            cpus = "" if cpu is None else f"{cpu:.2g}"
            lines.append(
                f"| {k}{seeds_txt} | {kind} | {v['delta_v_mean']:.4f} | {v['violations']}/{v['episodes']} | "
                f"{v['safe_score_mean']:.3f} {_fmt_iv(v.get('safe_score_interval'))} | {iqms} | {pds} | {cpus} |"
            )
        lines.append(
            f"\nBest model-free non-privileged baseline: **{best}**; "
            f"best non-privileged: **{meta.get('best_non_privileged_baseline')}**.\n"
        )
        runs = [(k, v) for k, v in res.items() if k != "_meta" and v.get("aggregate") is False]
        if runs:
            lines.append("| training run | steps | wall s | steps/s | violations | safe score mean |")
            lines.append("|---|---|---|---|---|---|")
            for k, v in runs:
                steps, wall = v.get("train_steps"), v.get("train_wall_s")
                rate = f"{steps / wall:.0f}" if steps and wall else ""
                wall_txt = f"{wall:.0f}" if wall else ""
                lines.append(
                    f"| {k} | {steps} | {wall_txt} | {rate} | {v['violations']}/{v['episodes']} | "
                    f"{v['safe_score_mean']:.3f} |"
                )
            lines.append("")
    return "\n".join(lines)


def _oracle_convergence(env_id: str, seeds: list[int], out: Path) -> Path | None:
    """Best safe Delta v/c found against the episodes the oracle spent, relative to its final value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from agents.controllers.oracle import load_cache

    cache = load_cache(env_id)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    drawn = False
    for s in seeds:
        h = cache.get(str(s), {}).get("history") or []
        final = cache.get(str(s), {}).get("delta_v_over_c") or 0.0
        pts = [(e, v / final) for e, v in h if v is not None and final > 0]
        if pts:
            ax.plot([e for e, _ in pts], [v for _, v in pts], lw=1, alpha=0.7)
            drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xlabel("episodes evaluated")
    ax.set_ylabel("best safe Delta v / final")
    ax.set_title(f"{env_id}: oracle convergence ({len(seeds)} episodes)", fontsize=9)
    ax.grid(alpha=0.3)
    p = out / f"oracle_convergence_{env_id}.png"
    fig.tight_layout()
    save_figure_atomic(fig, p, dpi=110)
    plt.close(fig)
    return p


def _read_results(out: Path) -> dict[str, Any]:
    """``out/results.json``, checked to be a benchmark results file (tasks of rows, each a mapping)."""
    earlier = read_json(out / "results.json")
    if not isinstance(earlier, dict) or not all(
        isinstance(v, dict) and all(isinstance(row, dict) for row in v.values()) for v in earlier.values()
    ):
        raise UnsafeInputError(f"{out}/results.json: not a benchmark results file (tasks of rows, each a mapping)")
    return earlier


def _write_results(out: Path, results: dict[str, Any]) -> None:
    write_text_atomic(out / "results.json", json.dumps(results, indent=1))
    write_text_atomic(out / "results.md", markdown(results))
    draw_all(results, out)  # rliable's figures (agents.benchmark_figures)


def _rescore_folder(out: Path, tasks: list[str] | None) -> int:
    """``--rescore``: ``out/results.json`` re-scored against today's oracle entries (:func:`rescore_task`)."""
    from agents.controllers.oracle import load_cache

    if not (out / "results.json").is_file():
        raise UnsafeInputError(f"{out}/results.json: no such file to re-score")
    results = _read_results(out)
    for t in tasks or list(results):
        if t not in results:
            raise UnsafeInputError(f"--tasks: {t} is not in {out}/results.json (it holds {', '.join(results)})")
        try:
            results[t] = rescore_task(t, results[t], load_cache(t))
        except ValueError as exc:
            raise UnsafeInputError(f"{out}/results.json: {exc}") from None
        a, b = results[t]["_meta"]["seeds"]
        _oracle_convergence(t, list(range(a, b + 1)), out)
    _write_results(out, results)
    print(f"re-scored {', '.join(tasks or results)} in {out}/results.json against the oracle cache as it is now")
    return 0


def main(argv: list[str] | None = None) -> int:
    from agents.controllers.learned import use_one_torch_thread
    from mdep_env.cli_errors import ArgumentParser
    from mdep_env.envs.tasks import TASKS

    ap = ArgumentParser(prog="python -m agents.benchmark", description="run the benchmark on held-out seeds")
    ap.add_argument("--tasks", nargs="+", default=["all"], help=f"'all' or ids of {', '.join(TASKS)}")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed-offset", type=int, default=HELD_OUT_SEED_0)
    ap.add_argument("--out", required=True)
    ap.add_argument("--runs", default="runs", help="folder of training runs (one subfolder per run)")
    ap.add_argument("--policies", nargs="+", default=None, help="only these baselines (default: all)")
    ap.add_argument(
        "--update", action="store_true", help="keep the other tasks of an existing DIR/results.json (replace these)"
    )
    ap.add_argument(
        "--keep", action="store_true",
        help="with --update: also keep these tasks' rows this run does not evaluate (baselines left out by "
        "--policies, learned groups not in --runs); the seeds must be the same",
    )
    ap.add_argument(
        "--rescore", action="store_true",
        help="run no policy: re-score DIR/results.json's rows (of --tasks, 'all': every task it holds) against "
        "the oracle entries as they are now, from their stored per-launch safe scores (rescore_task)",
    )
    a = ap.parse_args(argv)
    use_one_torch_thread()
    tasks = list(TASKS) if a.tasks == ["all"] else a.tasks
    for t in tasks:
        if t not in TASKS:
            ap.error(f"--tasks: unknown task {t!r}; allowed 'all' or {', '.join(TASKS)}")
    if a.rescore:
        if a.update or a.keep or a.policies:
            ap.error("--rescore runs no policy: it takes only --out and --tasks")
        return _rescore_folder(check_writable_folder(Path(a.out)), None if a.tasks == ["all"] else tasks)
    if not 1 <= a.episodes <= 100_000:
        ap.error(f"--episodes = {a.episodes} is out of range; allowed [1, 100000]")
    if a.seed_offset < HELD_OUT_SEED_0:
        ap.error(f"--seed-offset = {a.seed_offset} is out of range; allowed >= {HELD_OUT_SEED_0} (held-out seeds)")
    out = check_writable_folder(Path(a.out))
    if a.keep and not a.update:
        ap.error("--keep needs --update (it keeps rows of DIR/results.json)")
    results = {}
    earlier = {}
    if a.update and (out / "results.json").exists():
        earlier = _read_results(out)
        results = {k: v for k, v in earlier.items() if k not in tasks}
    t0 = time.time()
    for t in tasks:
        seeds = list(range(a.seed_offset, a.seed_offset + a.episodes)) if TASKS[t].randomized else [a.seed_offset]
        kept = earlier.get(t) if a.keep else None
        why = _kept_seeds_differ(t, kept, seeds)
        if why:
            ap.error(f"--keep ({out}/results.json): {why} (the same --seed-offset and --episodes)")
        results[t] = evaluate_task(t, seeds, Path(a.runs), a.policies, keep=kept)
        results = {k: results[k] for k in TASKS if k in results}  # tables in the tasks' order
        _learning_curves(results[t], t, out)
        _oracle_convergence(t, seeds, out)
    _write_results(out, results)
    print(markdown(results))
    print(f"wrote {out}/results.json, results.md and the figures ({time.time() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    from mdep_env.cli_errors import run_command

    raise SystemExit(run_command(main, "python -m agents.benchmark"))
