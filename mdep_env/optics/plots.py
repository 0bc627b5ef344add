"""Figures of the optics layer: reflectance of the sails and of M_DE against omega / omega_L.

``python -m mdep_env.optics.plots --out reflectance.png`` (or :func:`main`)
writes the analogue of the seed paper's reflectivity figure: R of M_S1,
M_S2, M_S3 and M_DE from 0.3 to 1.1 omega_L, the band omega_L/2..omega_L
(the frequencies the sail sees during the launch) shaded.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mdep_env.optics.stacks import OMEGA_L_RAD_S, load_design
from mdep_env.safe_io import atomic_path

__all__ = ["plot_reflectance", "main"]

_DEFAULT_DESIGNS = ("M_S1", "M_S2", "M_S3", "M_DE")
# command-line bounds: a transfer-matrix spectrum costs O(points x layers) per design
MAX_POINTS = 1_000_000
MAX_OMEGA_RATIO = 100.0
MAX_DESIGNS = 20
CHUNK_POINTS = 20_000
"""Frequencies per transfer-matrix batch: the working memory is that of a batch (~20 MB), not of ``points``."""


def plot_reflectance(
    out_png: str | Path,
    designs: Sequence[str] = _DEFAULT_DESIGNS,
    omega_min_over_omega_l: float = 0.3,
    omega_max_over_omega_l: float = 1.1,
    points: int = 2000,
) -> Path:
    """Plot R against omega / omega_L for ``designs`` and write a PNG.

    Parameters
    ----------
    out_png : str or Path
        Output file (parent folders are created).
    designs : sequence of str
        Design names or YAML paths.
    omega_min_over_omega_l, omega_max_over_omega_l : float
        Frequency axis, in units of omega_L = 2 pi c / 1064 nm (0 < min < max).
    points : int
        Frequency samples (>= 2).

    Returns
    -------
    Path
        The written file.
    """
    if not (0 < omega_min_over_omega_l < omega_max_over_omega_l):
        raise ValueError(
            f"omega range [{omega_min_over_omega_l}, {omega_max_over_omega_l}] omega_L is empty; "
            "allowed 0 < omega_min_over_omega_l < omega_max_over_omega_l"
        )
    if int(points) != points or points < 2:
        raise ValueError(f"points = {points!r}; allowed an integer >= 2")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.linspace(omega_min_over_omega_l, omega_max_over_omega_l, int(points))
    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=150)
    ax.axvspan(0.5, 1.0, color="0.88", zorder=0, label=r"$\omega_L/2 \ldots \omega_L$")
    styles = {"M_DE": dict(color="k", lw=1.8, ls="--")}
    for name in designs:
        design = load_design(name)
        # the spectrum is pointwise in omega: batches give the same R with bounded working memory
        r = np.concatenate(
            [design.spectrum_omega(x[i : i + CHUNK_POINTS] * OMEGA_L_RAD_S).R for i in range(0, x.size, CHUNK_POINTS)]
        )
        ax.plot(x, r, label=design.name, **styles.get(design.name, dict(lw=1.4)))
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(0.0, 1.02)
    ax.set_xlabel(r"$\omega / \omega_L$  ($\lambda_0$ = 1064 nm)")
    ax.set_ylabel("reflectance R")
    ax.set_title("Sails M_S1-M_S3 and ground mirror M_DE (normal incidence, real dispersion)", fontsize=9)
    ax.legend(loc="center left", bbox_to_anchor=(0.0, 0.6), fontsize=8, framealpha=0.9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_path(out) as tmp:
            fig.savefig(tmp, format=out.suffix.lstrip(".") or "png")
    finally:
        plt.close(fig)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: ``plot-mirrors --out FILE.png [--designs M_S1 M_S2 ...] [--points N]``."""
    from mdep_env.cli_errors import ArgumentParser, UsageError, bounded_float, bounded_int
    from mdep_env.optics.stacks import DesignError

    parser = ArgumentParser(
        prog="mdep reflectance", description="Reflectance of the mirror designs against omega / omega_L."
    )
    parser.add_argument("--out", default="out/reflectance.png", help="output PNG (default %(default)s)")
    parser.add_argument("--designs", nargs="+", default=list(_DEFAULT_DESIGNS), help="names or YAML paths")
    parser.add_argument("--points", type=bounded_int(2, MAX_POINTS), default=2000,
                        help="frequency samples (default %(default)s)")
    parser.add_argument("--wmin", type=bounded_float(0.0, MAX_OMEGA_RATIO, lo_open=True), default=0.3,
                        help="lowest omega / omega_L (default 0.3)")
    parser.add_argument("--wmax", type=bounded_float(0.0, MAX_OMEGA_RATIO, lo_open=True), default=1.1,
                        help="highest omega / omega_L (default 1.1)")
    args = parser.parse_args(argv)
    if not args.wmin < args.wmax:
        raise UsageError(f"arguments --wmin {args.wmin:g} and --wmax {args.wmax:g}: allowed --wmin < --wmax")
    if len(args.designs) > MAX_DESIGNS:
        raise UsageError(f"argument --designs: {len(args.designs)} designs; allowed at most {MAX_DESIGNS}")
    for name in args.designs:
        try:
            load_design(name)
        except DesignError as exc:
            raise UsageError(f"argument --designs: {exc}") from None
    out = plot_reflectance(args.out, args.designs, args.wmin, args.wmax, args.points)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    from mdep_env.cli_errors import run_command

    raise SystemExit(run_command(main, "mdep reflectance"))
