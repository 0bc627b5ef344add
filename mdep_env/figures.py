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
tests check those, not pixels) and a ``draw_*`` function; :func:`robustness_data`
gives the numbers of the 5 % reflectance claim (no figure). The sweeps use
``solver.rtol = 1e-8`` (Delta v to ~1.5e-8 relative on the seed protocol).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from mdep_env.core.constants import C_M_S
from mdep_env.core.mirrors import Mirror, scaled_reflectance
from mdep_env.physics import closed_form as cf
from mdep_env.physics.cavity import Simulator, ground_mirror, sail_mirror, simulate
from mdep_env.physics.diffraction import beam_radius_m, capture_gaussian, f_kulkarni, f_optimal
from mdep_env.safe_io import write_bytes_atomic
from mdep_env.scenario import Scenario, load_scenario

__all__ = [
    "CONVENTIONS",
    "FIGURES",
    "diffraction_data",
    "spectra_data",
    "photon_conservation",
    "p_over_pinst_data",
    "reflectance_data",
    "cutoff_data",
    "merit_data",
    "robustness_data",
    "q0_independence",
    "draw_figure",
    "main",
]

CONVENTIONS: tuple[str, ...] = ("seed", "einstein")
RTOL = 1e-8
DPI = 100
SPECTRA_Q0_OVER_LREL: tuple[float, ...] = (5e-4, 5e-7)
SPECTRA_T_FINAL_TREL = 1.0
POWER_LEVELS: tuple[float, ...] = (0.75, 0.5, 0.25)
PINST_REFLECTANCES: tuple[float, ...] = (0.5, 0.9, 0.99)
CUTOFFS = np.round(np.arange(0.30, 1.0001, 0.025), 3)
CUTOFF_T_FINAL_S = 2000.0
LIMIT_K = 1000.0
MERIT_POWERS_W = np.geomspace(5e9, 5e10, 9)
MERIT_ETAS = np.linspace(0.0, 1.0, 9)
SAIL_DESIGNS: tuple[str, ...] = ("M_S1", "M_S2", "M_S3")
MERIT_GROUND = "M_DE"
SAMPLES = (
    400  # extra stops per launch of figures 2 and 3, geometric in t (the solver's own nodes are kept too)
)

_LS = {"seed": "-", "einstein": "--"}
_Q0_COLOR = {5e-4: "C0", 5e-7: "C3"}

Progress = Callable[[int], object] | None


def _tick(progress: Progress, n: int = 1) -> None:
    if progress is not None:
        progress(n)


def _ideal(r: float = 1.0) -> dict[str, object]:
    """Frequency-independent round-trip reflectance r: perfect sail, M_DE r, b = 1, no diffraction."""
    return {
        "sail.mirror": "perfect",
        "ground_mirror.mirror": "constant",
        "ground_mirror.reflectance": float(r),
        "ground_mirror.fill_factor": 1.0,
        "model.diffraction": "none",
        "solver.rtol": RTOL,
    }


def _ideal_launch(r: float, convention: str, q0_over_lrel: float, t_final_trel: float, rtol: float) -> Scenario:
    """The ideal-reflector launch of figures 2 and 3, in relativistic units of the seed's sail."""
    s0 = _seed_scale()
    return load_scenario("seed", {
        **_ideal(r),
        "solver.rtol": rtol,
        "model.convention": convention,
        "launch.q0_m": q0_over_lrel * s0.l_rel_m,
        "launch.t_final_s": t_final_trel * s0.t_rel_s,
    })


def _seed_scale() -> Scenario:
    return load_scenario("seed")


def _sampled_run(s: Scenario, record: str, samples: int):
    """One launch with extra stops at ``samples`` geometric times from 5 % of the first round trip to t_F.

    The result keeps every solver node plus the stops (control intervals with
    unchanged controls: the same solution to the tolerance, tests/physics), so
    curves on a logarithmic time axis are resolved from the first reflection on.
    """
    sim = Simulator(s, record=record)
    t_f = s.launch.t_final_s
    t_a = min(0.1 * s.launch.q0_m / C_M_S, 0.5 * t_f)
    for t in np.geomspace(t_a, t_f, max(int(samples), 2)):
        sim.advance_to(float(t))
    return sim.result()


# =============================================================== figure 1
def diffraction_data(
    points: int = 400, x_min: float = 1e-2, x_max: float = 1e2, dde_over_ds: float = 100.0
) -> dict[str, object]:
    """Capture fractions against x = q / q_D, q_D = d_S d_DE w_L / (4 phi c) (F = 1 - e^-1/2 at x = 1).

    Returns arrays ``x``, ``optimal`` (the seed's F_up = F_down), ``kulkarni``
    (min{(L0/q)^2, 1}), ``kulkarni_gaussian`` (its Gaussian rescaling
    1 - exp(-(L0/q)^2), same far field, smooth near field), ``unfocused_down``
    (a flat sail of diameter d_S, i.e. an unfocused emitter, caught by M_DE of
    diameter d_DE = ``dde_over_ds`` d_S) and ``unfocused_up`` (the array
    unfocused, caught by the sail), all on the seed's sail (d_S = 2.06 m), phi
    and lambda_0; and scalars: ``l0_over_qd``, the far-field ratio Kulkarni /
    Gaussian, the seed's q_D in metres, and F at the seed caption's
    q_D' = sqrt(2) pi phi d_DE d_S / lambda_0 (model.md section 4 note).
    """
    s = _seed_scale()
    d_s, phi, wl = s.sail_diameter_m, s.laser.truncation_phi, s.omega_L_rad_s
    d_de_seed = s.laser.array_diameter_m
    x = np.geomspace(x_min, x_max, points)

    def q_d(d_de: float) -> float:
        return d_s * d_de * wl / (4.0 * phi * C_M_S)

    qd = q_d(d_de_seed)
    opt = np.array([f_optimal(xi * qd, wl, d_s, d_de_seed, phi) for xi in x])
    kul = np.array([f_kulkarni(xi * qd, wl, d_s, d_de_seed) for xi in x])
    l0 = d_de_seed * d_s * wl / (4.0 * math.pi * 1.22 * C_M_S)
    kul_g = -np.expm1(-((l0 / (x * qd)) ** 2))
    d_de = dde_over_ds * d_s
    qd_u = q_d(d_de)
    down = np.array([capture_gaussian(d_de, beam_radius_m(xi * qd_u, wl, d_s, phi, math.inf)) for xi in x])
    up = np.array([capture_gaussian(d_s, beam_radius_m(xi * qd_u, wl, d_de, phi, math.inf)) for xi in x])
    q_caption = math.sqrt(2.0) * math.pi * phi * d_de_seed * d_s / s.laser.wavelength_m
    return {
        "x": x,
        "optimal": opt,
        "kulkarni": kul,
        "kulkarni_gaussian": kul_g,
        "unfocused_down": down,
        "unfocused_up": up,
        "l0_over_qd": l0 / qd,
        "far_field_ratio_kulkarni_over_gaussian": 2.0 * (l0 / qd) ** 2,
        "q_d_seed_m": qd,
        "q0_over_qd_seed": s.launch.q0_m / qd,
        "F_at_caption_qd": float(f_optimal(q_caption, wl, d_s, d_de_seed, phi)),
        "unfocused_up_near_field": float(-math.expm1(-0.5 * (2.0 * phi * d_s / d_de) ** 2)),
        "max_rel_gap_down_vs_optimal_x_ge_0.1": float(np.max(np.abs(down[x >= 0.1] / opt[x >= 0.1] - 1.0))),
        "dde_over_ds": dde_over_ds,
    }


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
def spectra_data(
    q0_over_lrel: Sequence[float] = SPECTRA_Q0_OVER_LREL,
    t_final_trel: float = SPECTRA_T_FINAL_TREL,
    conventions: Sequence[str] = CONVENTIONS,
    rtol: float = RTOL,
    samples: int = SAMPLES,
    progress: Progress = None,
) -> dict[tuple[str, float], dict[str, object]]:
    """Ideal reflectors (R_S = 1, r_DE = 1, b = 1, no cut-off, no diffraction), seed protocol mass and P0.

    For each (convention, q0 / l_rel): arrays ``t_trel``, ``q_lrel``, ``beta``,
    ``p_rel`` (P_i / P0, nodes x components), ``w_sail_rel`` (w'_i / w_L),
    ``w_lab_rel`` (w_i / w_L = w'_i / (sqrt(D) w_L)), ``arrival_trel`` (first node
    of components 1..3), ``delta_v_over_c``, and :func:`photon_conservation`.
    """
    out: dict[tuple[str, float], dict[str, object]] = {}
    for conv in conventions:
        for q0 in q0_over_lrel:
            r = _sampled_run(_ideal_launch(1.0, conv, q0, t_final_trel, rtol), "spectrum", samples)
            s = r.scenario
            p = r.spectrum_power_W / s.laser.power_W
            ws = r.spectrum_omega_sail_rad_s / s.omega_L_rad_s
            sqd = np.sqrt((1.0 - r.beta) / (1.0 + r.beta))
            wlab = ws / sqd[:, None]
            t = r.t_s / s.t_rel_s
            arrivals = []
            for j in (1, 2, 3):
                alive = np.nonzero(p[:, j] > 0)[0] if p.shape[1] > j else []
                # the solver stops on every front and records the left limit there: the node
                # before the first one with P_j > 0 is the arrival t_j itself
                arrivals.append(float(t[max(alive[0] - 1, 0)]) if len(alive) else math.nan)
            run = {
                "t_trel": t,
                "q_lrel": r.q_m / s.l_rel_m,
                "beta": r.beta,
                "p_rel": p,
                "w_sail_rel": ws,
                "w_lab_rel": wlab,
                "sqrt_d": sqd,
                "arrival_trel": arrivals,
                "delta_v_over_c": r.delta_v_over_c,
                "components_created": r.final.components_created,
                "k": s.k,
                "q0_over_lrel": q0,
                "convention": conv,
                "t_final_trel": t_final_trel,
            }
            run.update(photon_conservation(run))
            out[(conv, q0)] = run
            _tick(progress)
    return out


def _power_line(p: np.ndarray, w: np.ndarray, level: float) -> np.ndarray:
    """Frequency (same units as w) where P_i / P0 crosses ``level`` at each node.

    Interpolated between neighbouring components linearly in log P - log w
    (exact for either convention's law P_i / P0 = (w_i / w_L)^k).
    """
    res = np.full(p.shape[0], np.nan)
    for n in range(p.shape[0]):
        m = p[n] > 0
        pn, wn = p[n, m], w[n, m]
        if pn.size >= 2 and pn.min() < level < pn.max():
            o = np.argsort(pn)
            res[n] = math.exp(np.interp(math.log(level), np.log(pn[o]), np.log(wn[o])))
    return res


def photon_conservation(
    run: Mapping[str, object], levels: Sequence[float] = POWER_LEVELS, visible: float = 1e-3
) -> dict[str, object]:
    """How P_i / P0 relates to w_i / w_L in one spectra run.

    Returns ``max_dev_linear`` = max |(P_i/P0) / (w_i/w_L) - 1| over every live
    component at every node (the seed's claim, exact for k = 1), the same for
    ``max_dev_power_k`` with (w_i/w_L)^k (exact law of either convention), both
    also restricted to components with P_i/P0 >= ``visible``; and for each
    power level L the lab-frequency fraction at which the interpolated
    P_i/P0 = L line lies (``line_freq_fraction[L]``: median and max deviation
    from L over the nodes where the line exists).
    """
    p, wl = run["p_rel"], run["w_lab_rel"]
    k = run["k"]
    m = p > 0
    vis = p >= visible
    lin = np.abs(p[m] / wl[m] - 1.0)
    pk = np.abs(p[m] / wl[m] ** k - 1.0)
    lines = {}
    for lev in levels:
        f = _power_line(p, wl, lev)
        f = f[np.isfinite(f)]
        lines[lev] = {
            "median": float(np.median(f)) if f.size else math.nan,
            "max_abs_dev_from_level": float(np.max(np.abs(f - lev))) if f.size else math.nan,
            "nodes": int(f.size),
        }
    return {
        "max_dev_linear": float(lin.max()),
        "max_dev_linear_visible": float(np.abs(p[vis] / wl[vis] - 1.0).max()),
        "max_dev_power_k": float(pk.max()),
        "max_dev_power_k_visible": float(np.abs(p[vis] / wl[vis] ** k - 1.0).max()),
        "line_freq_fraction": lines,
    }


def q0_independence(spectra: Mapping[tuple[str, float], Mapping[str, object]]) -> dict[str, dict[str, float]]:
    """Relative difference of beta(t) between the two q0 of the spectra runs, per convention (t in t_rel).

    ``final_rel_diff``: Delta v(second q0) / Delta v(first q0) - 1 at t_F;
    ``max_rel_diff_t_ge_0.1``: the largest |beta_2 / beta_1 - 1| for 0.1 t_rel <= t <= t_F
    (earlier the larger q0 has had only a few reflections).
    """
    out = {}
    convs = sorted({c for c, _ in spectra})
    for conv in convs:
        runs = [spectra[k] for k in spectra if k[0] == conv]
        if len(runs) < 2:
            continue
        a, b = runs[0], runs[1]
        tt = np.geomspace(max(a["t_trel"][0], b["t_trel"][0], 0.1), min(a["t_trel"][-1], b["t_trel"][-1]), 50)
        ba = np.interp(tt, a["t_trel"], a["beta"])
        bb = np.interp(tt, b["t_trel"], b["beta"])
        out[conv] = {
            "final_rel_diff": float(b["delta_v_over_c"] / a["delta_v_over_c"] - 1.0),
            "max_rel_diff_t_ge_0.1": float(np.max(np.abs(bb / ba - 1.0))),
            "dv_" + f"{a['q0_over_lrel']:g}": float(a["delta_v_over_c"]),
            "dv_" + f"{b['q0_over_lrel']:g}": float(b["delta_v_over_c"]),
        }
    return out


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
                line = _power_line(p, w, lev)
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
def p_over_pinst_data(
    reflectances: Sequence[float] = PINST_REFLECTANCES,
    q0_over_lrel: Sequence[float] = SPECTRA_Q0_OVER_LREL,
    t_final_trel: float = 1.0,
    conventions: Sequence[str] = CONVENTIONS,
    rtol: float = RTOL,
    samples: int = SAMPLES,
    progress: Progress = None,
) -> dict[str, object]:
    """P / P_inst and beta(t) of the delay model for frequency-independent round-trip reflectance r.

    Perfect sail, M_DE constant r, b = 1, no diffraction, Doppler on in the
    recursion; P_inst = P0 / (1 - r) (:func:`closed_form.instantaneous_power_W`).
    ``runs[(conv, q0, r)]`` holds ``t_trel``, ``p_over_pinst`` (every solver
    node), ``beta``, ``beta_inst_closed`` (closed form at the same t),
    ``beta_inst_numeric`` (DOP853 reference ODE), and scalars ``max_p_over_pinst``,
    ``t_max_trel``, ``beta_final``, ``beta_inst_final``. ``max_closed_vs_numeric``
    is the largest |closed - numeric| over every run.
    """
    runs = {}
    worst = 0.0
    for conv in conventions:
        for q0 in q0_over_lrel:
            for r_rt in reflectances:
                res = _sampled_run(_ideal_launch(r_rt, conv, q0, t_final_trel, rtol), "nodes", samples)
                s = res.scenario
                p_inst = cf.instantaneous_power_W(s.laser.power_W, r_rt)
                x = res.power_W / p_inst
                b_cl = np.asarray(
                    cf.instantaneous_beta_of_time(res.t_s, s.laser.power_W, r_rt, s.total_mass_kg)
                )
                ref = cf.reference_ode_trajectory(
                    res.t_s, power_W=p_inst, mass_kg=s.total_mass_kg, q0_m=s.launch.q0_m, rtol=1e-12
                )
                worst = max(worst, float(np.max(np.abs(ref.beta - b_cl))))
                i = int(np.argmax(x))
                runs[(conv, q0, r_rt)] = {
                    "t_trel": res.t_s / s.t_rel_s,
                    "p_over_pinst": x,
                    "beta": res.beta,
                    "beta_inst_closed": b_cl,
                    "beta_inst_numeric": ref.beta,
                    "max_p_over_pinst": float(x.max()),
                    "t_max_trel": float(res.t_s[i] / s.t_rel_s),
                    "final_p_over_pinst": float(x[-1]),
                    "beta_final": float(res.beta[-1]),
                    "beta_inst_final": float(b_cl[-1]),
                    "nodes": int(x.size),
                }
                _tick(progress)
    return {"runs": runs, "max_closed_vs_numeric": worst, "t_final_trel": t_final_trel}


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
def reflectance_data(
    designs: Sequence[str] = (*SAIL_DESIGNS, "M_DE"),
    points: int = 1601,
    w_min: float = 0.3,
    w_max: float = 1.1,
) -> dict[str, object]:
    """R(w) / w_L of the designs and, per design, R at w_L, mean R over [w_L/2, w_L], surface density."""
    from mdep_env.optics.stacks import OMEGA_L_RAD_S, load_design

    x = np.linspace(w_min, w_max, points)
    band = (x >= 0.5) & (x <= 1.0)
    out: dict[str, object] = {"x": x, "designs": {}}
    for name in designs:
        d = load_design(name)
        r = d.spectrum_omega(x * OMEGA_L_RAD_S).R
        r_l = float(d.spectrum_omega(np.array([OMEGA_L_RAD_S])).R[0])
        out["designs"][name] = {
            "R": r,
            "R_at_wL": r_l,
            "mean_R_band": float(np.mean(r[band])),
            "min_R_band": float(np.min(r[band])),
            "surface_density_g_m2": 1e3 * d.surface_density_kg_m2(),
        }
    return out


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
def cutoff_data(
    cutoffs: Sequence[float] = CUTOFFS,
    q0_over_lrel: Sequence[float] = SPECTRA_Q0_OVER_LREL,
    t_final_s: float = CUTOFF_T_FINAL_S,
    conventions: Sequence[str] = CONVENTIONS,
    variant: str = "nominal",
    safe_bisection: int = 12,
    progress: Progress = None,
) -> dict[str, object]:
    """The seed's cut-off study (:func:`mdep_env.studies.cutoff.study`) for both conventions and both q0.

    ``runs[(conv, q0)]``: ``cutoff_ratio``, ``delta_v_over_c``, ``peak_T_K``;
    scalars ``dv_ratio_0.5`` (Delta v at w_c = w_L/2 over Delta v at the lowest
    cut-off), ``T_at_0.5``, ``dv_saturation_rel`` (Delta v(lowest)/Delta v(next
    lowest) - 1), and ``safe_cutoff``: the lowest w_c / w_L whose peak T stays
    below 1000 K (bisection to 2^-``safe_bisection`` of the grid step;
    the lowest grid cut-off if all are safe), with its Delta v ratio and T.
    """
    from mdep_env.studies.cutoff import study

    wc = np.asarray(cutoffs, float)
    runs = {}
    for conv in conventions:
        for q0 in q0_over_lrel:
            res = study(wc, q0, t_final_s, variant, convention=conv)
            _tick(progress, len(wc))
            dv, tk = res["delta_v_over_c"], res["peak_T_K"]
            i5 = int(np.argmin(np.abs(wc - 0.5)))
            run = {
                "cutoff_ratio": wc,
                "delta_v_over_c": dv,
                "peak_T_K": tk,
                "dv_ratio_0.5": float(dv[i5] / dv[0]),
                "T_at_0.5": float(tk[i5]),
                "dv_saturation_rel": float(dv[0] / dv[1] - 1.0),
            }
            safe = tk < LIMIT_K
            if safe[0]:
                run.update(safe_cutoff=float(wc[0]), safe_dv_ratio=1.0, safe_T_K=float(tk[0]), all_safe=True)
            elif not safe.any():
                run.update(safe_cutoff=math.nan, safe_dv_ratio=math.nan, safe_T_K=math.nan, all_safe=False)
            else:
                j = int(np.argmax(safe))
                lo, hi, t_hi, dv_hi = wc[j - 1], wc[j], tk[j], dv[j]
                for _ in range(safe_bisection):
                    mid = 0.5 * (lo + hi)
                    m = study(np.array([mid]), q0, t_final_s, variant, convention=conv)
                    _tick(progress)
                    if m["peak_T_K"][0] < LIMIT_K:
                        hi, t_hi, dv_hi = mid, float(m["peak_T_K"][0]), float(m["delta_v_over_c"][0])
                    else:
                        lo = mid
                run.update(
                    safe_cutoff=float(hi),
                    safe_dv_ratio=float(dv_hi / dv[0]),
                    safe_T_K=float(t_hi),
                    all_safe=False,
                )
            runs[(conv, q0)] = run
    return {"runs": runs, "t_final_s": t_final_s, "variant": variant}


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
def _nr_dep(s: Scenario) -> float:
    p = cf.LaunchProtocol(
        sail_mass_kg=s.sail.mass_kg,
        areal_density_kg_m2=s.sail.areal_density_kg_m2,
        payload_ratio=s.sail.payload_ratio,
        power_W=s.laser.power_W,
        emitter_diameter_m=s.laser.array_diameter_m,
        wavelength_m=s.laser.wavelength_m,
        q0_m=s.launch.q0_m,
        t_final_s=s.launch.t_final_s,
        phi=s.laser.truncation_phi,
    )
    return cf.nonrelativistic_dep_delta_v(p) / C_M_S


def _merit_models(ground: str) -> dict[str, dict[str, object]]:
    m = {f"MDEP {d}": {"sail.mirror": d, "ground_mirror.mirror": ground} for d in SAIL_DESIGNS}
    m["MDEP ideal"] = {"sail.mirror": "perfect", "ground_mirror.mirror": "highpass"}
    return m


def merit_data(
    powers_W: Sequence[float] = MERIT_POWERS_W,
    etas: Sequence[float] = MERIT_ETAS,
    conventions: Sequence[str] = CONVENTIONS,
    ground: str = MERIT_GROUND,
    rtol: float = RTOL,
    progress: Progress = None,
) -> dict[str, object]:
    """Delta v / c after t_F = 500 s on the seed protocol (b = 0.9, w_c = w_L/2, Gaussian optimal focus).

    Models: ``"MDEP M_S1"``..``"MDEP M_S3"`` (that sail design, ground mirror
    ``ground``, default the designed M_DE), ``"MDEP ideal"`` (R_S = 1, ideal
    high-pass M_DE: the seed scenario), ``"DEP"`` (single reflection, R_S = 1,
    relativistic, from the simulator) and ``"NR DEP"`` (nonrelativistic DEP
    with the same diffraction, :func:`closed_form.nonrelativistic_dep_delta_v`).
    The sail mass and areal density are the seed's (10 g, 3 g/m^2) for every
    design: only the reflectance changes. Returns ``power[conv][model]`` (vs
    ``powers_W``, eta = 0) and ``eta[conv][model]`` (vs ``etas``, P0 = 50 GW);
    DEP and NR DEP are convention-independent (stored under each convention).
    """
    models = _merit_models(ground)
    out: dict[str, object] = {
        "powers_W": np.asarray(powers_W, float),
        "etas": np.asarray(etas, float),
        "ground": ground,
        "power": {},
        "eta": {},
    }
    dep_cache: dict[tuple[str, float], tuple[float, float]] = {}
    for sweep, values, key in (("power", powers_W, "laser.power_W"), ("eta", etas, "sail.payload_ratio")):
        base = {"laser.power_W": 5e10, "sail.payload_ratio": 0.0, "solver.rtol": rtol}
        for conv in conventions:
            res = {name: [] for name in (*models, "DEP", "NR DEP")}
            for v in values:
                ov = {**base, key: float(v), "model.convention": conv}
                for name, mov in models.items():
                    res[name].append(simulate("seed", {**ov, **mov}, record=None).delta_v_over_c)
                    _tick(progress)
                ck = (sweep, float(v))
                if ck not in dep_cache:
                    dep = simulate("seed", {**ov, "ground_mirror.mirror": "none"}, record=None).delta_v_over_c
                    dep_cache[ck] = (dep, _nr_dep(load_scenario("seed", ov)))
                    _tick(progress)
                res["DEP"].append(dep_cache[ck][0])
                res["NR DEP"].append(dep_cache[ck][1])
            out[sweep][conv] = {k: np.array(x) for k, x in res.items()}
    return out


def merit_claims(data: Mapping[str, object]) -> dict[str, dict[str, object]]:
    """Numbers of the claims read off figure 6, per convention.

    ``ordering_holds``: M_S1 and M_S2 beat M_S3 at every P0 and eta;
    ``min_margin_rel``: the smallest min(dv_S1, dv_S2)/dv_S3 - 1 over both sweeps;
    ``gain_low``, ``gain_high``: Delta v / Delta v_DEP at the lowest and highest
    P0 per model; ``gain_decreasing``: the gain falls monotonically with P0.
    """
    out = {}
    for conv, res in data["power"].items():
        eta = data["eta"][conv]
        margins = [np.minimum(r["MDEP M_S1"], r["MDEP M_S2"]) / r["MDEP M_S3"] - 1.0 for r in (res, eta)]
        mm = float(min(m.min() for m in margins))
        gains = {}
        for name in res:
            if name == "DEP":
                continue
            g = res[name] / res["DEP"]
            gains[name] = {
                "gain_low": float(g[0]),
                "gain_high": float(g[-1]),
                "gain_decreasing": bool(np.all(np.diff(g) < 0)),
            }
        out[conv] = {
            "ordering_holds": mm > 0,
            "min_margin_rel": mm,
            "dv_50GW": {k: float(v[-1]) for k, v in res.items()},
            "dv_5GW": {k: float(v[0]) for k, v in res.items()},
            "best_design_50GW": max(SAIL_DESIGNS, key=lambda d: res[f"MDEP {d}"][-1]),
            "best_design_5GW": max(SAIL_DESIGNS, key=lambda d: res[f"MDEP {d}"][0]),
            "gains": gains,
        }
    return out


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


# =============================================================== robustness
def _scaled_sail(s: Scenario, factor: float) -> Mirror:
    """The scenario's sail with its reflectance times ``factor`` (R capped at 1 - A, as the env and the study do)."""
    return scaled_reflectance(sail_mirror(s), factor, name=f"{s.sail.mirror}x{factor:g}")


def robustness_data(
    factor: float = 0.95,
    designs: Sequence[str] = SAIL_DESIGNS,
    ground: str = MERIT_GROUND,
    conventions: Sequence[str] = CONVENTIONS,
    rtol: float = RTOL,
    progress: Progress = None,
) -> dict[str, dict[str, dict[str, float]]]:
    """Delta v change on the seed protocol when every mirror's reflectance is multiplied by ``factor``.

    Sail R(w) -> factor R(w) (the lost part is transmitted; A unchanged), M_DE
    R_DE -> factor R_DE (fill factor b -> factor b). For each convention and
    design (plus ``"ideal"``: perfect sail, ideal high-pass): ``dv``,
    ``dv_scaled``, ``rel_change`` (all mirrors), ``rel_change_sail``,
    ``rel_change_ground`` (one mirror at a time).
    """
    out: dict[str, dict[str, dict[str, float]]] = {}
    for conv in conventions:
        out[conv] = {}
        for name in (*designs, "ideal"):
            ov = {"solver.rtol": rtol, "model.convention": conv}
            ov.update(
                {"sail.mirror": "perfect", "ground_mirror.mirror": "highpass"}
                if name == "ideal"
                else {"sail.mirror": name, "ground_mirror.mirror": ground}
            )
            s = load_scenario("seed", ov)
            g, b, design = ground_mirror(s)
            sail = _scaled_sail(s, factor)
            dv = Simulator(s, record=None).run().delta_v_over_c
            both = Simulator(s, record=None, sail=sail, ground=(g, b * factor, design)).run().delta_v_over_c
            only_s = Simulator(s, record=None, sail=sail).run().delta_v_over_c
            only_g = Simulator(s, record=None, ground=(g, b * factor, design)).run().delta_v_over_c
            _tick(progress, 4)
            out[conv][name] = {
                "dv": dv,
                "dv_scaled": both,
                "rel_change": both / dv - 1.0,
                "rel_change_sail": only_s / dv - 1.0,
                "rel_change_ground": only_g / dv - 1.0,
            }
    return out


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
