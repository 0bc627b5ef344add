"""The seed paper's figures, regenerated from the simulator: ``mdep figures --out DIR [--only N]``.

Six PNGs (issue 7; parameters from model.md section 8), each drawn for the
paper's power law (convention ``"seed"``, one factor D per reflection) and,
where it differs, for the energy-conserving ``"einstein"`` law (D^2):

1. ``fig1_diffraction.png`` - capture fractions against distance: the seed's
   optimal-focus Gaussian F_up = F_down, the two-regime model of Kulkarni et
   al. (2018), its Gaussian rescaling, and unfocused beams with d_DE = 100 d_S.
   (No convention enters.)
2. ``fig2_spectra.png`` - ideal reflectors, q0 = 5e-4 and 5e-7 l_rel:
   q(t) / l_rel, beta(t) and the sail-frame spectrum w'_i / w_L against
   t / t_rel coloured by P_i / P0, with the P_i/P0 = 3/4, 1/2, 1/4 lines and the
   frequency fractions w_i / w_L = 3/4, 1/2, 1/4; t_F = 1 t_rel.
3. ``fig3_p_over_pinst.png`` - P / P_inst (P_inst = P0 / (1 - r)) for
   frequency-independent round-trip reflectances r (a, b) and beta(t) of the
   delay model against the instantaneous model, numerical and closed form (c, d).
4. ``fig4_reflectance.png`` - reflectance of M_S1..M_S3 and M_DE. (No convention.)
5. ``fig5_cutoff.png`` - the cut-off study: Delta v / c and peak T against w_c / w_L.
6. ``fig6_merit.png`` - Delta v / c against P0 (5-50 GW, eta = 0) and eta
   (0-1, i.e. a factor 2 in total mass, at 50 GW) for MDEP with M_S1..M_S3,
   DEP and the nonrelativistic DEP model, and the ratios to DEP.

Every figure has a ``*_data`` function returning the numbers behind it (the
tests check those, not pixels), in :mod:`mdep_env.studies.paper_figures` (the
runs; importable from here as before), and a ``draw_*`` function here (the
matplotlib); :func:`robustness_data` gives the numbers of the 5 % reflectance
claim (no figure). The sweeps use ``solver.rtol = 1e-8`` (Delta v to ~1.5e-8
relative on the seed protocol).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from mdep_env.safe_io import write_bytes_atomic
from mdep_env.studies.paper_figures import (  # the numbers behind the figures (their one home)
    CONVENTIONS,
    CUTOFF_T_FINAL_S,
    CUTOFFS,
    LIMIT_K,
    MERIT_ETAS,
    MERIT_GROUND,
    MERIT_POWERS_W,
    PINST_REFLECTANCES,
    POWER_LEVELS,
    RTOL,
    SAIL_DESIGNS,
    SAMPLES,
    SPECTRA_Q0_OVER_LREL,
    SPECTRA_T_FINAL_TREL,
    Progress,
    cutoff_data,
    diffraction_data,
    merit_claims,
    merit_data,
    p_over_pinst_data,
    photon_conservation,
    power_line,
    q0_independence,
    reflectance_data,
    robustness_data,
    spectra_data,
)

__all__ = [
    "CONVENTIONS",
    "CUTOFF_T_FINAL_S",
    "CUTOFFS",
    "LIMIT_K",
    "MERIT_ETAS",
    "MERIT_GROUND",
    "MERIT_POWERS_W",
    "PINST_REFLECTANCES",
    "POWER_LEVELS",
    "RTOL",
    "SAIL_DESIGNS",
    "SAMPLES",
    "SPECTRA_Q0_OVER_LREL",
    "SPECTRA_T_FINAL_TREL",
    "cutoff_data",
    "diffraction_data",
    "merit_claims",
    "merit_data",
    "p_over_pinst_data",
    "photon_conservation",
    "Progress",
    "q0_independence",
    "reflectance_data",
    "robustness_data",
    "spectra_data",
    "FIGURES",
    "draw_cutoff",
    "draw_diffraction",
    "draw_figure",
    "draw_merit",
    "draw_p_over_pinst",
    "draw_reflectance",
    "draw_spectra",
    "main",
]

DPI = 100

_LS = {"seed": "-", "einstein": "--"}
_Q0_COLOR = {5e-4: "C0", 5e-7: "C3"}


# =============================================================== figure 1
def draw_diffraction(data: Mapping[str, object], out: Path) -> Path:
    plt = _plt()
    x = data["x"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, log in zip(axes, (False, True), strict=True):
        ax.plot(x, data["optimal"], "k-", lw=2, label=r"optimal focus (seed) $F_{up}=F_{down}$")
        ax.plot(x, data["kulkarni"], "C1-", label="Kulkarni et al. 2018, two-regime")
        ax.plot(x, data["kulkarni_gaussian"], "C1:", lw=2, label=r"Gaussian rescaling $1-e^{-(L_0/q)^2}$")
        r = data["dde_over_ds"]
        ax.plot(x, data["unfocused_down"], "C2--", label=f"unfocused sail -> M_DE, $d_{{DE}}$ = {r:g} $d_S$")
        ax.plot(x, data["unfocused_up"], "C4-.", label=f"unfocused array -> sail, $d_{{DE}}$ = {r:g} $d_S$")
        ax.set_xscale("log")
        if log:
            ax.set_yscale("log")
            ax.set_ylim(1e-5, 2)
        else:
            ax.set_ylim(0, 1.05)
        ax.axvline(1.0, color="0.6", lw=0.8)
        ax.set_xlabel(r"$q\,/\,q_D$,  $q_D = d_S d_{DE}\,\omega_L / (4 \phi c)$")
        ax.set_ylabel("captured fraction F")
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7.5, loc="lower left")
    fig.suptitle(
        f"Fig. 1  Diffraction: capture fractions (phi = 2; seed q_D = {data['q_d_seed_m']:.3g} m; "
        "convention-independent)",
        fontsize=10,
    )
    return _save(fig, out)


# =============================================================== figure 2
def draw_spectra(data: Mapping[tuple[str, float], Mapping[str, object]], out: Path) -> Path:
    plt = _plt()
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize

    convs = [c for c in CONVENTIONS if any(k[0] == c for k in data)]
    q0s = sorted({k[1] for k in data}, reverse=True)
    fig = plt.figure(figsize=(12, 4.0 + 3.6 * len(q0s)))
    gs = fig.add_gridspec(
        1 + len(q0s),
        len(convs) + 1,
        width_ratios=[1] * len(convs) + [0.04],
        height_ratios=[0.9] + [1] * len(q0s),
    )
    axq = fig.add_subplot(gs[0, 0])
    axb = fig.add_subplot(gs[0, 1] if len(convs) > 1 else gs[0, 0])
    for (conv, q0), run in data.items():
        c = _Q0_COLOR.get(q0, "C5")
        lab = f"q0 = {q0:g} l_rel, {conv}"
        axq.loglog(run["t_trel"], run["q_lrel"], color=c, ls=_LS[conv], label=lab)
        axb.semilogx(run["t_trel"], run["beta"], color=c, ls=_LS[conv], label=lab)
    axq.set_ylabel(r"$q / l_{rel}$")
    axb.set_ylabel(r"$\beta$")
    for ax in (axq, axb):
        ax.set_xlabel(r"$t / t_{rel}$")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    norm = Normalize(0.0, 1.0)
    cmap = plt.get_cmap("viridis")
    lc = None
    for row, q0 in enumerate(q0s, start=1):
        for col, conv in enumerate(convs):
            if (conv, q0) not in data:
                continue
            run = data[(conv, q0)]
            ax = fig.add_subplot(gs[row, col])
            t, p, w = run["t_trel"], run["p_rel"], run["w_sail_rel"]
            segs, cols = [], []
            for j in range(p.shape[1]):
                alive = p[:, j] > 0
                idx = np.nonzero(alive[:-1] & alive[1:])[0]
                if idx.size == 0:
                    continue
                pts = np.stack([t, w[:, j]], axis=1)
                segs.append(np.stack([pts[idx], pts[idx + 1]], axis=1))
                cols.append(0.5 * (p[idx, j] + p[idx + 1, j]))
            lc = LineCollection(np.concatenate(segs), cmap=cmap, norm=norm, linewidths=1.2)
            lc.set_array(np.concatenate(cols))
            ax.add_collection(lc)
            for lev in POWER_LEVELS:
                line = power_line(p, w, lev)
                ax.plot(t, line, color="w", lw=2.2, alpha=0.9)
                ax.plot(
                    t,
                    line,
                    color="r",
                    lw=1.0,
                    label="P_i/P0 = 3/4, 1/2, 1/4" if lev == POWER_LEVELS[0] else None,
                )
                ax.plot(
                    t,
                    lev * run["sqrt_d"],
                    "k:",
                    lw=1.3,
                    label=r"$\omega_i/\omega_L$ = 3/4, 1/2, 1/4" if lev == POWER_LEVELS[0] else None,
                )
            for j, ta in enumerate(run["arrival_trel"], start=1):
                if math.isfinite(ta):
                    n = int(np.nonzero(p[:, j] > 0)[0][0])  # first node after the arrival t_j
                    ax.annotate(
                        f"i = {j}",
                        (t[n], w[n, j]),
                        xytext=(t[n], 0.93 - 0.09 * j),
                        fontsize=7.5,
                        ha="center",
                        arrowprops=dict(arrowstyle="->", lw=0.6, color="0.3"),
                    )
            ax.set_xscale("log")
            t1 = run["arrival_trel"][0]
            ax.set_xlim(0.15 * t1 if math.isfinite(t1) else t[0], t[-1])
            ax.set_ylim(0.0, 1.03)
            ax.set_xlabel(r"$t / t_{rel}$")
            ax.set_ylabel(r"$\omega'_i / \omega_L$ (sail frame)")
            pc = run["line_freq_fraction"][0.5]["median"]
            ax.set_title(f"q0 = {q0:g} l_rel, {conv}: P_i/P0 = 1/2 at w_i/w_L = {pc:.3f}", fontsize=9)
            ax.legend(fontsize=7, loc="lower left")
    if lc is not None:
        cax = fig.add_subplot(gs[1:, -1])
        fig.colorbar(lc, cax=cax, label=r"$P_i / P_0$")
    t_f = next(iter(data.values()))["t_final_trel"]
    fig.suptitle(
        f"Fig. 2  Ideal reflectors (R_S = r_DE = b = 1, no diffraction), m_S = 10 g, P0 = 50 GW, "
        f"t_F = {t_f:g} t_rel; reflections 1-3 labelled",
        fontsize=10,
    )
    return _save(fig, out)


# =============================================================== figure 3
def draw_p_over_pinst(data: Mapping[str, object], out: Path) -> Path:
    plt = _plt()
    from matplotlib.lines import Line2D

    runs = data["runs"]
    q0s = sorted({k[1] for k in runs}, reverse=True)
    rs = sorted({k[2] for k in runs})
    fig, axes = plt.subplots(2, len(q0s), figsize=(6 * len(q0s), 8.4), squeeze=False)
    for col, q0 in enumerate(q0s):
        axp, axb = axes[0, col], axes[1, col]
        for i, r_rt in enumerate(rs):
            c = f"C{i}"
            for conv in CONVENTIONS:
                if (conv, q0, r_rt) not in runs:
                    continue
                run = runs[(conv, q0, r_rt)]
                axp.semilogx(run["t_trel"], run["p_over_pinst"], color=c, ls=_LS[conv])
                axb.semilogx(run["t_trel"], run["beta"], color=c, ls=_LS[conv])
            run = runs[next(k for k in runs if k[1] == q0 and k[2] == r_rt)]
            sl = slice(None, None, max(1, run["t_trel"].size // 60))
            axb.semilogx(
                run["t_trel"][sl],
                run["beta_inst_numeric"][sl],
                color=c,
                ls="none",
                marker="o",
                ms=3,
                mfc="none",
            )
            axb.semilogx(run["t_trel"], run["beta_inst_closed"], color=c, lw=0.9, ls=":")
        axp.axhline(1.0, color="k", lw=0.8)
        axp.set_ylim(0, 1.05)
        axp.set_ylabel(r"$P / P_{inst}$,  $P_{inst} = P_0/(1-r)$")
        axb.set_ylabel(r"$\beta$")
        axp.set_title(f"({'ab'[col % 2]}) P / P_inst, q0 = {q0:g} l_rel", fontsize=9)
        axb.set_title(f"({'cd'[col % 2]}) beta(t), q0 = {q0:g} l_rel", fontsize=9)
        for ax in (axp, axb):
            ax.set_xlabel(r"$t / t_{rel}$")
            ax.grid(alpha=0.3, which="both")
    handles = [Line2D([], [], color=f"C{i}", lw=4, label=f"r = {r_rt:g}") for i, r_rt in enumerate(rs)]
    handles += [Line2D([], [], color="k", ls=_LS[c], label=f"delay model, {c}") for c in CONVENTIONS]
    handles += [
        Line2D(
            [], [], color="k", ls="none", marker="o", mfc="none", label="instantaneous, numerical (DOP853)"
        ),
        Line2D([], [], color="k", ls=":", label="instantaneous, closed form"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle(
        "Fig. 3  Frequency-independent round-trip reflectance r (perfect sail, constant M_DE, b = 1, "
        "no diffraction), m_S = 10 g, P0 = 50 GW",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return _save(fig, out, tight=False)


# =============================================================== figure 4
def draw_reflectance(data: Mapping[str, object], out: Path) -> Path:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.4))
    ax.axvspan(0.5, 1.0, color="0.9", zorder=0, label=r"$\omega_L/2 \ldots \omega_L$")
    for name, d in data["designs"].items():
        kw = dict(color="k", lw=1.8, ls="--") if name == "M_DE" else dict(lw=1.3)
        ax.plot(data["x"], d["R"], label=f"{name} (band mean R = {d['mean_R_band']:.3f})", **kw)
    ax.set_xlim(data["x"][0], data["x"][-1])
    ax.set_ylim(0, 1.02)
    ax.set_xlabel(r"$\omega / \omega_L$  ($\lambda_0$ = 1064 nm, mirror rest frame)")
    ax.set_ylabel("reflectance R (normal incidence)")
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3)
    ax.set_title(
        "Fig. 4  Sails M_S1-M_S3 and ground mirror M_DE (transfer matrix, dispersive indices; "
        "convention-independent)",
        fontsize=9,
    )
    return _save(fig, out)


# =============================================================== figure 5
def draw_cutoff(data: Mapping[str, object], out: Path) -> Path:
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.3))
    for (conv, q0), run in data["runs"].items():
        c = _Q0_COLOR.get(q0, "C5")
        lab = f"q0 = {q0:g} l_rel, {conv}"
        a1.plot(
            run["cutoff_ratio"], run["delta_v_over_c"], color=c, ls=_LS[conv], marker="o", ms=3, label=lab
        )
        a2.semilogy(run["cutoff_ratio"], run["peak_T_K"], color=c, ls=_LS[conv], marker="o", ms=3, label=lab)
        if not run["all_safe"] and math.isfinite(run["safe_cutoff"]):
            a2.axvline(run["safe_cutoff"], color=c, ls=_LS[conv], lw=0.7)
    a2.axhline(LIMIT_K, color="k", ls=":", label="1000 K")
    for ax in (a1, a2):
        ax.axvline(0.5, color="0.6", lw=0.8)
        ax.set_xlabel(r"$\omega_c / \omega_L$")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    a1.set_ylabel(r"$\Delta v / c$")
    a2.set_ylabel("peak sail temperature (K)")
    fig.suptitle(
        f"Fig. 5  Cut-off study: d_S = 10 m, P0 = 50 GW, t_F = {data['t_final_s']:g} s, band sail "
        f"({data['variant']}), b = 0.9, Gaussian optimal focus; thin verticals: lowest safe cut-off",
        fontsize=9.5,
    )
    return _save(fig, out)


# =============================================================== figure 6
def draw_merit(data: Mapping[str, object], out: Path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
    colors = {
        "MDEP M_S1": "C0",
        "MDEP M_S2": "C1",
        "MDEP M_S3": "C2",
        "MDEP ideal": "C7",
        "DEP": "k",
        "NR DEP": "C3",
    }
    for col, (sweep, xs, xlabel) in enumerate(
        (
            ("power", data["powers_W"] / 1e9, r"$P_0$ (GW), $\eta$ = 0"),
            ("eta", data["etas"], r"$\eta$ (payload / sail mass), $P_0$ = 50 GW"),
        )
    ):
        for conv in CONVENTIONS:
            if conv not in data[sweep]:
                continue
            res = data[sweep][conv]
            for name, v in res.items():
                shared = name in ("DEP", "NR DEP")
                if shared and conv != CONVENTIONS[0]:
                    continue
                lab = name if shared else f"{name}, {conv}"
                ls = "-." if shared else _LS[conv]
                axes[0, col].plot(xs, v, color=colors[name], ls=ls, marker="o", ms=2.5, label=lab)
                axes[1, col].plot(
                    xs, v / res["DEP"], color=colors[name], ls=ls, marker="o", ms=2.5, label=lab
                )
        axes[0, col].set_ylabel(r"$\Delta v / c$ after $t_F$ = 500 s")
        axes[1, col].set_ylabel(r"$\Delta v / \Delta v_{DEP}$")
        for ax in axes[:, col]:
            ax.set_xlabel(xlabel)
            ax.grid(alpha=0.3, which="both")
            if sweep == "power":
                ax.set_xscale("log")
        axes[0, col].legend(fontsize=6.5, ncol=2)
    fig.suptitle(
        f"Fig. 6  Figures of merit on the seed protocol (m_S = 10 g, sigma = 3 g/m^2, b = 0.9, "
        f"ground mirror {data['ground']} for M_S1-M_S3); solid: seed, dashed: einstein",
        fontsize=10,
    )
    return _save(fig, out)


# =============================================================== driver
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, out: Path, tight: bool = True) -> Path:
    """Write ``fig`` as a PNG at ``DPI``, quantised to a 256-colour palette (commit-sized files)."""
    import io

    from PIL import Image

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if tight:
        fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format="png")
    _plt().close(fig)
    buf.seek(0)
    png = io.BytesIO()
    with Image.open(buf) as im:
        small = im.convert("RGB").quantize(colors=256, dither=Image.Dither.NONE)
        small.save(png, format="PNG", optimize=True)
    return write_bytes_atomic(out, png.getvalue())


def _n_spectra() -> int:
    return len(CONVENTIONS) * len(SPECTRA_Q0_OVER_LREL)


def _fig1(progress: Progress) -> tuple[dict, Callable, dict]:
    d = diffraction_data()
    return d, draw_diffraction, {k: v for k, v in d.items() if np.ndim(v) == 0}


def _fig2(progress: Progress):
    d = spectra_data(progress=progress)
    summary = {
        f"{c} q0={q:g}": {
            "dv": r["delta_v_over_c"],
            "max_dev_linear": r["max_dev_linear"],
            "max_dev_linear_visible": r["max_dev_linear_visible"],
            "max_dev_power_k": r["max_dev_power_k"],
            "max_dev_power_k_visible": r["max_dev_power_k_visible"],
            "line_freq_fraction": {lv: x["median"] for lv, x in r["line_freq_fraction"].items()},
            "arrivals_trel": r["arrival_trel"],
            "components": r["components_created"],
        }
        for (c, q), r in d.items()
    }
    summary["q0_independence"] = q0_independence(d)
    return d, draw_spectra, summary


def _fig3(progress: Progress):
    d = p_over_pinst_data(progress=progress)
    summary = {
        f"{c} q0={q:g} r={r}": {
            k: v[k]
            for k in ("max_p_over_pinst", "t_max_trel", "final_p_over_pinst", "beta_final", "beta_inst_final")
        }
        for (c, q, r), v in d["runs"].items()
    }
    summary["max_closed_vs_numeric"] = d["max_closed_vs_numeric"]
    return d, draw_p_over_pinst, summary


def _fig4(progress: Progress):
    d = reflectance_data()
    return d, draw_reflectance, {n: {k: v for k, v in x.items() if k != "R"} for n, x in d["designs"].items()}


def _fig5(progress: Progress):
    d = cutoff_data(progress=progress)
    summary = {
        f"{c} q0={q:g}": {k: v for k, v in r.items() if np.ndim(v) == 0} for (c, q), r in d["runs"].items()
    }
    return d, draw_cutoff, summary


def _fig6(progress: Progress):
    d = merit_data(progress=progress)
    summary = {"claims": merit_claims(d), "robustness": robustness_data(progress=progress)}
    return d, draw_merit, summary


FIGURES: dict[int, tuple[str, Callable, int]] = {
    # number: (file name, builder, progress units)
    1: ("fig1_diffraction.png", _fig1, 1),
    2: ("fig2_spectra.png", _fig2, _n_spectra()),
    3: ("fig3_p_over_pinst.png", _fig3, _n_spectra() * len(PINST_REFLECTANCES)),
    4: ("fig4_reflectance.png", _fig4, 1),
    5: ("fig5_cutoff.png", _fig5, _n_spectra() * len(CUTOFFS) + 24),
    6: (
        "fig6_merit.png",
        _fig6,
        (len(MERIT_POWERS_W) + len(MERIT_ETAS)) * (4 * len(CONVENTIONS) + 1)
        + 4 * len(CONVENTIONS) * (len(SAIL_DESIGNS) + 1),
    ),
}


def draw_figure(n: int, out_dir: str | Path, progress: Progress = None) -> tuple[Path, dict]:
    """Compute and draw figure ``n`` (1-6) into ``out_dir``; returns (PNG path, summary numbers)."""
    if n not in FIGURES:
        raise ValueError(f"figure {n!r} does not exist; allowed {sorted(FIGURES)}")
    name, builder, _ = FIGURES[n]
    data, draw, summary = builder(progress)
    return draw(data, Path(out_dir) / name), summary


def _fmt(obj, indent: int = 2) -> str:
    import json

    def conv(o):
        if isinstance(o, dict):
            return {str(k): conv(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [conv(v) for v in o]
        if isinstance(o, (np.floating, float)):
            return float(f"{float(o):.6g}")
        if isinstance(o, (np.integer,)):
            return int(o)
        if isinstance(o, np.bool_):
            return bool(o)
        return o

    return json.dumps(conv(obj), indent=indent)


def main(argv: Sequence[str] | None = None) -> int:
    """``mdep figures --out DIR [--only N] [--quiet]``: write the PNGs and print the numbers behind them."""
    from mdep_env.cli_errors import ArgumentParser, bounded_int

    p = ArgumentParser(
        prog="mdep figures", description="Regenerate the seed paper's figures 1-6 as PNGs."
    )
    p.add_argument("--out", default="figures", help="output folder (default %(default)s)")
    p.add_argument("--only", type=bounded_int(min(FIGURES), max(FIGURES)), help="draw only figure N")
    p.add_argument("--quiet", action="store_true", help="do not print the numbers behind the figures")
    a = p.parse_args(list(argv) if argv is not None else None)
    from tqdm import tqdm

    which = [a.only] if a.only else sorted(FIGURES)
    total = sum(FIGURES[n][2] for n in which)
    t0 = time.perf_counter()
    written, summaries = [], {}
    # a bar on a terminal; in a log (stderr not a terminal) one plain line per figure instead of carriage returns
    terminal = sys.stderr.isatty()
    with tqdm(total=total, desc="mdep figures", unit="run", file=sys.stderr, dynamic_ncols=True,
              disable=not terminal) as bar:
        for n in which:
            bar.set_postfix_str(f"figure {n}")
            start = bar.n
            path, summary = draw_figure(n, a.out, progress=bar.update)
            done = bar.n - start
            if done < FIGURES[n][2]:
                bar.update(FIGURES[n][2] - done)
            written.append(path)
            summaries[f"figure {n}"] = summary
            if not terminal:
                print(f"mdep figures: figure {n} drawn ({len(written)}/{len(which)}, "
                      f"{time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    for path in written:
        print(f"wrote {path}")
    if not a.quiet:
        print(_fmt(summaries))
    print(f"total wall time {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    from mdep_env.cli_errors import run_command

    raise SystemExit(run_command(main, "mdep figures"))
