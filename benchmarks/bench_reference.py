"""The fast path against the independent reference solver on the real protocol; prints tables, not a test.

    python benchmarks/bench_reference.py                        # everything (~40 min of one core)
    python benchmarks/bench_reference.py --cases rand0,rand1    # a selection (minutes)
    python benchmarks/bench_reference.py --cases rand1 --rand-r 0.1,0.05 --fast-max-step 0.005

Cases: the seed protocol (configs/scenarios/seed.yaml: t_F = 500 s, 50 GW, exact delay) under
both conventions, and the randomised launches of
:func:`mdep_env.physics.reference_scenario.randomised_launch` (laser / cut-off / focus schedules
set over intervals, lossy and band mirrors, optimal and commanded focus, both delays).

Table 1, per case: Delta v / c of each code and their relative difference; the largest ledger
term difference (fraction of the emitted energy) and its term; alive and created components
(fast / reference); the live components' largest differences in frequency (relative), in power
(fraction of the total power at the sail) and in power per component (relative); wall times.
Table 2: every ledger term's difference, per case. Table 3: the reference's own convergence
(its step, a fixed fraction r of the round trip, halved): |Delta v(r) - Delta v(r/2)| / Delta v,
the observed order, and the fast path's distance to the finest reference.
"""

from __future__ import annotations

import argparse
import math
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from mdep_env.physics.reference_scenario import (  # noqa: E402
    LEDGER_TERMS,
    Comparison,
    compare_with_fast,
    randomised_launch,
    reference_for_scenario,
)
from mdep_env.scenario import load_scenario  # noqa: E402

SHORT = {"emitted": "em", "kinetic": "kin", "absorbed": "abs", "transmitted": "trans", "spilled_sail": "spill",
         "lost_ground": "lostDE", "left_cavity": "left", "dropped": "drop", "in_flight_up": "up",
         "in_flight_down": "down", "in_flight": "flight"}


CASE_NAMES = ("rand0", "rand1", "rand2", "rand3", "rand4", "seed-einstein", "seed-seed")


def cases(names: list[str], seed_fractions: tuple[float, ...], rand_fractions: tuple[float, ...],
          fast_max_step_s: float | None = None):
    """(name, scenario, control steps, reference step fractions: the first is compared)."""
    out = []
    for case in names:
        if case.startswith("seed-"):
            conv = case.split("-")[1]
            out.append((f"seed 500 s {conv}", load_scenario("seed", {"model.convention": conv}), [], seed_fractions))
            continue
        seed = int(case[4:])
        s, steps = randomised_launch(seed)
        if fast_max_step_s is not None:  # the fast path's step cap; the reference ignores it
            s = s.replace({"solver.max_step_s": fast_max_step_s})
        name = (f"rand{seed} {s.model.convention} {s.model.delay} {s.sail.mirror}/{s.ground_mirror.mirror} "
                f"{s.model.diffraction}")
        out.append((name, s, steps, rand_fractions))
    return out


def row(name: str, c: Comparison) -> str:
    d = c.ledger_diff()
    worst = max(d, key=d.get)
    dp, dw = c.spectrum_diff()
    total = sum(p for _, p, _ in c.spectrum_reference) or 1.0
    dp_total = math.inf
    if not math.isinf(dp):
        pairs = zip(c.spectrum_fast, c.spectrum_reference, strict=True)
        dp_total = max((abs(a[1] - b[1]) for a, b in pairs), default=0.0) / total
    return (f"| {name} | {c.delta_v_fast:.12f} | {c.delta_v_reference:.12f} | {c.delta_v_rel_diff:.1e} | "
            f"{d[worst]:.1e} ({SHORT[worst]}) | {c.alive_fast}/{c.alive_reference} | "
            f"{c.created_fast}/{c.created_reference} | {dw:.1e} | {dp_total:.1e} | {dp:.1e} | "
            f"{c.wall_fast_s:.3f} | {c.wall_reference_s:.1f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASE_NAMES), help=f"comma list from {', '.join(CASE_NAMES)}")
    ap.add_argument("--seed-r", default="0.2,0.4", help="step fractions for the seed protocol (first: compared)")
    ap.add_argument("--rand-r", default="0.1,0.2,0.4", help="step fractions for the randomised launches")
    ap.add_argument("--fast-max-step", type=float, default=None,
                    help="solver.max_step_s of the fast path on the randomised launches, s")
    args = ap.parse_args()
    names = args.cases.split(",")
    for n in names:
        if n not in CASE_NAMES:
            ap.error(f"--cases: {n!r} is not allowed; allowed {', '.join(CASE_NAMES)}")
    seed_r = tuple(float(x) for x in args.seed_r.split(","))
    rand_r = tuple(float(x) for x in args.rand_r.split(","))
    rows, ledgers, convergence = [], [], []
    print("| case | Delta v/c fast | Delta v/c reference | rel. diff | worst ledger term / emitted | alive f/r | "
          "created f/r | spectrum omega rel | spectrum P / total | spectrum P rel (per comp.) | wall fast s | "
          "wall ref s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, s, steps, fractions in cases(names, seed_r, rand_r, args.fast_max_step):
        c = compare_with_fast(s, steps, round_trip_fraction=fractions[0])
        rows.append(row(name, c))
        print(rows[-1], flush=True)
        d = c.ledger_diff()
        ledgers.append(f"| {name} | " + " | ".join(f"{d[t]:.1e}" for t in LEDGER_TERMS) + " |")
        print(ledgers[-1], flush=True)
        beta_of = {fractions[0]: c.delta_v_reference}
        for r in fractions[1:]:
            beta_of[r] = float(reference_for_scenario(s, steps, round_trip_fraction=r).beta[-1])
        fractions = sorted(fractions, reverse=True)  # coarse to fine
        betas = [beta_of[r] for r in fractions]
        diffs = [abs(a - b) / abs(b) for a, b in zip(betas[:-1], betas[1:], strict=True)]
        orders = [math.log2(a / b) if a > 0 and b > 0 else math.nan for a, b in zip(diffs[:-1], diffs[1:], strict=True)]
        fast_to_finest = abs(c.delta_v_fast - betas[-1]) / abs(betas[-1])
        convergence.append(f"| {name} | {', '.join(str(r) for r in fractions)} | "
                           f"{', '.join(f'{x:.1e}' for x in diffs)} | {', '.join(f'{p:.2f}' for p in orders) or '-'} | "
                           f"{fast_to_finest:.1e} |")
        print(convergence[-1], flush=True)
    print("\nLedger term differences, |fast - reference| / emitted:")
    print("| case | " + " | ".join(LEDGER_TERMS) + " |")
    print("|---|" + "---|" * len(LEDGER_TERMS))
    for line in ledgers:
        print(line)
    print("\nReference self-convergence (step = r x round trip, r halved):")
    print("| case | r | rel. change of Delta v per halving | observed order | fast vs finest reference |")
    print("|---|---|---|---|---|")
    for line in convergence:
        print(line)


if __name__ == "__main__":
    main()
