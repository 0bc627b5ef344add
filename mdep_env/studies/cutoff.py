"""The seed's cut-off study: Delta v / c and peak sail temperature against the M_DE cut-off w_c / w_L.

``mdep cutoff-study [--out cutoff.png] [--points 15] [--t-final 2000] [--variant nominal|low] [--ray | --address ADDR]``

Two launches of the seed's spectra figure (q0 = 5e-4 l_rel and 5e-7 l_rel),
a sail of d_S = 10 m (sigma = 3 g/m^2, so m_S = 0.236 kg), P0 = 50 GW,
convention "einstein", Gaussian optimal focus, b = 0.9, and the seed's simplified
band thermal model (reflection band w >= w_L/2 in the sail frame, absorptance 1e-5
in band and 0.9 below it; see docs/thermal.md). The launches are an ``mdep sweep`` grid
(:mod:`mdep_env.sweep`): a serial loop by default, Ray tasks with ``--ray`` (embedded) or
``--address`` (a cluster), with the same numbers either way.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence

import numpy as np

from mdep_env.cli_errors import ArgumentParser, bounded_float, bounded_int, run_command
from mdep_env.safe_io import save_figure_atomic
from mdep_env.scenario import load_scenario
from mdep_env.sweep import Grid, Launch, LaunchResult, run_serial, validate

D_SAIL_M = 10.0
SIGMA = 3e-3
MAX_POINTS = 200


def study(cutoffs: np.ndarray, q0_over_lrel: float, t_final_s: float, variant: str = "nominal",
          convention: str = "einstein",
          runner: Callable[[Sequence[Launch]], list[LaunchResult]] = run_serial) -> dict[str, np.ndarray]:
    """Delta v / c and peak temperature (K) for each cut-off ratio.

    ``runner`` runs the grid's launches: :func:`mdep_env.sweep.run_serial` or :func:`mdep_env.sweep.run_ray`.
    """
    m_s = SIGMA * math.pi * D_SAIL_M**2 / 4.0
    base = load_scenario("seed", {"sail.mass_kg": m_s, "model.convention": convention,
                                  "launch.t_final_s": t_final_s, "solver.rtol": 1e-8})
    base = base.replace({"launch.q0_m": q0_over_lrel * base.l_rel_m})
    data = base.to_dict()
    data["thermal"] = {"model": "band", "variant": variant}
    key = "ground_mirror.cutoff_ratio"
    grid = Grid(base=data, points=[{key: float(wc)} for wc in cutoffs], keys=[key])
    rows = runner(validate(grid))
    for r in rows:
        if r.error:
            raise RuntimeError(f"cut-off study: launch w_c / w_L = {r.overrides[key]} failed: {r.error}")
    return {"cutoff_ratio": np.asarray(cutoffs), "delta_v_over_c": np.array([r.delta_v_over_c for r in rows]),
            "peak_T_K": np.array([r.peak_temperature_K for r in rows])}


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="mdep cutoff-study", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="cutoff_study.png")
    p.add_argument("--points", type=bounded_int(1, MAX_POINTS), default=15,
                   help=f"cut-off ratios from 0.3 to 1.0 (1 ... {MAX_POINTS}; two launches each)")
    p.add_argument("--t-final", type=bounded_float(0.0, 1e9, lo_open=True), default=2000.0,
                   help="launch duration, s (0, 1e9]")
    p.add_argument("--variant", choices=("nominal", "low"), default="nominal")
    p.add_argument("--ray", action="store_true", help="run the launches as Ray tasks on an embedded Ray instance")
    p.add_argument("--address", default=None, help="run them on a Ray cluster: auto, HOST:PORT or ray://HOST:PORT")
    a = p.parse_args(argv)
    runner, started = run_serial, False
    if a.ray or a.address:
        from functools import partial

        from mdep_env.parallel import RayUnavailableError, start_ray
        from mdep_env.sweep import run_ray

        try:
            started = start_ray(a.address)
        except RayUnavailableError as exc:
            print(f"mdep cutoff-study: {exc}", file=sys.stderr)
            return 2
        runner = partial(run_ray, progress=False)
    try:
        return _figure(a, runner)
    finally:
        if started:
            import ray

            ray.shutdown()


def _figure(a: argparse.Namespace, runner) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    wc = np.linspace(0.3, 1.0, a.points)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    print("| q0 / l_rel | w_c / w_L | Delta v / c | peak T (K) |")
    print("|---|---|---|---|")
    for q0 in (5e-4, 5e-7):
        res = study(wc, q0, a.t_final, a.variant, runner=runner)
        for w, d, t in zip(res["cutoff_ratio"], res["delta_v_over_c"], res["peak_T_K"], strict=True):
            print(f"| {q0:.0e} | {w:.3f} | {d:.6f} | {t:.0f} |")
        ax1.plot(wc, res["delta_v_over_c"], "o-", label=f"q0 = {q0:g} l_rel")
        ax2.semilogy(wc, res["peak_T_K"], "o-", label=f"q0 = {q0:g} l_rel")
    ax2.axhline(1000.0, color="k", ls="--", label="1000 K limit")
    ax1.set_xlabel("w_c / w_L")
    ax1.set_ylabel("Delta v / c")
    ax2.set_xlabel("w_c / w_L")
    ax2.set_ylabel("peak T (K)")
    for ax in (ax1, ax2):
        ax.axvline(0.5, color="gray", lw=0.8)
        ax.legend()
    fig.suptitle(f"cut-off study: d_S = 10 m, P0 = 50 GW, t_F = {a.t_final:g} s, band sail ({a.variant})")
    fig.tight_layout()
    save_figure_atomic(fig, a.out, dpi=120)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(main, "mdep cutoff-study"))
