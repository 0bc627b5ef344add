"""Deterministic work counts of the cavity solver per tolerance (issue 14): prints; not a test.

    PYTHONPATH=<checkout> python benchmarks/bench_tolerance.py seed,seedconv,approx,band,bandcut 1e-9,1e-10,1e-11

One JSON line per (case, rtol): Delta v / c, accepted and rejected steps (by cause), evaluations, ledger
residual. Run it under two checkouts to compare them; the counts do not depend on the machine's load.
Cases: the seed protocol under its three conventions, the band sail 0.9-1 w_L (R 0.95, b = 1, no
cut-off, t_F 30 s) without and with the laser off at 14 s, and the 5-50 GW / payload 0-1 family
(fam_<P>_<payload>_<convention>).
"""
from __future__ import annotations

import json
import sys

from mdep_env.physics.cavity import Simulator
from mdep_env.scenario import load_scenario

BAND = {"sail.mirror": "band", "sail.reflectance": 0.95, "sail.absorptance": 0.01, "sail.band_lo_ratio": 0.9,
        "ground_mirror.mirror": "highpass", "model.diffraction": "none", "launch.t_final_s": 30.0,
        "launch.q0_m": 3.5e7, "ground_mirror.fill_factor": 1.0, "ground_mirror.cutoff_ratio": 0.0}
CASES = {
    "seed": ({}, None), "seedconv": ({"model.convention": "seed"}, None), "approx": ({"model.delay": "approx"}, None),
    "band": (BAND, None), "bandcut": (BAND, [(14.0, {"power_fraction": 0.0})]),
}
for P in (5e9, 5e10):
    for pr in (0.0, 1.0):
        for conv in ("einstein", "seed"):
            CASES[f"fam_{P:.0e}_{pr:g}_{conv}"] = (
                {"laser.power_W": P, "sail.payload_ratio": pr, "model.convention": conv}, None)
        CASES[f"fam_{P:.0e}_{pr:g}_approx"] = (
            {"laser.power_W": P, "sail.payload_ratio": pr, "model.delay": "approx"}, None)
cases = sys.argv[1].split(",")
rtols = [float(x) for x in sys.argv[2].split(",")]
for c in cases:
    ov, sched = CASES[c]
    for rt in rtols:
        sim = Simulator(load_scenario("seed", dict(ov, **{"solver.rtol": rt})), record=None)
        r = sim.run(sched)
        print(json.dumps({"case": c, "rtol": rt, "dv": r.delta_v_over_c, "steps": r.n_steps, "rej": r.n_rejected,
                          "by": r.rejected_by, "evals": r.n_evaluations, "res": r.ledger.relative_residual}), flush=True)
