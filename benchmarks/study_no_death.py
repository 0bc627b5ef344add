"""The no-death scenario of issue 13: cost growth, live components, and how alike the live components are.

    PYTHONPATH=$PWD python benchmarks/study_no_death.py 0.25 0.5 1          # one JSON line per t_F
    PYTHONPATH=$PWD python benchmarks/study_no_death.py --ledger [--max-step 2e-4]
    PYTHONPATH=$PWD python benchmarks/study_no_death.py --lumping 0.25 0.5 1 2 4 10 [--unlumped-up-to 10]
    PYTHONPATH=$PWD python benchmarks/study_no_death.py --reference 0.05     # lumped vs the reference solver

The first form integrates ``laser.power_W=1e9 sail.mass_kg=10 launch.q0_m=1e5 ground_mirror.fill_factor=0.999
ground_mirror.cutoff_ratio=0.05`` to each t_F (``solver.max_work`` raised) and prints the wall time, the live
components and the spread of the live components' sail-frame frequencies and powers at the end (neighbours
sorted by frequency, newest first). ``--ledger`` prints the energy ledger's relative residual at
t = 0.9 .. 1 s (``--max-step`` forces denser steps, to test whether the residual depends on them).
``--lumping`` integrates each t_F with the lumped tail (``solver.merge_after`` = 64 and the default 256)
and without it (``merge_after = 0``, up to ``--unlumped-up-to`` s) and prints, per run, the wall time,
Delta v, its relative difference from the unlumped run, the live and lumped components, the tail's
error bound and the ledger residual. ``--reference`` runs the fast path unlumped and lumped to 9
components (``merge_after = 8``) against the independent reference solver (which never lumps; minutes).
Docs: docs/solver.md, "The no-death scenario".
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from mdep_env.physics.cavity import Simulator
from mdep_env.scenario import load_scenario

NO_DEATH = {"laser.power_W": 1e9, "sail.mass_kg": 10.0, "launch.q0_m": 1e5, "ground_mirror.fill_factor": 0.999,
            "ground_mirror.cutoff_ratio": 0.05, "solver.max_work": 1e10, "solver.merge_after": 0}


def spread(t_final_s: float) -> dict[str, float]:
    s = load_scenario("seed", {**NO_DEATH, "launch.t_final_s": t_final_s})
    sim = Simulator(s, record=None)
    t0 = time.perf_counter()
    st = sim.advance_to(t_final_s)
    wall = time.perf_counter() - t0
    sp = sim.spectrum()
    order = np.argsort(-sp["omega_sail_rad_s"])
    p, w = sp["power_W"][order], sp["omega_sail_rad_s"][order] / s.omega_L_rad_s
    return {"t_F_s": t_final_s, "wall_s": round(wall, 2), "alive": int(st.components_alive), "beta": st.beta,
            "omega_spread_rel": float((w.max() - w.min()) / w.max()),
            "omega_neighbour_rel_median": float(np.median(1.0 - w[1:] / w[:-1])),
            "power_max_over_min": float(p.max() / p.min()),
            "power_neighbour_ratio_median": float(np.median(p[1:] / p[:-1])),
            "ledger_relative_residual": sim.ledger().relative_residual}


def ledger(max_step_s: float | None) -> None:
    ov = {**NO_DEATH, "launch.t_final_s": 1.0}
    if max_step_s is not None:
        ov["solver.max_step_s"] = max_step_s
    sim = Simulator(load_scenario("seed", ov), record=None)
    for t in (0.9, 0.95, 0.97, 0.985, 1.0):
        st = sim.advance_to(t)
        led = sim.ledger()
        print(json.dumps({"max_step_s": max_step_s, "t_s": t, "alive": st.components_alive,
                          "relative_residual": led.relative_residual, "residual_J": led.residual_J,
                          "steps": sim.result().n_steps}), flush=True)


def lumping(t_finals: list[float], unlumped_up_to_s: float) -> None:
    for tf in t_finals:
        ref = None
        for merge_after in (0, 64, 256):
            if merge_after == 0 and tf > unlumped_up_to_s:
                continue
            ov = {**NO_DEATH, "launch.t_final_s": tf, "solver.merge_after": merge_after}
            sim = Simulator(load_scenario("seed", ov), record=None)
            t0 = time.perf_counter()
            sim.advance_to(tf)
            wall = time.perf_counter() - t0
            r = sim.result()
            dv = r.delta_v_over_c
            if merge_after == 0:
                ref = dv
            print(json.dumps({"t_F_s": tf, "merge_after": merge_after, "wall_s": round(wall, 2), "delta_v_over_c": dv,
                              "rel_diff_vs_unlumped": None if ref is None else abs(dv - ref) / ref,
                              "steps": r.n_steps, "alive": r.final.components_alive,
                              "components_merged": r.components_merged,
                              "merge_error_bound_J": r.merge_error_bound_J,
                              "ledger_relative_residual": r.ledger.relative_residual}), flush=True)


def reference(t_finals: list[float]) -> None:
    from mdep_env.physics.reference_scenario import compare_with_fast

    for tf in t_finals:
        for merge_after in (0, 8):
            c = compare_with_fast(load_scenario("seed", {**NO_DEATH, "launch.t_final_s": tf,
                                                         "solver.merge_after": merge_after}))
            print(json.dumps({"t_F_s": tf, "merge_after": merge_after, "delta_v_fast": c.delta_v_fast,
                              "delta_v_reference": c.delta_v_reference, "delta_v_rel_diff": c.delta_v_rel_diff,
                              "ledger_max_diff_over_emitted": max(c.ledger_diff().values()),
                              "alive_fast": c.alive_fast, "alive_reference": c.alive_reference,
                              "wall_reference_s": round(c.wall_reference_s, 1)}), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("t_final", nargs="*", type=float, default=[0.25, 0.5, 1.0])
    ap.add_argument("--ledger", action="store_true")
    ap.add_argument("--max-step", type=float, default=None)
    ap.add_argument("--lumping", action="store_true")
    ap.add_argument("--unlumped-up-to", type=float, default=2.0)
    ap.add_argument("--reference", action="store_true")
    a = ap.parse_args()
    if a.reference:
        reference(a.t_final)
        return
    if a.lumping:
        lumping(a.t_final, a.unlumped_up_to)
        return
    if a.ledger:
        ledger(a.max_step)
        return
    for tf in a.t_final:
        print(json.dumps(spread(tf)), flush=True)


if __name__ == "__main__":
    main()
