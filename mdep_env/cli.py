"""Command line for physicists: ``mdep simulate | figures | sweep | design-mirror | reflectance | ...``."""

from __future__ import annotations

import argparse
import json
import sys
import time


def _cmd_simulate(args: argparse.Namespace) -> int:
    from mdep_env.physics.cavity import Simulator
    from mdep_env.scenario import ScenarioError, load_scenario, parse_set

    try:
        scenario = load_scenario(args.scenario, parse_set(args.set or []))
    except ScenarioError as exc:
        print(f"mdep simulate: {exc}", file=sys.stderr)
        return 2
    thermal = None
    if "thermal" in scenario.extra or args.thermal:
        from mdep_env.physics.sail_thermal import thermal_for_scenario

        thermal = thermal_for_scenario(scenario)
    sim = Simulator(scenario, record="nodes", thermal=thermal.table if thermal else None,
                    sail=thermal.mirror if thermal else None)
    t0 = time.perf_counter()
    result = sim.run()
    wall = time.perf_counter() - t0
    summary = result.summary()
    summary["wall_time_s"] = wall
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
    print("energy ledger (J)")
    for key in ("emitted_J", "kinetic_J", "absorbed_J", "sail_transmitted_J", "sail_spill_J", "ground_lost_J",
                "dropped_J", "in_flight_up_J", "in_flight_down_J", "residual_J"):
        print(f"  {key:<20}{getattr(led, key): .9e}")
    print(f"  residual / emitted  {led.relative_residual: .3e}")
    print(f"solver              {result.n_steps} steps, {result.n_rejected} rejected, "
          f"{result.n_evaluations} evaluations")
    print(f"wall time           {wall * 1e3:.1f} ms (includes JIT compilation on a first run)")
    return 0


# commands that hand their arguments to a module's main(argv): (module, help)
DELEGATES = {
    "design-mirror": ("mdep_env.optics.design", "design the ground mirror M_DE by global optimisation"),
    "reflectance": ("mdep_env.optics.plots", "plot the reflectance of the mirror designs"),
    "figures": ("mdep_env.figures", "regenerate the seed paper's figures"),
    "cutoff-study": ("mdep_env.studies.cutoff", "the seed's cut-off study (Delta v and peak T vs w_c)"),
    "robustness": ("mdep_env.studies.robustness", "Delta v when every reflectance changes by 5 %%"),
    "designs": ("mdep_env.studies.designs", "Delta v of the seed protocol with the sail designs"),
    "sweep": ("mdep_env.sweep", "a grid of scenario overrides run as Ray tasks -> one table"),
}


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mdep", description="mdep-env: relativistic lightsails with photon recycling")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("simulate", help="run one launch and print its figures of merit")
    s.add_argument("scenario", nargs="?", default="seed", help="a name under configs/scenarios or a YAML path")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scenario field, e.g. --set laser.power_W=1e10 (repeatable)")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--thermal", action="store_true", help="attach the scenario's thermal model")
    s.set_defaults(func=_cmd_simulate)
    for name, (_, help_) in DELEGATES.items():
        # listed for `mdep --help`; main() hands these commands to their module before parsing
        sub.add_parser(name, help=help_, add_help=False)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in DELEGATES:
        import importlib

        return int(importlib.import_module(DELEGATES[argv[0]][0]).main(argv[1:]) or 0)
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
