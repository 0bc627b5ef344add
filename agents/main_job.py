"""The main job's closing summary: what ``bash run.sh`` wrote where, and PASS/FAIL against its headline numbers.

    python -m agents.main_job --out out

Each expected number is one measured on this code (``docs/main_job.md``, ``docs/physics.md``), with a
tolerance that allows for platform floating-point differences, not for a change of behaviour: a number
outside it means the code or its environment changed, and is reported as FAIL with both values.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = ["EXPECTED", "Check", "check", "main"]


@dataclass(frozen=True)
class Check:
    """One headline number: where it is read, what it should be, how far it may be."""

    name: str
    file: str  # relative to the output folder
    path: tuple[str, ...]  # keys into the JSON file
    expected: float
    tolerance: float
    why: str

    def measured(self, out: Path) -> float | None:
        p = out / self.file
        if not p.exists():
            return None
        v = json.loads(p.read_text())
        for k in self.path:
            if not isinstance(v, dict) or k not in v:
                return None
            v = v[k]
        return float(v)


EXPECTED: tuple[Check, ...] = (
    Check("shipped PPO, nominal MDEP-v0, Delta v/c", "agents/nominal/results.json",
          ("MDEP-v0", "ppo", "delta_v_mean"), 0.13473, 5e-4, "one deterministic episode"),
    Check("shipped PPO, nominal MDEP-v0, violations", "agents/nominal/results.json",
          ("MDEP-v0", "ppo", "violations"), 0, 0, "peak T stays below 1000 K"),
    Check("best constant protocol, nominal, Delta v/c", "agents/nominal/results.json",
          ("MDEP-v0", "best_constant", "delta_v_mean"), 0.11181, 5e-4, "the baseline PPO must beat by 15 %"),
    Check("shipped PPO, MDEP-Randomized-v0 (seeds 0-99), mean Delta v/c", "agents/randomized/results.json",
          ("MDEP-Randomized-v0", "ppo", "delta_v_mean"), 0.1070, 1e-3, "100 randomised launches"),
    Check("shipped PPO, MDEP-Randomized-v0, violations", "agents/randomized/results.json",
          ("MDEP-Randomized-v0", "ppo", "violations"), 0, 0, "0 of 100 launches past the limit"),
    Check("seed protocol (mdep simulate seed), Delta v/c", "simulate_seed.json",
          ("delta_v_over_c",), 0.1404948326, 1e-8, "einstein convention, exact delay, default rtol 1e-10"),
    Check("seed protocol, |ledger residual| / emitted energy", "simulate_seed.json",
          ("ledger", "relative_residual"), 0.0, 1e-8, "energy conservation closes to ~rtol"),
)
"""The headline numbers the main job is expected to reproduce."""

FIGURES = ("fig1_diffraction.png", "fig2_spectra.png", "fig3_p_over_pinst.png", "fig4_reflectance.png",
           "fig5_cutoff.png", "fig6_merit.png")


def check(out: Path) -> list[tuple[Check, float | None, bool]]:
    """Every expected number: (check, measured value or None if missing, passed)."""
    rows = []
    for c in EXPECTED:
        v = c.measured(out)
        rows.append((c, v, v is not None and abs(v - c.expected) <= c.tolerance))
    return rows


def _written(out: Path) -> list[str]:
    lines = []
    for sub in sorted(p for p in out.iterdir() if p.is_dir()):
        files = sorted(f for f in sub.rglob("*") if f.is_file())
        kinds = sorted({f.suffix for f in files})
        lines.append(f"  {sub}/: {len(files)} files ({', '.join(kinds)})")
    for f in sorted(p for p in out.iterdir() if p.is_file()):
        lines.append(f"  {f}")
    return lines


def main(argv: list[str] | None = None) -> int:
    from mdep_env.cli_errors import ArgumentParser

    ap = ArgumentParser(prog="python -m agents.main_job", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out", help="the main job's output folder (default %(default)s)")
    a = ap.parse_args(argv)
    out = Path(a.out)
    if not out.is_dir():
        ap.error(f"--out = {str(out)!r} is not a folder; allowed the folder bash run.sh wrote")
    print("What was written where:")
    print("\n".join(_written(out)))
    print("  tables: agents/nominal/results.md, agents/randomized/results.md; "
          "figures: agents/*/*.png and figures/fig1-6")
    print("\nHeadline numbers (expected +- tolerance):")
    rows = check(out)
    missing = [f for f in FIGURES if not (out / "figures" / f).exists()]
    for c, v, ok in rows:
        got = "missing" if v is None else f"{v:.10g}"
        print(f"  {'PASS' if ok else 'FAIL'}  {c.name}: {got} (expected {c.expected:.10g} +- {c.tolerance:g}; {c.why})")
    print(f"  {'PASS' if not missing else 'FAIL'}  the seed paper's six figures in {out}/figures"
          + (f" (missing: {', '.join(missing)})" if missing else ""))
    passed = all(ok for _, _, ok in rows) and not missing
    print(f"\n{'PASS' if passed else 'FAIL'}: {sum(ok for _, _, ok in rows) + (not missing)} of {len(rows) + 1} checks")
    return 0 if passed else 1


if __name__ == "__main__":
    from mdep_env.cli_errors import run_command

    sys.exit(run_command(main, "python -m agents.main_job"))
