"""Command line for physicists: ``mdep simulate | figures | sweep | design-mirror | reflectance | ...``."""

from __future__ import annotations

import argparse
import json
import sys
import time


def _cmd_simulate(args: argparse.Namespace) -> int:
    from mdep_env.envs.config import load_env_scenario
    from mdep_env.scenario import parse_set

    scenario = load_env_scenario(args.scenario, parse_set(args.set or []))  # a bad input fails before numba loads
    from mdep_env.physics.cavity import Simulator, kernel_compile_notice

    thermal = None
    with kernel_compile_notice():  # a cold cache: one line now, not after the thermal tables compile silently
        if "thermal" in scenario.extra or args.thermal:
            from mdep_env.physics.sail_thermal import thermal_for_scenario

            thermal = thermal_for_scenario(scenario)
        sim = Simulator(scenario, record="nodes", thermal=thermal.table if thermal else None,
                        sail=thermal.mirror if thermal else None)
    report = None
    if not args.quiet and (args.progress or sim.work_estimate.seconds > PROGRESS_AFTER_S):
        report = _progress_line
    t0 = time.perf_counter()
    result = sim.run(progress=report, progress_every_s=args.progress_every)
    wall = time.perf_counter() - t0
    summary = result.summary()
    summary["wall_time_s"] = wall
    if thermal is not None:
        summary.update(_thermal_verdict(result, thermal.limit_K, thermal.failure_K))
        if summary["sail_destroyed"]:
            print(f"mdep simulate: warning: the sail is destroyed: its temperature passes thermal.failure_K = "
                  f"{thermal.failure_K:g} K at t = {summary['failure_time_s']:.6g} s (peak "
                  f"{result.peak_temperature_K:.6g} K); the launch after that is not physical", file=sys.stderr)
        elif summary["overheated"]:
            print(f"mdep simulate: warning: the peak temperature {result.peak_temperature_K:.6g} K passes "
                  f"thermal.limit_K = {thermal.limit_K:g} K (the materials' stability limit)", file=sys.stderr)
    if args.json:
        print(json.dumps(summary))
        return 0
    led = result.ledger
    print(f"scenario            {scenario.name}  (convention {scenario.model.convention}, "
          f"delay {scenario.model.delay}, diffraction {scenario.model.diffraction})")
    print(f"Delta v / c         {result.delta_v_over_c:.12g}")
    print(f"final q             {result.final.q_m:.6e} m   at t = {result.final.t_s:g} s")
    print(f"peak total power    {result.peak_power_W:.6e} W")
    if result.peak_temperature_K == result.peak_temperature_K:
        print(f"peak temperature    {result.peak_temperature_K:.2f} K")
    print(f"components          alive {result.final.components_alive}, created {result.final.components_created}")
    if result.components_merged:
        print(f"lumped tail         {result.components_merged} components lumped (solver.merge_after = "
              f"{scenario.solver.merge_after}); energy misplaced at mirror edges <= {result.merge_error_bound_J:.3e} J")
    print("energy ledger (J)")
    for key in ("emitted_J", "kinetic_J", "absorbed_J", "sail_transmitted_J", "sail_spill_J", "ground_lost_J",
                "dropped_J", "in_flight_up_J", "in_flight_down_J", "residual_J"):
        print(f"  {key:<20}{getattr(led, key): .9e}")
    print(f"  residual / emitted  {led.relative_residual: .3e}")
    print(f"solver              {result.n_steps} steps, {result.n_rejected} rejected, "
          f"{result.n_evaluations} evaluations")
    print(f"wall time           {wall * 1e3:.1f} ms (the solve; kernel load {summary['first_call_s'] * 1e3:.0f} ms)")
    return 0


PROGRESS_AFTER_S = 3.0
"""``mdep simulate`` reports progress when the budget estimate predicts a run longer than this, s."""


def _progress_line(p) -> None:
    """One progress line on stderr (stdout stays the result's: ``--json`` remains one JSON object)."""
    print(f"mdep simulate: t = {p.t_s:.6g} s of {p.t_final_s:g} s ({100 * p.fraction:.1f} %), "
          f"{p.components_alive} live components, {p.steps} steps, {p.elapsed_s:.1f} s elapsed",
          file=sys.stderr, flush=True)


def _thermal_verdict(result, limit_K: float, failure_K: float) -> dict[str, object]:
    """Whether the sail passed its stability limit and its failure temperature (and when it first failed)."""
    import numpy as np

    peak = result.peak_temperature_K
    failed = bool(peak > failure_K)
    t_fail = None
    if failed:
        over = np.flatnonzero(np.asarray(result.temperature_K) > failure_K)
        t_fail = float(result.t_s[over[0]]) if over.size else float(result.final.t_s)
    return {"overheated": bool(peak > limit_K), "sail_destroyed": failed, "failure_time_s": t_fail,
            "limit_K": float(limit_K), "failure_K": float(failure_K)}


# commands that hand their arguments to a module's main(argv): (module, help)
DELEGATES = {
    "design-mirror": ("mdep_env.optics.design", "design the ground mirror M_DE by global optimisation"),
    "reflectance": ("mdep_env.optics.plots", "plot the reflectance of the mirror designs"),
    "figures": ("mdep_env.figures", "regenerate the seed paper's figures"),
    "cutoff-study": ("mdep_env.studies.cutoff", "the seed's cut-off study (Delta v and peak T vs w_c)"),
    "robustness": ("mdep_env.studies.robustness", "Delta v when every reflectance changes by 5 %%"),
    "designs": ("mdep_env.studies.designs", "Delta v of the seed protocol with the sail designs"),
    "sweep": ("mdep_env.sweep", "a grid of scenario overrides run as Ray tasks -> one table"),
    "animate": ("mdep_env.animation", "an animated GIF of one episode under constant commands"),
}


def package_version() -> str:
    """The installed distribution's version (pyproject.toml's, through the package metadata)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mdep-env")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "unknown (not installed: pip install -e .)"


def build_parser() -> argparse.ArgumentParser:
    from mdep_env.cli_errors import ArgumentParser, bounded_float

    p = ArgumentParser(prog="mdep", description="mdep-env: relativistic lightsails with photon recycling")
    p.add_argument("--version", action="version", version=f"mdep-env {package_version()}")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("simulate", help="run one launch and print its figures of merit")
    s.add_argument("scenario", nargs="?", default="seed", help="a name under configs/scenarios or a YAML path")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scenario field, e.g. --set laser.power_W=1e10 (repeatable)")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--thermal", action="store_true", help="attach the scenario's thermal model")
    s.add_argument("--progress", action="store_true",
                   help=f"progress lines on stderr (default: when the run is estimated past {PROGRESS_AFTER_S:g} s)")
    s.add_argument("--quiet", action="store_true", help="no progress lines")
    s.add_argument("--progress-every", type=bounded_float(0.05, 3600.0), default=2.0, metavar="S",
                   help="wall time between progress lines, s (default %(default)s)")
    s.set_defaults(func=_cmd_simulate)
    for name, (_, help_) in DELEGATES.items():
        # listed for `mdep --help`; main() hands these commands to their module before parsing
        sub.add_parser(name, help=help_, add_help=False)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run a command; a bad input exits with code 2 and one line on stderr (:mod:`mdep_env.cli_errors`)."""
    from mdep_env.cli_errors import run_command

    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in DELEGATES:
        import importlib

        module = importlib.import_module(DELEGATES[argv[0]][0])
        return run_command(module.main, f"mdep {argv[0]}", argv[1:])

    def _run(args_: list[str] | None) -> int:
        args = build_parser().parse_args(args_)
        return int(args.func(args) or 0)

    prog = f"mdep {argv[0]}" if argv and not argv[0].startswith("-") else "mdep"
    return run_command(_run, prog, argv)


if __name__ == "__main__":
    raise SystemExit(main())
