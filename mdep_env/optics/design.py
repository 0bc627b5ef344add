"""Design of the ground mirror M_DE by differential evolution (``mdep design-mirror``).

M_DE (model.md section 5): 30 layers of TiO2 / SiO2 (TiO2 first, facing the
cavity), in 3 aperiodic stacks of 10, freestanding in vacuum at normal
incidence, with high reflectance from lambda_0 = 1064 nm to 2 lambda_0 and
high transmittance beyond 2 lambda_0 (so light Doppler-shifted below
omega_L / 2 leaves the cavity). The fill factor b is applied in the
simulator, not here.

Merit (minimised)::

    f = <1 - R>_band / 0.01  +  <max(0, R_floor - R)>_band / 0.01
        +  W * max(0, <1 - T>_pass - (1 - T_min)) / 0.1

with ``<>_band`` the mean over ``band_points`` wavelengths uniform in
[lambda_0, 2 lambda_0] and ``<>_pass`` over ``pass_points`` uniform in
[2.2 lambda_0, 5 um]: maximise the band reflectance while the pass-band
transmittance stays above ``T_min`` (0.91 by default, a margin over the 0.9
bar); the ``R_floor`` term (0.9) punishes narrow in-band dips, which cost the
mean little but would let a Doppler-sweeping component leak out. Each stack s
of 10 layers searches thicknesses within
[0.4, 1.6] x quarter-wave at its own design wavelength (1.25, 1.6, 2.0 um by
default), so the three stacks are aperiodic sub-mirrors for three parts of
the band. The search is scipy's ``differential_evolution`` (seeded,
vectorised over the population, deterministic for a given seed and
settings), followed by an L-BFGS-B polish with central-difference gradients
evaluated as one batch. Figures of merit are then computed on fine grids
(:func:`figures_of_merit`) and written into the YAML's metadata.

``python -m mdep_env.optics.design --seed 0 --out configs/mirrors/M_DE.yaml``
reproduces the shipped design.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize import differential_evolution, minimize

from mdep_env.optics.materials import get_material
from mdep_env.optics.multilayer import rt_vacuum_batch
from mdep_env.optics.stacks import LAMBDA_L_NM, Layer, StackDesign, wavelength_nm_to_omega

__all__ = ["GroundMirrorProblem", "DesignResult", "figures_of_merit", "optimise_ground_mirror", "main"]

# command-line bounds: 800 generations of popsize 10 take ~3 min, so these allow ~a day at most
MAX_GENERATIONS = 100_000
MAX_POPSIZE = 200
MAX_LAYERS_PER_STACK = 100


@dataclass(frozen=True)
class GroundMirrorProblem:
    """Specification of the M_DE design problem.

    Attributes
    ----------
    lambda0_nm : float
        Laser wavelength lambda_0, nm; the reflection band is [lambda_0, 2 lambda_0].
    high, low : str
        Materials of the alternating layers (layer 0 is ``high``).
    stack_design_nm : tuple of float
        Design wavelength (nm) of each sub-stack; its length is the number of stacks.
    layers_per_stack : int
        Layers per sub-stack (even, >= 2).
    bound_factors : (float, float)
        Each thickness lies in these multiples of the quarter-wave thickness of its stack.
    pass_min_over_lambda0, pass_max_nm : float
        The transmission band [pass_min_over_lambda0 lambda_0, pass_max_nm].
    band_points, pass_points : int
        Wavelength samples of the merit in each band.
    t_min : float
        Pass-band mean transmittance below which the merit is penalised.
    t_weight : float
        Weight W of that penalty.
    r_floor : float
        In-band reflectance below which dips are penalised.
    """

    lambda0_nm: float = LAMBDA_L_NM
    high: str = "TiO2"
    low: str = "SiO2"
    stack_design_nm: tuple[float, ...] = (1250.0, 1600.0, 2000.0)
    layers_per_stack: int = 10
    bound_factors: tuple[float, float] = (0.4, 1.6)
    pass_min_over_lambda0: float = 2.2
    pass_max_nm: float = 5000.0
    band_points: int = 150
    pass_points: int = 100
    t_min: float = 0.91
    t_weight: float = 10.0
    r_floor: float = 0.9

    def __post_init__(self) -> None:
        if not (self.lambda0_nm > 0):
            raise ValueError(f"lambda0_nm = {self.lambda0_nm}; allowed (0, inf) nm")
        if self.layers_per_stack < 2 or self.layers_per_stack % 2:
            raise ValueError(f"layers_per_stack = {self.layers_per_stack}; allowed an even integer >= 2")
        if not self.stack_design_nm or min(self.stack_design_nm) <= 0:
            raise ValueError("stack_design_nm must hold at least one positive wavelength (nm)")
        lo, hi = self.bound_factors
        if not (0 < lo < hi):
            raise ValueError(f"bound_factors = {self.bound_factors}; allowed 0 < lo < hi")
        if not (
            2.0 < self.pass_min_over_lambda0
            and self.pass_min_over_lambda0 * self.lambda0_nm < self.pass_max_nm
        ):
            raise ValueError(
                f"pass band [{self.pass_min_over_lambda0} lambda0, {self.pass_max_nm} nm] is empty or "
                "overlaps "
                "the reflection band; allowed 2 < pass_min_over_lambda0 and pass_min < pass_max_nm"
            )
        if self.band_points < 2 or self.pass_points < 2:
            raise ValueError("band_points and pass_points must be >= 2")
        if not (0.0 <= self.t_min <= 1.0):
            raise ValueError(f"t_min = {self.t_min}; allowed [0, 1]")
        if not (0.0 <= self.r_floor <= 1.0):
            raise ValueError(f"r_floor = {self.r_floor}; allowed [0, 1]")

    @property
    def n_layers(self) -> int:
        """Total number of layers."""
        return len(self.stack_design_nm) * self.layers_per_stack

    @property
    def materials(self) -> tuple[str, ...]:
        """Material of each layer, front (cavity side) to back."""
        return tuple(self.high if i % 2 == 0 else self.low for i in range(self.n_layers))

    def band_nm(self, points: int | None = None) -> np.ndarray:
        """Wavelengths (nm) of the reflection band [lambda_0, 2 lambda_0]."""
        return np.linspace(self.lambda0_nm, 2.0 * self.lambda0_nm, points or self.band_points)

    def pass_nm(self, points: int | None = None) -> np.ndarray:
        """Wavelengths (nm) of the transmission band."""
        return np.linspace(
            self.pass_min_over_lambda0 * self.lambda0_nm, self.pass_max_nm, points or self.pass_points
        )

    def bounds_nm(self) -> list[tuple[float, float]]:
        """Search bounds (nm) of each thickness."""
        lo_f, hi_f = self.bound_factors
        out = []
        for lam in self.stack_design_nm:
            for i in range(self.layers_per_stack):
                mat = self.high if i % 2 == 0 else self.low
                n = float(get_material(mat).refractive_index(np.array([lam]))[0].real)
                q = lam / (4.0 * n)
                out.append((lo_f * q, hi_f * q))
        return out

    def indices(self, wavelength_nm: np.ndarray) -> np.ndarray:
        """Layer indices at ``wavelength_nm``, shape ``(L, W)``."""
        n_h = get_material(self.high).refractive_index(wavelength_nm)
        n_l = get_material(self.low).refractive_index(wavelength_nm)
        return np.array([n_h if m == self.high else n_l for m in self.materials])

    def merit_function(self) -> Callable[[np.ndarray], np.ndarray]:
        """The merit ``f(d)`` for thicknesses ``d`` of shape ``(L,)`` or ``(P, L)`` (nm)."""
        band = self.band_nm()
        wl = np.concatenate([band, self.pass_nm()])
        n = self.indices(wl)
        nb = band.size
        t_loss_max = 1.0 - self.t_min
        weight = self.t_weight
        r_floor = self.r_floor

        def merit(d: np.ndarray) -> np.ndarray:
            d2 = np.atleast_2d(d)
            r, t = rt_vacuum_batch(n, d2, wl)
            loss_r = np.mean(1.0 - r[:, :nb], axis=1)
            loss_t = np.mean(1.0 - t[:, nb:], axis=1)
            dips = np.mean(np.maximum(0.0, r_floor - r[:, :nb]), axis=1)
            f = loss_r / 0.01 + dips / 0.01 + weight * np.maximum(0.0, loss_t - t_loss_max) / 0.1
            return f if np.ndim(d) == 2 else f[0]

        return merit


@dataclass
class DesignResult:
    """Outcome of :func:`optimise_ground_mirror`."""

    design: StackDesign
    merit: float
    generations: int
    evaluations: int
    seconds: float
    figures: dict[str, float] = field(default_factory=dict)


def figures_of_merit(
    design: StackDesign, lambda0_nm: float = LAMBDA_L_NM, points: int = 4001
) -> dict[str, float]:
    """Band and pass-band figures of a ground-mirror design on fine grids.

    Returns
    -------
    dict
        ``mean_R_band`` (uniform in wavelength over [lambda_0, 2 lambda_0]),
        ``mean_R_band_omega`` (uniform in omega over [omega_L/2, omega_L]),
        ``min_R_band``, ``mean_T_pass`` (uniform in wavelength over
        [2.2 lambda_0, 5 um]), ``min_T_pass``, ``max_A`` (over both bands).
    """
    band = np.linspace(lambda0_nm, 2 * lambda0_nm, points)
    omega = np.linspace(0.5, 1.0, points) * float(wavelength_nm_to_omega(lambda0_nm))
    passb = np.linspace(2.2 * lambda0_nm, 5000.0, points)
    sb = design.spectrum(band)
    so = design.spectrum_omega(omega)
    sp = design.spectrum(passb)
    return {
        "mean_R_band": float(sb.R.mean()),
        "mean_R_band_omega": float(so.R.mean()),
        "min_R_band": float(sb.R.min()),
        "mean_T_pass": float(sp.T.mean()),
        "min_T_pass": float(sp.T.min()),
        "max_A": float(max(sb.A.max(), sp.A.max())),
    }


def _polish(
    merit: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, bounds: list[tuple[float, float]]
) -> np.ndarray:
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    h = 1e-3
    eye = np.eye(x0.size) * h

    def fun_grad(x: np.ndarray) -> tuple[float, np.ndarray]:
        batch = np.vstack([x[None, :], x + eye, x - eye])
        v = merit(np.clip(batch, lo - h, hi + h))
        return float(v[0]), (v[1 : x.size + 1] - v[x.size + 1 :]) / (2 * h)

    res = minimize(fun_grad, x0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": 2000})
    return res.x if res.fun <= fun_grad(x0)[0] else x0


def optimise_ground_mirror(
    seed: int = 0,
    maxiter: int = 800,
    popsize: int = 10,
    problem: GroundMirrorProblem | None = None,
    name: str = "M_DE",
    polish: bool = True,
    progress: Callable[[str], None] | None = None,
) -> DesignResult:
    """Run the seeded differential evolution (then a local polish) for M_DE.

    Parameters
    ----------
    seed : int
        Seed of the optimiser (same seed and settings: same design).
    maxiter : int
        Generations of differential evolution (>= 1).
    popsize : int
        Population size multiplier (scipy's ``popsize``; population = popsize x layers).
    problem : GroundMirrorProblem, optional
        The specification (default: 3 x 10 TiO2/SiO2 layers, model.md's bands).
    name : str
        Name of the resulting design.
    polish : bool
        Run the L-BFGS-B polish after the evolution.
    progress : callable, optional
        Receives a status line every 50 generations.
    """
    if int(maxiter) != maxiter or maxiter < 1:
        raise ValueError(f"maxiter = {maxiter!r}; allowed an integer >= 1")
    if int(popsize) != popsize or popsize < 2:
        raise ValueError(f"popsize = {popsize!r}; allowed an integer >= 2")
    prob = problem or GroundMirrorProblem()
    merit = prob.merit_function()
    bounds = prob.bounds_nm()
    t0 = time.perf_counter()
    generation = [0]

    def callback(intermediate_result) -> None:  # noqa: ANN001 - scipy's OptimizeResult
        generation[0] += 1
        if progress is not None and generation[0] % 50 == 0:
            progress(
                f"generation {generation[0]:5d}  merit {intermediate_result.fun:.5f}  "
                f"{time.perf_counter() - t0:6.1f} s"
            )

    res = differential_evolution(
        lambda x: merit(x.T) if x.ndim == 2 else merit(x),
        bounds,
        seed=int(seed),
        maxiter=int(maxiter),
        popsize=int(popsize),
        tol=0.0,
        mutation=(0.5, 1.0),
        recombination=0.9,
        init="sobol",
        polish=False,
        vectorized=True,
        updating="deferred",
        callback=callback,
    )
    x = np.asarray(res.x, float)
    if polish:
        x = _polish(merit, x, bounds)
    x = np.round(x, 2)
    layers = tuple(Layer(m, float(t)) for m, t in zip(prob.materials, x, strict=True))
    design = StackDesign(name, layers)
    figures = figures_of_merit(design, prob.lambda0_nm)
    seconds = time.perf_counter() - t0
    meta = {
        "optimiser": "scipy.optimize.differential_evolution (best1bin, sobol init, mutation (0.5, 1), "
        "recombination 0.9, vectorised, deferred updating) + L-BFGS-B polish"
        if polish
        else "scipy.optimize.differential_evolution (no polish)",
        "seed": int(seed),
        "maxiter": int(maxiter),
        "popsize": int(popsize),
        "merit": float(merit(x)),
        "problem": _problem_dict(prob),
        "stacks": [
            {"layers": [s * prob.layers_per_stack, (s + 1) * prob.layers_per_stack - 1], "design_nm": lam}
            for s, lam in enumerate(prob.stack_design_nm)
        ],
        "figures_of_merit": {k: round(v, 6) for k, v in figures.items()},
        "command": _command(seed, maxiter, popsize, prob, name, polish),
    }
    design = StackDesign(
        name,
        layers,
        f"Ground mirror M_DE: {prob.n_layers} layers {prob.high}/{prob.low} in {len(prob.stack_design_nm)} "
        f"aperiodic stacks of {prob.layers_per_stack}, designed by differential evolution for high "
        "reflectance "
        f"over [lambda0, 2 lambda0] (lambda0 = {prob.lambda0_nm:g} nm) and transmission over "
        f"[{prob.pass_min_over_lambda0:g} lambda0, {prob.pass_max_nm / 1e3:g} um]. Layer 0 faces the cavity. "
        "The fill factor b is applied by the simulator.",
        meta,
    )
    return DesignResult(design, float(merit(x)), int(res.nit), int(res.nfev), seconds, figures)


def _command(
    seed: int, maxiter: int, popsize: int, prob: GroundMirrorProblem, name: str, polish: bool
) -> str:
    cmd = f"mdep design-mirror --seed {int(seed)} --maxiter {int(maxiter)} --popsize {int(popsize)}"
    if prob.layers_per_stack != GroundMirrorProblem.layers_per_stack:
        cmd += f" --layers-per-stack {prob.layers_per_stack}"
    if name != "M_DE":
        cmd += f" --name {name}"
    if not polish:
        cmd += " --no-polish"
    return cmd


def _problem_dict(prob: GroundMirrorProblem) -> dict:
    out = asdict(prob)
    out["stack_design_nm"] = list(prob.stack_design_nm)
    out["bound_factors"] = list(prob.bound_factors)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: ``design-mirror [--seed N] [--maxiter N] [--popsize N] [--out FILE.yaml]``.

    Prints the figures of merit and writes the design as YAML.
    """
    from mdep_env.cli_errors import ArgumentParser, UsageError, bounded_int

    parser = ArgumentParser(
        prog="mdep design-mirror",
        description="Design the ground mirror M_DE (TiO2/SiO2, 3 aperiodic stacks) by differential "
        "evolution.",
    )
    parser.add_argument("--seed", type=bounded_int(0, 2**32 - 1), default=0, help="optimiser seed (default %(default)s)")
    parser.add_argument("--maxiter", type=bounded_int(1, MAX_GENERATIONS), default=800,
                        help="generations (default %(default)s, ~3 min)")
    parser.add_argument("--popsize", type=bounded_int(2, MAX_POPSIZE), default=10,
                        help="population multiplier (default %(default)s)")
    parser.add_argument(
        "--layers-per-stack", type=bounded_int(2, MAX_LAYERS_PER_STACK), default=10,
        help="layers per stack, even (default %(default)s)",
    )
    parser.add_argument("--no-polish", action="store_true", help="skip the L-BFGS-B polish")
    parser.add_argument("--out", default="out/M_DE.yaml", help="output YAML (default %(default)s)")
    parser.add_argument("--name", default="M_DE", help="design name (default %(default)s)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    if args.layers_per_stack % 2:
        raise UsageError(f"argument --layers-per-stack: {args.layers_per_stack} is odd; allowed an even integer "
                         f"in [2, {MAX_LAYERS_PER_STACK}] (the stacks alternate TiO2 and SiO2)")
    if not args.name or len(args.name) > 200:
        raise UsageError("argument --name: allowed a non-empty name of at most 200 characters")
    problem = GroundMirrorProblem(layers_per_stack=args.layers_per_stack)
    result = optimise_ground_mirror(
        seed=args.seed,
        maxiter=args.maxiter,
        popsize=args.popsize,
        problem=problem,
        name=args.name,
        polish=not args.no_polish,
        progress=None if args.quiet else print,
    )
    header = (
        f"{args.name}: ground mirror designed by `{result.design.metadata['command']}`\n"
        f"(mdep_env.optics.design). Layer 0 faces the cavity. Thicknesses in nm."
    )
    out = result.design.save_yaml(args.out, header=header)
    f = result.figures
    print(
        f"wrote {out}  ({result.generations} generations, {result.seconds:.0f} s, merit {result.merit:.4f})"
    )
    print(
        f"mean R over [lambda0, 2 lambda0]       = {f['mean_R_band']:.4f}  (uniform in omega: "
        f"{f['mean_R_band_omega']:.4f}, min {f['min_R_band']:.4f})"
    )
    print(f"mean T over [2.2 lambda0, 5 um]        = {f['mean_T_pass']:.4f}  (min {f['min_T_pass']:.4f})")
    print(f"surface density                        = {result.design.surface_density_kg_m2() * 1e3:.3f} g/m^2")
    return 0


if __name__ == "__main__":  # pragma: no cover
    from mdep_env.cli_errors import run_command

    raise SystemExit(run_command(main, "mdep design-mirror"))
