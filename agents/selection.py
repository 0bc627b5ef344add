"""Choosing the shipped policy of a task among its training runs, on selection seeds.

    python -m agents.selection --task MDEP-Delayed-v0 --runs runs --group ppo_delayed \
        --seeds 1000-1099 --ship agents/policies/delayed

Every run of the group (``runs/ppo_delayed_s*``) plays the selection episodes; the run with the
fewest violations, then the highest mean safe Delta v/c (Delta v/c, 0 for an episode past the
limit), is copied to ``--ship`` (:func:`agents.run_folder.ship`: model, statistics, config,
checksums). A policy already shipped there plays the same episodes first; if it is better by
the same rule, the command refuses (exit 2) to replace it unless ``--force``. Selection seeds
lie below the held-out range (10,000 up) and above the tuning seeds (0-7), so the benchmark's
held-out evaluation of the shipped policy never saw the choice.
The table of every run is written to ``<ship>/selection.json``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from agents.seeds import HELD_OUT_SEED_0
from mdep_env.cli_errors import ArgumentParser, UsageError, run_command
from mdep_env.safe_io import write_text_atomic

__all__ = ["main", "replaces", "score_runs", "select"]

HELD_OUT_START = HELD_OUT_SEED_0  # the name this module's callers use


def score_runs(env_id: str, run_dirs: list[Path], seeds: list[int]) -> list[dict[str, Any]]:
    """Violations and mean safe Delta v/c of each run folder on ``seeds`` (ground view only)."""
    import gymnasium as gym

    import mdep_env  # noqa: F401
    from agents.controllers.ground import run_ground_episode, setup_of
    from agents.controllers.learned import LearnedPolicy

    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    rows = []
    for d in run_dirs:
        t0 = time.process_time()
        pol = LearnedPolicy(d)  # loaded once: reset() clears its per-episode state
        safe, viol = [], 0
        for s in seeds:
            r = run_ground_episode(env, pol, s, env_id, setup)
            viol += bool(r.violation)
            safe.append(0.0 if r.violation else r.delta_v_over_c)
        rows.append(
            {
                "run": str(d),
                "violations": viol,
                "episodes": len(seeds),
                "safe_delta_v_mean": sum(safe) / len(safe),
                "cpu_s": time.process_time() - t0,
            }
        )
    env.close()
    return rows


def _key(row: dict[str, Any]) -> tuple[int, float]:
    """The ranking of a row: fewer violations first, then the higher mean safe Delta v/c."""
    return (row["violations"], -row["safe_delta_v_mean"])


def select(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The row with the fewest violations, ties broken by the higher mean safe Delta v/c."""
    return min(rows, key=_key)


def replaces(best: dict[str, Any], shipped: dict[str, Any] | None) -> bool:
    """Whether ``best`` may replace the ``shipped`` row: it is not worse by :func:`select`'s rule."""
    return shipped is None or _key(best) <= _key(shipped)


def _seed_range(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    a, b = int(lo), int(hi or lo)
    if not 8 <= a <= b < HELD_OUT_START or b - a >= 10_000:
        raise ValueError(f"--seeds {text!r}: allowed a range within 8..{HELD_OUT_START - 1} (below the held-out seeds)")
    return list(range(a, b + 1))


def main(argv: list[str] | None = None) -> int:
    from agents.controllers.learned import use_one_torch_thread
    from mdep_env.envs.tasks import TASKS

    ap = ArgumentParser(prog="python -m agents.selection", description="choose and ship a task's policy")
    ap.add_argument("--task", required=True, choices=list(TASKS))
    ap.add_argument("--runs", default="runs", help="folder of training runs")
    ap.add_argument("--group", required=True, help="run-name prefix: runs <group>_s<seed>")
    ap.add_argument("--seeds", default="1000-1099", help="selection seeds A-B (below 10000)")
    ap.add_argument("--ship", default=None, help="copy the chosen run here (model, statistics, checksums)")
    ap.add_argument("--force", action="store_true", help="replace a shipped policy at --ship even if it scores better")
    a = ap.parse_args(argv)
    use_one_torch_thread()
    try:
        seeds = _seed_range(a.seeds)
    except ValueError as e:
        ap.error(str(e))
    dirs = sorted(p.parent for p in Path(a.runs).glob(f"{a.group}_s*/model.zip"))
    if not dirs:
        ap.error(f"--group {a.group!r}: no run folder {a.runs}/{a.group}_s*/model.zip")
    rows = score_runs(a.task, dirs, seeds)
    best = select(rows)
    for r in rows:
        mark = "*" if r is best else " "
        print(f"{mark} {r['run']}: {r['violations']}/{r['episodes']} violations, safe dv/c {r['safe_delta_v_mean']:.5f}")
    if a.ship:
        from agents.run_folder import ship

        shipped = None
        if (Path(a.ship) / "model.zip").exists():
            shipped = score_runs(a.task, [Path(a.ship)], seeds)[0]
            print(
                f"  shipped {a.ship}: {shipped['violations']}/{shipped['episodes']} violations, "
                f"safe dv/c {shipped['safe_delta_v_mean']:.5f}"
            )
        if not replaces(best, shipped) and not a.force:
            raise UsageError(
                f"--ship {a.ship}: the shipped policy is better on seeds {a.seeds} "
                f"({shipped['violations']} violations, safe dv/c {shipped['safe_delta_v_mean']:.5f}) than "
                f"{best['run']} ({best['violations']}, {best['safe_delta_v_mean']:.5f}); not replaced (--force replaces it)"
            )
        dest = ship(best["run"], a.ship)
        write_text_atomic(dest / "selection.json",
            json.dumps(
                {
                    "task": a.task,
                    "seeds": [seeds[0], seeds[-1]],
                    "chosen": best["run"],
                    "runs": rows,
                    "replaced": shipped,
                    "forced": bool(a.force and not replaces(best, shipped)),
                },
                indent=1,
            )
        )
        print(f"shipped {best['run']} -> {dest}")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(main, "python -m agents.selection"))
