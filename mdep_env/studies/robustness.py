"""The seed's robustness claim: every mirror's reflectance changed by 5 % changes Delta v by less than 10 %.

``mdep robustness [--scale 0.95] [--convention einstein]`` prints, for each sail design with the
designed ground mirror M_DE on the seed protocol, Delta v / c nominal, with the sail's
reflectance scaled, with M_DE's scaled, and with both, and the relative changes. The light a
scaled mirror no longer reflects is transmitted (absorptance unchanged); a scale above 1 caps the
reflectance at ``1 - A`` (the light there is), and the table says so when it does.
"""

from __future__ import annotations

import numpy as np

from mdep_env.cli_errors import ArgumentParser, bounded_float, run_command
from mdep_env.core.mirrors import TabulatedMirror, scaled_reflectance
from mdep_env.physics.cavity import Simulator, ground_mirror, sail_mirror
from mdep_env.scenario import load_scenario

SCALE_RANGE = (0.5, 1.5)
"""Allowed reflectance factors: the study is about small changes (a sail that reflects almost
nothing makes the solver's first step underflow)."""


def scaled(m: TabulatedMirror, factor: float) -> TabulatedMirror:
    """The same mirror with its reflectance times ``factor`` (absorptance kept, R capped at 1 - A)."""
    return scaled_reflectance(m, factor, name=f"{m.name}*{factor:g}")


def capped_fraction(m: TabulatedMirror, factor: float) -> float:
    """Fraction of the mirror's frequency grid where ``factor`` x R would pass 1 - A (and is capped)."""
    k = m.kernel()
    return float(np.mean(k.table[0] * factor > 1.0 - k.table[1]))


def robustness(sail: str, factor: float = 0.95, convention: str = "einstein", ground: str = "M_DE",
               rtol: float = 1e-9) -> dict[str, float]:
    """Delta v / c of the seed protocol with nominal and scaled reflectances."""
    s = load_scenario("seed", {"sail.mirror": sail, "ground_mirror.mirror": ground,
                               "model.convention": convention, "solver.rtol": rtol})
    ms = sail_mirror(s)
    mg, b, design = ground_mirror(s)
    out = {}
    for label, sm, gm in (("nominal", ms, mg), ("sail", scaled(ms, factor), mg), ("ground", ms, scaled(mg, factor)),
                          ("both", scaled(ms, factor), scaled(mg, factor))):
        out[label] = Simulator(s, record=None, sail=sm, ground=(gm, b, design)).run().delta_v_over_c
    out["sail_capped_fraction"] = capped_fraction(ms, factor)
    out["ground_capped_fraction"] = capped_fraction(mg, factor)
    return out


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="mdep robustness", description=__doc__.splitlines()[0])
    lo, hi = SCALE_RANGE
    p.add_argument("--scale", type=bounded_float(lo, hi), default=0.95,
                   help=f"factor on every reflectance, [{lo:g}, {hi:g}]")
    p.add_argument("--convention", choices=("einstein", "seed"), default="einstein")
    a = p.parse_args(argv)
    print(f"| sail | Delta v / c nominal | R_S x {a.scale:g} | R_DE x {a.scale:g} | both | largest change |")
    print("|---|---|---|---|---|---|")
    capped: list[str] = []
    for sail in ("M_S1", "M_S2", "M_S3"):
        r = robustness(sail, a.scale, a.convention)
        ch = max(abs(r[k] / r["nominal"] - 1) for k in ("sail", "ground", "both"))
        print(f"| {sail} | {r['nominal']:.5f} | {r['sail']:.5f} | {r['ground']:.5f} | {r['both']:.5f} | "
              f"{ch * 100:.1f} % |")
        if r["sail_capped_fraction"] or r["ground_capped_fraction"]:
            capped.append(f"{sail} {r['sail_capped_fraction']:.0%} of its grid, M_DE {r['ground_capped_fraction']:.0%}")
    if capped:
        print(f"R x {a.scale:g} capped at 1 - A on: " + "; ".join(capped))
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(main, "mdep robustness"))
