"""The numbers behind the seed paper's six figures (issue 7), computed with the simulator; no drawing.

:mod:`mdep_env.figures` (``mdep figures``) draws them. Each figure has a ``*_data`` function here
returning the arrays and scalars behind it (the tests check those, not pixels): :func:`diffraction_data`
(figure 1), :func:`spectra_data` with :func:`photon_conservation` and :func:`q0_independence` (2),
:func:`p_over_pinst_data` (3), :func:`reflectance_data` (4), :func:`cutoff_data` (5), :func:`merit_data`
with :func:`merit_claims` (6); :func:`robustness_data` gives the numbers of the 5 % reflectance claim (no
figure). Parameters from model.md section 8; the sweeps use ``solver.rtol = 1e-8`` (Delta v to ~1.5e-8
relative on the seed protocol). Every run is drawn for the paper's power law (convention ``"seed"``, one
factor D per reflection) and, where it differs, for the energy-conserving ``"einstein"`` law (D^2).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from mdep_env.core.constants import C_M_S
from mdep_env.physics import closed_form as cf
from mdep_env.physics.cavity import Simulator, simulate
from mdep_env.physics.diffraction import beam_radius_m, capture_gaussian, f_kulkarni, f_optimal
from mdep_env.scenario import Scenario, load_scenario
from mdep_env.studies.robustness import robustness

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
    "power_line",
    "Progress",
    "q0_independence",
    "reflectance_data",
    "robustness_data",
    "spectra_data",
]

CONVENTIONS: tuple[str, ...] = ("seed", "einstein")
RTOL = 1e-8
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


def power_line(p: np.ndarray, w: np.ndarray, level: float) -> np.ndarray:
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
        f = power_line(p, wl, lev)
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


# =============================================================== robustness
def robustness_data(
    factor: float = 0.95,
    designs: Sequence[str] = SAIL_DESIGNS,
    ground: str = MERIT_GROUND,
    conventions: Sequence[str] = CONVENTIONS,
    rtol: float = RTOL,
    progress: Progress = None,
) -> dict[str, dict[str, dict[str, float]]]:
    """Delta v change on the seed protocol when every mirror's reflectance is multiplied by ``factor``.

    The numbers of :func:`mdep_env.studies.robustness.robustness` (the one home of the study: sail
    R(w) -> factor R(w), the lost part transmitted, A unchanged; M_DE's R_DE -> factor R_DE) for each
    convention and design (plus ``"ideal"``: perfect sail, ideal high-pass): ``dv``, ``dv_scaled``,
    ``rel_change`` (all mirrors), ``rel_change_sail``, ``rel_change_ground`` (one mirror at a time).
    """
    out: dict[str, dict[str, dict[str, float]]] = {}
    for conv in conventions:
        out[conv] = {}
        for name in (*designs, "ideal"):
            sail, mirror = ("perfect", "highpass") if name == "ideal" else (name, ground)
            r = robustness(sail, factor, conv, mirror, rtol)
            _tick(progress, 4)
            out[conv][name] = {
                "dv": r["nominal"],
                "dv_scaled": r["both"],
                "rel_change": r["both"] / r["nominal"] - 1.0,
                "rel_change_sail": r["sail"] / r["nominal"] - 1.0,
                "rel_change_ground": r["ground"] / r["nominal"] - 1.0,
            }
    return out
