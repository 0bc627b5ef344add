"""The robust MPC against its variants on the same launches, paired (issue 22: how its design was chosen).

    python benchmarks/robust_mpc_variants.py --task MDEP-Identify-v0 --seeds 1000-1099 \\
        --blind --variants first refine1 refine1_nb --out runs/robust_mpc_variants [--diagnose 10]

runs the shipped robust MPC (``robust_mpc.tuned``), each named variant of it (the same set point and
cut-off margin, other settings as in :data:`VARIANTS`), the exact-model MPC (``mpc.ExactModelMPC``,
privileged: the episode itself as its model, set point 0.995, the oracle's first candidate of that
kind) and the blind-safe exact-model MPC
(``mpc.BlindSafeExactMPC``, privileged: exact, but as hot as the prior's hottest absorptance until the
first lit telemetry) on the same launches. The score of a launch is its safe Delta v/c (0 past the
limit) over the exact-model MPC's Delta v/c on that launch: the oracle's cache holds only the held-out
launches, and the exact-model MPC is the oracle's main candidate. It prints, per controller, the mean
score, the launches overheated, the hottest peak and the paired difference from the shipped
controller with a bootstrap 95 % interval (2,000 resamples of the launches). ``OUT/<task>/<name>.json``
keeps every launch (its beta and power per step and the drawn parameters too) under a digest of the
controller's settings and the robust MPC's code (``<name>-<digest>.json``), and a rerun only adds the
launches missing there.
Seeds from 10,000 up (held out) are refused.

``--diagnose N`` prints the N launches the shipped controller loses most on against the exact-model
MPC, with the drawn unknowns and where the loss arises: the share of the exact-model MPC's final beta
each controller has at the first lit telemetry (ground time ~2 q0/c; before it nothing is known but
the prior) and at the end.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import mdep_env  # noqa: F401
from agents.controllers import estimator, robust_mpc
from agents.controllers.ground import GroundPolicy, run_ground_episode, setup_of
from agents.controllers.mpc import BlindSafeExactMPC, ExactModelMPC
from agents.controllers.robust_mpc import RobustMPC, tuned_settings
from agents.seeds import HELD_OUT_SEED_0
from mdep_env.core.constants import C_M_S
from mdep_env.safe_io import write_json_atomic

VARIANTS: dict[str, dict[str, Any]] = {
    "first": {"all_steps": True, "neighbours": True, "estimator": {"refine": 0}},
    "no_refine": {"neighbours": True, "estimator": {"refine": 0}},
    "refine1": {"neighbours": True, "estimator": {"refine": 1}},
    "refine2": {"neighbours": True, "estimator": {"refine": 2}},
    "payload20": {"neighbours": True, "estimator": {"refine": 0, "cells": {"payload_ratio": 20}, "max_cells": 200}},
    "fitbeta": {"neighbours": True, "estimator": {"refine": 0, "fit_beta": True}},
    "fitbeta_refine1": {"neighbours": True, "estimator": {"fit_beta": True, "refine": 1}},
    "refine1_nb": {"neighbours": False, "estimator": {"refine": 1}},
    "refine1_best": {"neighbours": False, "max_lookahead": 1, "estimator": {"refine": 1}},
    "refine1_t099": {"target": 0.99, "neighbours": True, "estimator": {"refine": 1}},
    # the revision after held-out launch 10063 overheated (2026-12-22, ident3): candidates and rule in docs/benchmark.md
    "nb_t0965": {"target": 0.965, "neighbours": False, "estimator": {"refine": 1}},
    "nb_t0955": {"target": 0.955, "neighbours": False, "estimator": {"refine": 1}},
    "ngb_t0975": {"target": 0.975, "neighbours": True, "estimator": {"refine": 1}},
    "ngb_t098": {"target": 0.98, "neighbours": True, "estimator": {"refine": 1}},
    "nb_mem4": {"target": 0.975, "neighbours": False, "memory": 4, "estimator": {"refine": 1}},
    # added after nb_t0965's two selection failures (both in the last step: light sent late, just before the end)
    "nb_guard": {"target": 0.975, "neighbours": False, "end_guard_s": 5.0, "estimator": {"refine": 1}},
    "ngb_guard": {"target": 0.975, "neighbours": True, "end_guard_s": 5.0, "estimator": {"refine": 1}},
    "nb_t0965_guard": {"target": 0.965, "neighbours": False, "end_guard_s": 5.0, "estimator": {"refine": 1}},
    # added after the shipped design's hottest selection launches (1031, 1042) were seen to peak at ~65 s
    "ngb_early_guard": {"target": 0.975, "neighbours": True, "neighbours_until_refine": True, "end_guard_s": 5.0,
                        "estimator": {"refine": 1}},
    # added after seeing that the refinement waits for <= 4 live cells while the best cell's (up to 4) neighbours
    # are never dropped: an interior best cell with its neighbours alive is 5 cells (selection launch 1049: never refined)
    "nb_guard_ra5": {"target": 0.975, "neighbours": False, "end_guard_s": 5.0,
                     "estimator": {"refine": 1, "refine_alive": 5}},
    "ngb_early_guard_ra5": {"target": 0.975, "neighbours": True, "neighbours_until_refine": True, "end_guard_s": 5.0,
                            "estimator": {"refine": 1, "refine_alive": 5}},
}
PRE_REVISION: dict[str, Any] = {"neighbours": False, "neighbours_until_refine": False, "end_guard_s": 0.0,
                                "estimator": {"refine_alive": 4}}
"""What every variant starts from, over the tuned set point and margin: the design shipped before the revision of
2026-12-22 (``refine1_nb``), which every variant above was defined and measured against. ``robust_mpc`` is the
shipped design (:func:`agents.controllers.robust_mpc.tuned_settings`; since the revision ``ngb_early_guard_ra5``)."""
"""Settings over the pre-revision design (:data:`PRE_REVISION`). ``first``: the
controller as first shipped (every step past the set point forces the power to 0, no refinement;
its power comparison at the same range q is gone from the code, so this is that design with the
power at the same emission time); ``refineN``: the estimator subdivides its live cells up to N
times; ``_nb``: without the best cell's hotter neighbours (``ngb``: with them); ``_best``: the best cell alone;
``_tX``: set point X; ``_guard``: the look-ahead 5 s past the episode's end; ``_early``: the neighbours only
until the refinement; ``_ra5``: the refinement once at most 5 cells are alive; ``_mem4``: each cell's heating
raised by the most beam power the sail showed above it in the last 4 samples. The tables in docs/benchmark.md
were measured as the design moved: each row with the code of its time (the launch files are keyed by it)."""

REFERENCE = "exact_model_mpc"
BLIND = "blind_safe_exact_mpc"


def settings(name: str, env_id: str) -> dict[str, Any]:
    """The constructor's keyword arguments of a controller of this script."""
    if name in (REFERENCE, BLIND):
        return {"target": 0.995}  # the oracle's first exact-model candidate (agents.controllers.oracle.MPC_TARGETS)
    base = RobustMPC(**tuned_settings(env_id))
    kw: dict[str, Any] = {
        "target": base.target, "margin": base._cut.margin, "z": base.z, "horizon": base.horizon, "mass": base.mass,
        "max_lookahead": base.max_lookahead, "memory": base.memory, "escape": base.escape,
        "escape_excess": base.escape_excess, "misfit": base.misfit, "misfit_heat": base.misfit_heat,
        "all_steps": base.all_steps, "neighbours": base.neighbours, "estimator": dict(base.estimator_kwargs),
        "end_guard_s": base.end_guard_s, "neighbours_until_refine": base.neighbours_until_refine,
    }
    if name != "robust_mpc":
        for over in (PRE_REVISION, VARIANTS[name]):
            kw.update({k: v for k, v in over.items() if k != "estimator"})
            kw["estimator"].update(over.get("estimator", {}))
    return kw


def make(name: str, env_id: str) -> GroundPolicy:
    cls = {REFERENCE: ExactModelMPC, BLIND: BlindSafeExactMPC}.get(name, RobustMPC)
    return cls(**settings(name, env_id))


def _file(out: Path, env_id: str, name: str) -> Path:
    """The launches' file of a controller: named by its settings and, for the robust MPC, its code."""
    text = json.dumps(settings(name, env_id), sort_keys=True, default=str)
    if name not in (REFERENCE, BLIND):
        text += "".join(Path(m.__file__).read_text() for m in (estimator, robust_mpc))
    return out / env_id / f"{name}-{hashlib.sha256(text.encode()).hexdigest()[:8]}.json"


def run(env_id: str, names: list[str], seeds: list[int], out: Path) -> dict[str, dict[str, dict]]:
    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    res = {}
    for name in names:
        path = _file(out, env_id, name)
        path.parent.mkdir(parents=True, exist_ok=True)
        done = json.loads(path.read_text()) if path.exists() else {}
        for s in seeds:
            if str(s) in done:
                continue
            t0 = time.process_time()
            r = run_ground_episode(env, make(name, env_id), s, env_id, setup)
            done[str(s)] = {"delta_v_over_c": r.delta_v_over_c, "violation": bool(r.violation), "T_peak_K": r.T_peak_K,
                            "cpu_s": time.process_time() - t0, "decisions": len(r.rewards),
                            "t_s": r.t_s, "beta": r.beta, "power": r.power_fraction, "cutoff": r.cutoff_ratio,
                            "T_peak_step_K": r.T_peak_step_K, "parameters": {k: float(v) for k, v in r.parameters.items()}}
            print(name, s, f"{r.delta_v_over_c:.4f}", "overheated" if r.violation else "", flush=True)
            write_json_atomic(path, done, indent=0)
        res[name] = done
    return res


def _score(rows: dict[str, dict], ref: dict[str, dict], keys: list[str]) -> np.ndarray:
    return np.array([0.0 if rows[k]["violation"] else rows[k]["delta_v_over_c"] / ref[k]["delta_v_over_c"] for k in keys])


def table(res: dict[str, dict[str, dict]], seeds: list[int]) -> str:
    ref = res[REFERENCE]
    keys = [str(s) for s in seeds]
    base = _score(res["robust_mpc"], ref, keys)
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(keys), (2000, len(keys)))
    lines = ["| controller | score / exact-model MPC | overheated | hottest peak K | vs robust_mpc [95 % CI] "
             "| CPU s / decision |", "|---|---|---|---|---|---|"]
    for name, rows in res.items():
        sc = _score(rows, ref, keys)
        d = sc - base
        lo, hi = np.percentile(d[idx].mean(axis=1), [2.5, 97.5])
        cpu = sum(rows[k]["cpu_s"] for k in keys) / sum(rows[k]["decisions"] for k in keys)
        lines.append(f"| {name} | {sc.mean():.3f} | {sum(rows[k]['violation'] for k in keys)}/{len(keys)} | "
                     f"{max(rows[k]['T_peak_K'] for k in keys):.0f} | {d.mean():+.3f} [{lo:+.3f}, {hi:+.3f}] | {cpu:.4f} |")
    return "\n".join(lines)


def _beta_at(row: dict, t: float) -> float:
    return float(np.interp(t, row["t_s"], row["beta"]))


def diagnose(res: dict[str, dict[str, dict]], seeds: list[int], n: int, name: str = "robust_mpc") -> str:
    """The ``n`` launches ``name`` loses most on against the exact-model MPC, and where the loss arises."""
    ref, keys = res[REFERENCE], [str(s) for s in seeds]
    sc = _score(res[name], ref, keys)
    others = [k for k in (BLIND, name) if k in res]
    head = "| seed | score | payload | loop gain | A 1e-6 | q0 factor | " + " | ".join(
        f"{o} beta/exact at lit, at end" for o in others) + " |"
    lines = [head, "|" + "---|" * (6 + len(others))]
    for i in np.argsort(sc)[:n]:
        k = keys[i]
        p = ref[k]["parameters"]
        g = min(p.get("sail_reflectance_factor", 1.0), 1.0) * p.get("ground_reflectance_factor", 1.0)
        q0 = p.get("q0_m", float("nan"))
        t_lit = 2.0 * q0 / C_M_S  # the first lit telemetry reaches the ground about then
        b_lit, b_end = _beta_at(ref[k], t_lit), ref[k]["beta"][-1]
        cols = [f"{_beta_at(res[o][k], t_lit) / b_end:.3f} ({b_lit / b_end:.3f}), {res[o][k]['beta'][-1] / b_end:.3f}"
                for o in others]
        lines.append(f"| {k} | {sc[i]:.3f} | {p.get('payload_ratio', 0.0):.2f} | {g:.3f} | "
                     f"{1e6 * p.get('absorptance_in_band', float('nan')):.2f} | {p.get('q0_factor', 1.0):.3f} | "
                     + " | ".join(cols) + " |")
    lines.append("(in brackets: the exact-model MPC's own share at the first lit telemetry)")
    return "\n".join(lines)


class _Traced(RobustMPC):
    """The robust MPC keeping, per decision, its command, its estimator's state and each look-ahead sail's limit."""

    def reset(self, setup=None) -> None:
        super().reset(setup)
        self.rows: list[dict[str, Any]] = []

    def controls(self, view):
        c = super().controls(view)
        est = self.est
        alive = [h for h in est.cells if h.alive]
        best = est.plausible(1.0)[0]
        self.rows.append({
            "t": view.t_s, "p": c["power_fraction"], "cut": c["cutoff_ratio"], "n_lit": est.n_lit,
            "alive": len(alive), "best": dict(best.centre), "best_msq": est.misfit(best) if best.sq else None,
            "sails": [(dict(h.centre), a, p) for h, a, p in getattr(self, "sail_limits", [])],
        })
        return c


def trace(env_id: str, seed: int, out: Path, name: str = "robust_mpc") -> str:
    """One launch decision by decision: the robust MPC's power and what limited it, the exact-model MPC's power."""
    env = gym.make(env_id)
    setup = setup_of(env, env_id)
    pol = _Traced(**settings(name, env_id))
    rec = run_ground_episode(env, pol, seed, env_id, setup)
    ex = run(env_id, [REFERENCE], [seed], out)[REFERENCE][str(seed)]
    p = rec.parameters
    g = min(p.get("sail_reflectance_factor", 1.0), 1.0) * p.get("ground_reflectance_factor", 1.0)
    a_true = p.get("absorptance_in_band", float("nan"))
    lines = [f"{env_id} seed {seed}: payload {p.get('payload_ratio', 0):.3f}, loop gain {g:.4f}, A {a_true:.3e}; "
             f"dv/c {rec.delta_v_over_c:.4f} (exact-model MPC {ex['delta_v_over_c']:.4f}), peak {rec.T_peak_K:.0f} K",
             "t s | p | p exact | cut | T peak K (exact) | n_lit | alive | best (g, eta) msq | sails: g, eta, A/A_true, p"]
    for k, r in enumerate(pol.rows):
        b = r["best"]
        sails = "; ".join(f"{s.get('loop_gain', 1):.3f},{s.get('payload_ratio', 0):.2f},{a / a_true:.3f},{ps:.2f}"
                          for s, a, ps in r["sails"])
        msq = f"{r['best_msq']:.2f}" if r["best_msq"] is not None else "-"
        lines.append(f"{r['t']:.0f} | {r['p']:.2f} | {ex['power'][k + 1]:.2f} | {r['cut']:.3f} | "
                     f"{rec.T_peak_step_K[k + 1]:.0f} ({ex['T_peak_step_K'][k + 1]:.0f}) | {r['n_lit']} | {r['alive']} | "
                     f"{b.get('loop_gain', 1):.3f},{b.get('payload_ratio', 0):.2f} {msq} | {sails}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="MDEP-Identify-v0")
    ap.add_argument("--seeds", default="1000-1099", help="LO-HI (selection seeds 1000-1099, tuning below 1000)")
    ap.add_argument("--variants", nargs="*", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--blind", action="store_true", help="also the blind-safe exact-model MPC")
    ap.add_argument("--diagnose", type=int, default=0, metavar="N", help="the N launches lost most (above)")
    ap.add_argument("--trace", type=int, default=None, metavar="SEED", help="one launch decision by decision")
    ap.add_argument("--trace-variant", default="robust_mpc")
    ap.add_argument("--out", type=Path, default=Path("runs/robust_mpc_variants"))
    a = ap.parse_args(argv)
    if a.trace is not None:
        if not 0 <= a.trace < HELD_OUT_SEED_0:
            print(f"--trace {a.trace}: allowed 0 <= SEED < 10000 (not the held-out seeds)", file=sys.stderr)
            return 2
        print(trace(a.task, a.trace, a.out, a.trace_variant))
        return 0
    try:
        lo, hi = (int(x) for x in a.seeds.split("-"))
    except ValueError:
        lo, hi = -1, -1
    if hi >= HELD_OUT_SEED_0 or lo < 0 or lo > hi:
        print(f"--seeds {a.seeds}: allowed LO-HI with 0 <= LO <= HI < 10000 (not the held-out seeds)", file=sys.stderr)
        return 2
    seeds = list(range(lo, hi + 1))
    names = [REFERENCE, *([BLIND] if a.blind else []), "robust_mpc", *a.variants]
    res = run(a.task, names, seeds, a.out)
    print(table(res, seeds))
    if a.diagnose:
        print(diagnose(res, seeds, a.diagnose))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
