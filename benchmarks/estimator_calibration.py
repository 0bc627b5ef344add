"""Calibration of the estimator's credible intervals on launches drawn from the prior (issue 22).

    python benchmarks/estimator_calibration.py --task MDEP-Identify-v0 --seeds 100-199 \\
        --out docs/benchmark_results/estimator_calibration

runs the tuned robust MPC (``agents.controllers.robust_mpc``) on each launch and records, at every
decision, each unknown's 90 % credible interval from its estimator against the episode's true draw
(read from the episode record after the launch; the controller never sees it). It writes
``OUT.json`` (per unknown: the coverage from one round trip after the first lit telemetry on, and the
coverage and median relative width per 20 s bin of the time since the first lit telemetry) and
``OUT.png``, which plots those curves; ``--log PATH`` also keeps every decision's intervals (~2 MB).
``--n-eff`` recomputes the intervals for other values of the estimator's ``n_eff`` from the same
comparisons (the cells dropped stay dropped), which is how ``n_eff`` was set (tuning seeds only).
Seeds below 1000 are tuning seeds; the held-out range (10,000 up) is refused.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import mdep_env  # noqa: F401
from agents.controllers.ground import run_ground_episode, setup_of
from agents.controllers.robust_mpc import RobustMPC, tuned_settings
from agents.seeds import HELD_OUT_SEED_0
from mdep_env.safe_io import save_figure_atomic, write_json_atomic

TRUTH_KEYS = {
    "absorptance_in_band": "absorptance_in_band",
    "payload_ratio": "payload_ratio",
    "sail_reflectance_factor": "sail_reflectance_factor",
    "ground_reflectance_factor": "ground_reflectance_factor",
}


class Recording(RobustMPC):
    """The robust MPC, keeping its estimator's intervals at every decision (for this study only)."""

    n_effs: tuple[float, ...] = ()

    def reset(self, setup=None) -> None:
        super().reset(setup)
        self.log: list[dict] = []
        self.t_lit: float | None = None

    def controls(self, view):
        c = super().controls(view)
        est = self.est
        if est.n_lit and self.t_lit is None:
            self.t_lit = view.t_s
        row = {"t_s": view.t_s, "n_lit": est.n_lit, "light_time_s": view.light_time_seen_s,
               "t_since_lit_s": None if self.t_lit is None else view.t_s - self.t_lit, "intervals": {}}
        for ne in (None, *self.n_effs):
            key = "default" if ne is None else f"n_eff={ne:g}"
            row["intervals"][key] = {n: (e.low, e.mean, e.high) for n, e in est.estimates(0.9, ne).items()}
        self.log.append(row)
        return c


def truth_of(params: dict, setup) -> dict[str, float]:
    out = {k: float(params[v]) for k, v in TRUTH_KEYS.items() if v in params}
    out["q0_factor"] = float(params["q0_m"]) / float(setup.scenario.launch.q0_m)
    return out


def run(task: str, seeds: list[int], n_effs: tuple[float, ...], kw: dict | None = None) -> dict:
    env = gym.make(task)
    setup = setup_of(env, task)
    settings = kw if kw is not None else tuned_settings(task)  # every setting of the shipped design
    base = RobustMPC(**settings)
    rows = []
    t0 = time.process_time()
    for s in seeds:
        pol = Recording(**settings)
        pol.n_effs = n_effs
        rec = run_ground_episode(env, pol, s, task, setup)
        truth = truth_of(rec.parameters, setup)
        names = sorted(u.name for u in setup.prior)
        rows.append({"seed": s, "truth": {n: truth[n] for n in names}, "log": pol.log})
        print(s, f"{time.process_time() - t0:.0f} CPU-s", flush=True)
    return {"task": task, "seeds": seeds, "prior": {u.name: [u.distribution, u.low, u.high] for u in setup.prior},
            "estimator": base.estimator_kwargs, "launches": rows}


def coverage(data: dict, key: str = "default", after_round_trips: float = 1.0) -> dict[str, float]:
    """Per unknown, the mean over launches of the share of decisions, from one round trip after the first
    lit telemetry on, whose interval covers the truth."""
    out: dict[str, list[float]] = {}
    for launch in data["launches"]:
        for name, true in launch["truth"].items():
            hits = [row["intervals"][key][name][0] <= true <= row["intervals"][key][name][2]
                    for row in launch["log"]
                    if row["t_since_lit_s"] is not None
                    and row["t_since_lit_s"] >= after_round_trips * 2 * row["light_time_s"]]
            if hits:
                out.setdefault(name, []).append(float(np.mean(hits)))
    return {n: float(np.mean(v)) for n, v in out.items()}


def curves(data: dict, key: str = "default") -> dict[str, dict[str, list[float]]]:
    """Per unknown, per 20 s bin of the time since the first lit telemetry: coverage and median relative width."""
    prior = data["prior"]
    bins = np.arange(0.0, 460.0, 20.0)
    out = {}
    for name in sorted(prior):
        dist, lo, hi = prior[name]
        span = math.log(hi / lo) if dist == "log_uniform" else hi - lo
        cov, wid = [[] for _ in bins], [[] for _ in bins]
        for launch in data["launches"]:
            true = launch["truth"][name]
            for row in launch["log"]:
                if row["t_since_lit_s"] is None:
                    continue
                b = int(np.searchsorted(bins, row["t_since_lit_s"], side="right")) - 1
                lo_i, _, hi_i = row["intervals"][key][name]
                cov[b].append(lo_i <= true <= hi_i)
                w = math.log(hi_i / lo_i) if dist == "log_uniform" else hi_i - lo_i
                wid[b].append(w / span if span > 0 else 0.0)
        ok = [k for k in range(len(bins)) if len(cov[k]) >= 5]
        out[name] = {"t_since_lit_s": [float(bins[k] + 10) for k in ok], "coverage": [float(np.mean(cov[k])) for k in ok],
                     "median_relative_width": [float(np.median(wid[k])) for k in ok]}
    return out


def figure(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_c, ax_w) = plt.subplots(1, 2, figsize=(10, 4))
    for i, (name, c) in enumerate(summary["curves"].items()):
        ax_c.plot(c["t_since_lit_s"], c["coverage"], "o-", color=f"C{i}", label=name, ms=3)
        ax_w.semilogy(c["t_since_lit_s"], [max(w, 1e-8) for w in c["median_relative_width"]], "o-", color=f"C{i}",
                      label=name, ms=3)
    ax_c.axhline(0.9, color="k", lw=0.8, ls="--")
    ax_c.set_ylim(0, 1.05)
    ax_c.set_xlabel("time since the first lit telemetry (s)")
    ax_c.set_ylabel("coverage of the 90 % interval")
    ax_w.set_xlabel("time since the first lit telemetry (s)")
    ax_w.set_ylabel("median width / prior range (ln for A)")
    ax_c.legend(fontsize=7)
    seeds = summary["seeds"]
    fig.suptitle(f"{summary['task']}: {summary['launches']} launches from the prior (seeds {seeds[0]}-{seeds[-1]})")
    fig.tight_layout()
    save_figure_atomic(fig, path, dpi=110)
    plt.close(fig)


def summarise(data: dict) -> dict:
    return {"task": data["task"], "seeds": [data["seeds"][0], data["seeds"][-1]], "launches": len(data["launches"]),
            "prior": data["prior"], "estimator": data["estimator"], "coverage_after_first_lit_round_trip": coverage(data),
            "curves": curves(data)}


def _write_json(obj: dict, path: Path) -> None:
    write_json_atomic(path, obj, indent=1)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="MDEP-Identify-v0")
    ap.add_argument("--seeds", default="100-199", help="LO-HI (tuning seeds: below 1000)")
    ap.add_argument("--n-eff", type=float, nargs="*", default=[])
    ap.add_argument("--kw", type=json.loads, default=None, help="RobustMPC settings (JSON; default: the tuned ones)")
    ap.add_argument("--out", type=Path, default=Path("docs/benchmark_results/estimator_calibration"))
    ap.add_argument("--log", type=Path, default=None, help="also write every decision's intervals here (JSON)")
    a = ap.parse_args(argv)
    lo, hi = (int(x) for x in a.seeds.split("-"))
    if hi >= HELD_OUT_SEED_0 or lo < 0 or lo > hi:
        print(f"--seeds {a.seeds}: allowed 0 <= LO <= HI < 10000 (not the held-out seeds)", file=sys.stderr)
        return 2
    data = run(a.task, list(range(lo, hi + 1)), tuple(a.n_eff), a.kw)
    for key in ["default", *(f"n_eff={x:g}" for x in a.n_eff)]:
        print(key, {n: round(v, 3) for n, v in coverage(data, key).items()})
    a.out.parent.mkdir(parents=True, exist_ok=True)
    if a.log is not None:
        _write_json(data, a.log)
    summary = summarise(data)
    _write_json(summary, a.out.with_suffix(".json"))
    figure(summary, a.out.with_suffix(".png"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
