"""Benchmark launch controllers on the nominal and the randomised scenario.

    python -m agents.evaluate [--policies ppo seed best_constant feedback open_loop] [--episodes 100]
                              [--scenarios MDEP-v0 MDEP-Randomized-v0] [--out out/agents]

A policy is a baseline name (``seed``, ``best_constant``, ``feedback``, ``open_loop``, ``hand``),
``ppo`` (the shipped policy, agents/policies/default: PPO residual on the feedback heuristic),
``ppo_structured`` (agents/policies/structured: PPO alone in the structured action space), or a
run folder of any algorithm agents.train trains (``ppo:runs/NAME``, ``sac:runs/NAME``,
``recurrent_ppo:runs/NAME`` or a path; the folder's meta.json names the algorithm;
``ppo:runs/NAME/best_model.zip`` picks another model file of the folder). Each policy runs the
episodes of seeds 0..N-1 on every scenario (MDEP-v0 is
deterministic: its N episodes are equal).

Printed (and written to ``<out>/results.md``): a markdown table per scenario with the mean and
standard deviation of Delta v/c, the mean and highest peak temperature, the thermal violations
(episodes whose peak temperature passed the limit, or that were terminated), the mean laser
energy emitted (ledger ``emitted_J`` at the end, including the light in flight at t = 0), and the
mean Delta v/c per PJ of laser energy. ``<out>/episodes.json`` holds every episode's summary;
``<out>/<policy>__<scenario>.png`` the beta(t), power, cut-off and T(t) of the first episodes.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.controllers.ground import EpisodeRecord, run_episode
from mdep_env.cli_errors import UsageError
from mdep_env.safe_io import atomic_path, check_writable_folder, write_json_atomic, write_text_atomic

__all__ = ["DEFAULT_POLICIES", "DEFAULT_SCENARIOS", "evaluate", "load_policy", "markdown_table", "summarise"]

DEFAULT_POLICIES = ("ppo", "ppo_structured", "seed", "best_constant", "feedback", "open_loop", "hand")
DEFAULT_SCENARIOS = ("MDEP-v0", "MDEP-Randomized-v0")


def load_policy(spec: str):
    """A policy object from a name (baseline or ``ppo``) or a run folder (``ppo:DIR[/file.zip]`` or ``DIR``).

    Run folders are loaded by :class:`agents.policy.PPOPolicy`: shipped folders are checked against
    their SHA256SUMS, statistics are read from ``vecnormalize.npz`` (a ``.pkl`` is refused) and the
    model zip without unpickling its entries. A model zip is still an SB3 pickle container that
    SB3's own ``PPO.load`` executes code from: evaluate model zips from trusted sources only.
    """
    from agents.baselines import BASELINES, make_baseline

    if spec in BASELINES:
        return make_baseline(spec)
    from agents.policy import DEFAULT_POLICY_DIR, PPOPolicy

    if spec == "ppo":
        return PPOPolicy(DEFAULT_POLICY_DIR, name="ppo")
    if spec == "ppo_structured":
        return PPOPolicy(DEFAULT_POLICY_DIR.parent / "structured", name="ppo_structured")
    from agents.algorithms import canonical_name

    prefix, _, rest = spec.partition(":")
    path = rest if rest and canonical_name(prefix) is not None else spec
    p = Path(path)
    if p.suffix == ".zip":
        pol = PPOPolicy(p.parent, model=p.name)
        pol.name = f"{pol.algo}:{p.parent.name}/{p.stem}"
        return pol
    if p.is_dir():
        pol = PPOPolicy(p)
        pol.name = f"{pol.algo}:{p.name}"
        return pol
    raise ValueError(
        f"unknown policy {spec!r}: a baseline ({', '.join(BASELINES)}), 'ppo', 'ppo_structured' or a run folder"
    )


def _load_or_refuse(spec: str):
    """:func:`load_policy`, with every bad policy (unknown name, bad folder or file) as one-line UsageError."""
    from agents.artifacts import ChecksumError, UnsafeFileError
    from agents.literals import LiteralError
    from agents.train_config import ConfigError

    try:
        return load_policy(spec)
    except (ValueError, KeyError, ChecksumError, UnsafeFileError, ConfigError, LiteralError, OSError) as exc:
        raise UsageError(f"--policies {spec}: {' '.join(str(exc).split())}") from None


def summarise(records: list[EpisodeRecord]) -> dict[str, Any]:
    """Mean and spread of the table's quantities over episodes."""
    dv = np.array([r.delta_v_over_c for r in records])
    tp = np.array([r.T_peak_K for r in records], dtype=float)
    e = np.array([r.laser_energy_J for r in records])
    return {
        "episodes": len(records),
        "delta_v_mean": float(dv.mean()),
        "delta_v_std": float(dv.std()),
        "delta_v_min": float(dv.min()),
        "T_peak_mean": float(np.nanmean(tp)) if np.isfinite(tp).any() else float("nan"),
        "T_peak_max": float(np.nanmax(tp)) if np.isfinite(tp).any() else float("nan"),
        "violations": int(sum(r.violation for r in records)),
        "terminated": int(sum(r.terminated for r in records)),
        "energy_J_mean": float(e.mean()),
        "dv_per_PJ_mean": float(np.mean(dv / (e / 1e15))),
        "return_mean": float(np.mean([r.episode_return for r in records])),
    }


def markdown_table(results: dict[str, dict[str, dict[str, Any]]]) -> str:
    """results[scenario][policy] = summarise(...) -> markdown."""
    lines = []
    for scen, pols in results.items():
        lines.append(f"\n**{scen}**\n")
        lines.append(
            "| policy | episodes | Delta v/c mean | std | min | peak T mean (K) | peak T max (K) "
            "| violations | terminated | laser energy (TJ) | Delta v/c per PJ | return |"
        )
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for name, s in pols.items():
            lines.append(
                f"| {name} | {s['episodes']} | {s['delta_v_mean']:.4f} | {s['delta_v_std']:.4f} | {s['delta_v_min']:.4f} "
                f"| {s['T_peak_mean']:.1f} | {s['T_peak_max']:.1f} | {s['violations']} | {s['terminated']} "
                f"| {s['energy_J_mean'] / 1e12:.2f} | {s['dv_per_PJ_mean']:.3f} | {s['return_mean']:.3f} |"
            )
    return "\n".join(lines) + "\n"


def _save_figure(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=90, format="png")
    finally:
        plt.close(fig)


def plot_episodes(records: list[EpisodeRecord], path: Path, title: str, n: int = 5) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(16, 3.6))
    for r in records[:n]:
        t = np.asarray(r.t_s)
        lab = f"seed {r.seed}"
        axes[0].plot(t, r.beta, label=lab)
        # controls in force during each step: the value reported at its end
        axes[1].step(t[:-1], r.power_fraction[1:], where="post")
        axes[2].step(t[:-1], r.cutoff_ratio[1:], where="post")
        axes[3].plot(t[1:], r.T_peak_step_K[1:])
    if records and records[0].T_limit_K:
        axes[3].axhline(records[0].T_limit_K, color="k", ls="--", lw=0.8, label="limit")
    for ax, lab in zip(axes, ("beta", "power fraction", "cut-off w_c / w_L", "step peak T (K)"), strict=True):
        ax.set_xlabel("t (s)")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[3].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    _save_figure(fig, path)


def plot_comparison(recs_by_policy: dict[str, list[EpisodeRecord]], path: Path, title: str, seed_index: int = 0) -> None:
    """One episode (the same seed) of every policy: beta(t), power, cut-off and step peak T."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
    lim = None
    for name, recs in recs_by_policy.items():
        if not recs:
            continue
        r = recs[min(seed_index, len(recs) - 1)]
        lim = r.T_limit_K or lim
        t = np.asarray(r.t_s)
        axes[0].plot(t, r.beta, label=name)
        axes[1].step(t[:-1], r.power_fraction[1:], where="post")
        axes[2].step(t[:-1], r.cutoff_ratio[1:], where="post")
        axes[3].plot(t[1:], r.T_peak_step_K[1:])
    if lim:
        axes[3].axhline(lim, color="k", ls="--", lw=0.8)
        axes[3].set_ylim(0.6 * lim, 1.2 * lim)
    for ax, lab in zip(axes, ("beta", "power fraction", "cut-off w_c / w_L", "step peak T (K)"), strict=True):
        ax.set_xlabel("t (s)")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[1].set_xscale("symlog", linthresh=50)
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    _save_figure(fig, path)


def evaluate(
    policies=DEFAULT_POLICIES,
    episodes: int = 100,
    scenarios=DEFAULT_SCENARIOS,
    out: str | Path | None = None,
    env_kwargs: dict | None = None,
    figures: bool = True,
    verbose: bool = True,
    seed_offset: int = 0,
):
    """Run every policy on every scenario over seeds 0..episodes-1; return (results, records)."""
    import gymnasium as gym

    import mdep_env  # noqa: F401

    outp = check_writable_folder(out) if out else None  # before any episode runs
    unknown = [s for s in scenarios if s not in gym.registry]
    if unknown:
        mdep_ids = sorted(k for k in gym.registry if k.startswith("MDEP"))
        raise UsageError(f"--scenarios: unknown env id(s) {', '.join(unknown)}; allowed {', '.join(mdep_ids)}")
    pols = [_load_or_refuse(p) if isinstance(p, str) else p for p in policies]
    results: dict[str, dict[str, dict[str, Any]]] = {}
    records: dict[str, dict[str, list[EpisodeRecord]]] = {}
    for scen in scenarios:
        env = gym.make(scen, **(env_kwargs or {}))
        results[scen], records[scen] = {}, {}
        for pol in pols:
            t0 = time.time()
            recs = [run_episode(env, pol, seed, env_id=scen) for seed in range(seed_offset, seed_offset + episodes)]
            records[scen][pol.name] = recs
            results[scen][pol.name] = s = summarise(recs)
            s["wall_s"] = time.time() - t0
            if verbose:
                print(
                    f"  {scen:20s} {pol.name:28s} dv/c {s['delta_v_mean']:.4f} +- {s['delta_v_std']:.4f}  "
                    f"violations {s['violations']}/{episodes}  ({s['wall_s']:.1f} s)",
                    file=sys.stderr,
                )
            if outp and figures:
                safe = pol.name.replace(":", "_").replace("/", "_")
                plot_episodes(recs, outp / f"{safe}__{scen}.png", f"{pol.name} on {scen}")
        env.close()
        if outp and figures:
            plot_comparison(records[scen], outp / f"compare__{scen}.png", f"seed {seed_offset} on {scen}")
    if outp:
        write_text_atomic(outp / "results.md", markdown_table(results))
        episodes = {sc: {p: [r.summary() for r in rs] for p, rs in d.items()} for sc, d in records.items()}
        write_json_atomic(outp / "episodes.json", episodes, indent=None)
        write_json_atomic(outp / "results.json", results, indent=1)
    return results, records


def main(argv: list[str] | None = None) -> int:
    from agents.controllers.learned import use_one_torch_thread
    from mdep_env.cli_errors import ArgumentParser, bounded_int

    ap = ArgumentParser(prog="python -m agents.evaluate", description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--policies", nargs="+", default=list(DEFAULT_POLICIES), metavar="POLICY",
        help="baselines (seed, best_constant, feedback, open_loop, hand), the shipped ppo or ppo_structured, or a "
        "training run: ppo:RUN, sac:RUN, recurrent_ppo:RUN (a run folder, e.g. ppo:runs/NAME; "
        "ppo:runs/NAME/best_model.zip for another model file of it) (default: %(default)s)",
    )
    ap.add_argument("--episodes", type=bounded_int(1, 10**6), default=100)
    ap.add_argument("--scenarios", nargs="+", default=list(DEFAULT_SCENARIOS))
    ap.add_argument("--out", default="out/agents")
    ap.add_argument("--env-kwargs", default=None, help="JSON keyword arguments of gym.make, e.g. '{\"overrides\": {...}}'")
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--seed-offset", type=bounded_int(0, 2**31), default=0,
                    help="seeds seed_offset .. seed_offset + N - 1")
    a = ap.parse_args(argv)
    try:
        kw = json.loads(a.env_kwargs) if a.env_kwargs else None
    except json.JSONDecodeError as exc:
        raise UsageError(f"--env-kwargs is not JSON ({exc}); allowed a JSON object") from None
    if kw is not None and not isinstance(kw, dict):
        raise UsageError(f"--env-kwargs must be a JSON object, got {type(kw).__name__}")
    use_one_torch_thread()
    results, _ = evaluate(
        a.policies, a.episodes, a.scenarios, a.out, kw, figures=not a.no_figures, seed_offset=a.seed_offset
    )
    print(markdown_table(results))
    return 0


if __name__ == "__main__":
    from mdep_env.cli_errors import run_command

    sys.exit(run_command(main, "python -m agents.evaluate"))
