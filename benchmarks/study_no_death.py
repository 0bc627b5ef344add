"""The no-death scenario of issue 13: cost growth, live components, and how alike the live components are.

    PYTHONPATH=$PWD python benchmarks/study_no_death.py 0.25 0.5 1          # one JSON line per t_F
    PYTHONPATH=$PWD python benchmarks/study_no_death.py --ledger [--max-step 2e-4]

The first form integrates ``laser.power_W=1e9 sail.mass_kg=10 launch.q0_m=1e5 ground_mirror.fill_factor=0.999
ground_mirror.cutoff_ratio=0.05`` to each t_F (``solver.max_work`` raised) and prints the wall time, the live
components and the spread of the live components' sail-frame frequencies and powers at the end (neighbours
sorted by frequency, newest first). ``--ledger`` prints the energy ledger's relative residual at
t = 0.9 .. 1 s (``--max-step`` forces denser steps, to test whether the residual depends on them).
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
            "ground_mirror.cutoff_ratio": 0.05, "solver.max_work": 1e10}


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("t_final", nargs="*", type=float, default=[0.25, 0.5, 1.0])
    ap.add_argument("--ledger", action="store_true")
    ap.add_argument("--max-step", type=float, default=None)
    a = ap.parse_args()
    if a.ledger:
        ledger(a.max_step)
        return
    for tf in a.t_final:
        print(json.dumps(spread(tf)), flush=True)


if __name__ == "__main__":
    main()
