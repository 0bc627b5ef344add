"""Delta v / c of the seed protocol with the sail designs M_S1..M_S3 and the designed ground mirror M_DE.

``mdep designs [--rtol 1e-9]`` prints, for both conventions, MDEP (sail design + M_DE, b = 0.9),
the single reflection with the same sail (DEP, Delta v_S) and their ratio.
"""

from __future__ import annotations

from mdep_env.cli_errors import ArgumentParser, bounded_float, run_command
from mdep_env.physics.cavity import simulate

SAILS = ("M_S1", "M_S2", "M_S3")


def design_table(rtol: float = 1e-9, ground: str = "M_DE") -> list[dict[str, object]]:
    """Rows of (convention, sail, MDEP Delta v / c, DEP Delta v / c, ratio)."""
    rows = []
    for conv in ("seed", "einstein"):
        for sail in SAILS:
            ov = {"sail.mirror": sail, "model.convention": conv, "solver.rtol": rtol}
            mdep = simulate("seed", {**ov, "ground_mirror.mirror": ground}, record=None).delta_v_over_c
            dep = simulate("seed", {**ov, "ground_mirror.mirror": "none"}, record=None).delta_v_over_c
            rows.append({"convention": conv, "sail": sail, "mdep": mdep, "dep": dep, "ratio": mdep / dep})
    return rows


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="mdep designs", description=__doc__.splitlines()[0])
    p.add_argument("--rtol", type=bounded_float(1e-14, 1e-2), default=1e-9, help="solver.rtol, [1e-14, 0.01]")
    p.add_argument("--ground", default="M_DE", help="ground_mirror.mirror: a design under configs/mirrors")
    a = p.parse_args(argv)
    print(f"| convention | sail | MDEP ({a.ground}) Delta v / c | DEP Delta v_S / c | ratio |")
    print("|---|---|---|---|---|")
    for r in design_table(a.rtol, a.ground):
        print(f"| {r['convention']} | {r['sail']} | {r['mdep']:.5f} | {r['dep']:.5f} | {r['ratio']:.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(main, "mdep designs"))
