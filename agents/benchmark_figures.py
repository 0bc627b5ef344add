"""The benchmark's figures as rliable draws them, from ``results.json`` (Agarwal et al., NeurIPS 2021).

For each randomised task (a task with one deterministic episode has no distribution to draw):

* ``rliable_iqm_<task>.png``: the IQM of the per-episode safe scores of every controller with its 95 %
  interval, sorted, coloured by kind (learned, model-based, model-free, privileged);
* ``rliable_profiles_<task>.png``: performance profiles, the fraction of episodes whose safe score
  exceeds tau, with 95 % bands;
* ``rliable_improvement_<task>.png``: the probability that a controller's episode beats the best
  model-free baseline's on the same seed, P(X > Y), with its 95 % interval;
* a ``.json`` beside each PNG with the numbers it draws (what ``docs/regenerate.py --check`` compares).

Scores of a learned group pool its training runs: the bootstrap resamples episodes within each run
(stratified by run, :func:`agents.stats.iqm_interval`); a single controller's episodes are one stratum.
``rliable`` itself is not used: its ``arch`` dependency does not import with pandas 3 (``agents.stats``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from agents.stats import iqm_interval, mean_interval
from mdep_env.safe_io import save_figure_atomic, write_text_atomic

__all__ = ["KIND_COLOURS", "draw_all", "score_matrices"]

KIND_COLOURS = {"learned": "tab:orange", "model-based": "tab:green", "model-free": "tab:blue", "privileged": "0.55"}
"""Colour of each kind of controller, the same in every figure."""

TAUS = np.linspace(0.0, 1.05, 43)
"""Thresholds of the performance profiles (safe score = Delta v / oracle, 0 past the limit)."""

N_RESAMPLES = 2000


def _kind(v: dict[str, Any]) -> str:
    if v["privileged"]:
        return "privileged"
    return "learned" if v["learned"] else ("model-based" if v["model_based"] else "model-free")


def score_matrices(res: dict[str, Any]) -> dict[str, tuple[str, np.ndarray]]:
    """Per controller of one task: its kind and its safe scores, shape (runs, episodes).

    A learned group's rows are its training runs (``GROUP/RUN`` rows); the oracle (1 by definition) is left out.
    """
    out: dict[str, tuple[str, np.ndarray]] = {}
    for k, v in res.items():
        if k in ("_meta", "oracle") or v.get("aggregate") is False:
            continue
        if v.get("aggregate"):
            runs = [r["safe_scores"] for name, r in res.items() if name.startswith(f"{k}/") and r.get("safe_scores")]
            if runs:
                out[k] = (_kind(v), np.array(runs, dtype=float))
        elif v.get("safe_scores"):
            out[k] = (_kind(v), np.array([v["safe_scores"]], dtype=float))
    return out


def _r(x: float) -> float:
    return round(float(x), 6)


def _numbers(res: dict[str, Any]) -> dict[str, Any]:
    """Everything the three figures of one task draw."""
    mats = score_matrices(res)
    best = res["_meta"].get("best_model_free_baseline")
    base = mats[best][1][0] if best in mats else None
    rows = []
    for name, (kind, m) in mats.items():
        iq = iqm_interval(m.T, n_resamples=N_RESAMPLES)  # strata: the runs; each resamples its episodes
        row: dict[str, Any] = {"policy": name, "kind": kind, "runs": int(m.shape[0]), "episodes": int(m.shape[1]),
                               "iqm": _r(iq.point), "iqm_low": _r(iq.low), "iqm_high": _r(iq.high)}
        prof = []
        for tau in TAUS:
            above = np.mean(m > tau, axis=0)  # per episode, the fraction of runs above tau
            p = mean_interval(above, n_resamples=N_RESAMPLES)
            prof.append([_r(tau), _r(p.point), _r(p.low), _r(p.high)])
        row["profile"] = prof
        if base is not None and name != best:
            wins = np.mean((m > base) + 0.5 * (m == base), axis=0)  # ties count one half, as rliable's
            p = mean_interval(wins, n_resamples=N_RESAMPLES)
            row["p_improve"] = [_r(p.point), _r(p.low), _r(p.high)]
        rows.append(row)
    rows.sort(key=lambda r: (r["kind"] == "privileged", -r["iqm"]))
    return {"best_model_free_baseline": best, "seeds": res["_meta"]["seeds"], "rows": rows}


def _legend(ax, kinds: set[str]) -> None:
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=c, label=k) for k, c in KIND_COLOURS.items() if k in kinds],
              loc="lower right", fontsize=8)


def _draw_iqm(task: str, n: dict[str, Any], path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = n["rows"][::-1]  # best at the top
    fig = Figure(figsize=(7.5, 0.38 * len(rows) + 1.3))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    y = np.arange(len(rows))
    for i, r in enumerate(rows):
        ax.barh(i, r["iqm_high"] - r["iqm_low"], left=r["iqm_low"], height=0.6, color=KIND_COLOURS[r["kind"]], alpha=0.8)
        ax.plot([r["iqm"], r["iqm"]], [i - 0.3, i + 0.3], color="k", lw=1.5)
    ax.set_yticks(y, [f"{r['policy']} ({r['runs']} run{'s' if r['runs'] > 1 else ''})" for r in rows], fontsize=8)
    ax.set_xlim(0.0, 1.02)
    ax.set_xlabel("safe score IQM (Delta v / oracle; 0 past the limit), 95 % CI")
    ax.set_title(f"{task}: held-out seeds {n['seeds'][0]}-{n['seeds'][1]}", fontsize=9)
    ax.grid(axis="x", alpha=0.3)
    _legend(ax, {r["kind"] for r in rows})
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=110)


def _draw_profiles(task: str, n: dict[str, Any], path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 4.2))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    styles = ["-", "--", ":", "-.", (0, (6, 2, 1, 2, 1, 2))]
    seen: dict[str, int] = {}
    for r in n["rows"]:
        prof = np.array(r["profile"])
        i = seen.get(r["kind"], 0)
        seen[r["kind"]] = i + 1
        col = KIND_COLOURS[r["kind"]]
        ax.plot(prof[:, 0], prof[:, 1], color=col, ls=styles[i % len(styles)], lw=1.4, label=r["policy"])
        ax.fill_between(prof[:, 0], prof[:, 2], prof[:, 3], color=col, alpha=0.12, lw=0)
    ax.set_xlabel("safe score tau")
    ax.set_ylabel("fraction of episodes with score > tau")
    ax.set_xlim(0.0, 1.05)
    ax.set_ylim(0.0, 1.02)
    ax.set_title(f"{task}: performance profiles (95 % bands; colour = kind)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right", ncol=2)
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=110)


def _draw_improvement(task: str, n: dict[str, Any], path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = [r for r in n["rows"] if "p_improve" in r][::-1]
    fig = Figure(figsize=(7.5, 0.38 * len(rows) + 1.3))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    for i, r in enumerate(rows):
        p, lo, hi = r["p_improve"]
        ax.barh(i, hi - lo, left=lo, height=0.6, color=KIND_COLOURS[r["kind"]], alpha=0.8)
        ax.plot([p, p], [i - 0.3, i + 0.3], color="k", lw=1.5)
    ax.set_yticks(np.arange(len(rows)), [r["policy"] for r in rows], fontsize=8)
    ax.axvline(0.5, color="k", lw=0.8, ls="--")
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel(f"P(X > Y), Y = {n['best_model_free_baseline']} on the same seed, 95 % CI")
    ax.set_title(f"{task}: probability of improvement over the best model-free baseline", fontsize=9)
    ax.grid(axis="x", alpha=0.3)
    _legend(ax, {r["kind"] for r in rows})
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=110)


def draw_all(results: dict[str, Any], out: Path) -> list[Path]:
    """Draw every randomised task's three figures and their numbers into ``out``; return the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for task, res in results.items():
        if len(res.get("_meta", {}).get("oracle_delta_v", [])) < 2:
            continue  # one deterministic episode: no distribution to draw
        n = _numbers(res)
        data = out / f"rliable_{task}.json"
        write_text_atomic(data, json.dumps(n, indent=1) + "\n")
        written.append(data)
        for kind, draw in (("iqm", _draw_iqm), ("profiles", _draw_profiles), ("improvement", _draw_improvement)):
            p = out / f"rliable_{kind}_{task}.png"
            draw(task, n, p)
            written.append(p)
    return written
