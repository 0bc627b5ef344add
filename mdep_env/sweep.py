"""``mdep sweep GRID.yaml``: a grid of scenario overrides run as Ray tasks, one row per launch.

    mdep sweep configs/grids/cutoff.yaml [--address auto | ray://HOST:10001] [--out DIR]
                                         [--num-cpus N] [--serial] [--no-progress]

A grid file (YAML)::

    scenario: seed                # base scenario: a name under configs/scenarios or a YAML path
                                  # (relative paths: from the grid file's folder)
    set:                          # overrides shared by every launch (dotted keys)
      solver.rtol: 1.0e-8
    thermal: {model: band}        # optional: the scenario's thermal section (see sail_thermal)
    grid:                         # the cartesian product of these (first key varies slowest)
      ground_mirror.cutoff_ratio: {start: 0.3, stop: 1.0, num: 8}     # linspace, both ends
      launch.q0_m: {start: 1.0e6, stop: 1.0e8, num: 3, log: true}     # geomspace
      model.convention: [einstein, seed]                              # a list
      thermal.variant: [nominal, low]                                 # thermal.KEY: the thermal section
    points:                       # optional: explicit override sets, each crossed with the grid
      - {laser.power_W: 1.0e10}
      - {laser.power_W: 5.0e10}
    cpus_per_launch: 1            # Ray CPUs per launch task

Every grid point is built and validated (scenario schema and thermal section) before Ray
starts; each failing point gets one line naming the point and the field, and the command exits
with code 2 without running anything. Each launch is ``mdep simulate`` of its scenario: the
scenario's thermal model is attached when it has a ``thermal`` section, as ``mdep simulate`` does.
The table (``<out>/results.csv``, and ``results.parquet`` when pyarrow is installed) has one row per
launch: its index, the overrides, Delta v/c, the peak sail temperature (K; empty without a thermal
model), the ledger's relative residual (residual / emitted), the launch's wall time (s, of
``Simulator.run``; a worker's first launch includes its JIT compilation or cache load), the Ray node
that ran it, and an error message for a launch that raised (then the exit code is 1).

Without ``--address`` Ray starts embedded on this machine and binds to loopback (see
:func:`mdep_env.parallel.start_ray`, the bootstrap this module shares with :mod:`agents.sweep`);
with it, the command attaches to a running cluster and leaves its settings alone. The launches are
deterministic: serially (``--serial``, no Ray), embedded or on a cluster, a row's numbers are equal.
"""

from __future__ import annotations

import copy
import csv
import itertools
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mdep_env.cli_errors import ArgumentParser, bounded_int, run_command
from mdep_env.envs.config import load_env_scenario
from mdep_env.parallel import (  # the Ray bootstrap (shared with agents.sweep); these names stay importable here
    RayUnavailableError,
    node_id,
    prepare_embedded,
    ray_node_addresses,
    start_ray,
)
from mdep_env.safe_io import UnsafeInputError, atomic_path, atomic_write, check_writable_folder, regular_file
from mdep_env.scenario import SCENARIO_DIR, Scenario, ScenarioError
from mdep_env.yaml_input import YAMLInputError, load_yaml_file

__all__ = [
    "MAX_LAUNCHES",
    "Grid",
    "GridError",
    "Launch",
    "LaunchResult",
    "load_grid",
    "prepare_embedded",
    "ray_node_addresses",
    "run_launch",
    "run_ray",
    "run_serial",
    "estimated_seconds",
    "start_ray",
    "validate",
    "write_table",
]

MAX_LAUNCHES = 100_000  # a bound on the table (and the driver's memory); split larger studies
GRID_KEYS = {"scenario", "set", "thermal", "grid", "points", "cpus_per_launch"}
RANGE_KEYS = {"start", "stop", "num", "log"}


class GridError(ValueError):
    """A grid file is malformed, or one or more of its points fail validation (one line each)."""


@dataclass(frozen=True)
class Grid:
    """A parsed grid file.

    Attributes
    ----------
    base : dict
        The base scenario as a plain mapping (with its ``thermal`` section, if any).
    points : list of dict
        Every launch's overrides (dotted keys; ``thermal.KEY`` sets the thermal section).
    keys : list of str
        The override keys that vary or are set per point, in table order.
    cpus_per_launch : float
        Ray CPUs requested by each launch task.
    """

    base: dict[str, Any]
    points: list[dict[str, Any]]
    keys: list[str]
    cpus_per_launch: float = 1.0


@dataclass(frozen=True)
class Launch:
    """One validated grid point: its index, its overrides and its scenario."""

    index: int
    overrides: dict[str, Any]
    scenario: Scenario


@dataclass
class LaunchResult:
    """One row of the table (SI units)."""

    index: int
    overrides: dict[str, Any]
    delta_v_over_c: float
    peak_temperature_K: float  # NaN without a thermal model
    ledger_relative_residual: float  # ledger residual / emitted energy
    wall_time_s: float  # Simulator.run only
    node_id: str = ""
    error: str = ""

    def physics(self) -> tuple[float, float, float]:
        """The deterministic numbers of the row (for comparing runs)."""
        return (self.delta_v_over_c, self.peak_temperature_K, self.ledger_relative_residual)

    def same_physics(self, other: LaunchResult) -> bool:
        """True when both rows' numbers are bit-for-bit equal (NaN equals NaN: no thermal model)."""
        return bool(np.array_equal(self.physics(), other.physics(), equal_nan=True))


# -- the grid file ------------------------------------------------------------------------------------


def _values(key: str, spec: Any) -> list[Any]:
    """A grid entry -> its list of values (a list, a scalar, or a {start, stop, num[, log]} range)."""
    if isinstance(spec, list):
        if not spec:
            raise GridError(f"grid.{key} is an empty list; give at least one value")
        return list(spec)
    if not isinstance(spec, Mapping):
        return [spec]
    unknown = set(spec) - RANGE_KEYS
    missing = {"start", "stop", "num"} - set(spec)
    if unknown or missing:
        raise GridError(
            f"grid.{key} = {dict(spec)!r}: a range needs start, stop, num (and optionally log: true)"
            + (f"; unknown {sorted(unknown)}" if unknown else "")
        )
    try:
        start, stop = float(spec["start"]), float(spec["stop"])
    except (TypeError, ValueError):
        raise GridError(f"grid.{key}: start and stop must be numbers, got {spec['start']!r}, {spec['stop']!r}") from None
    num = spec["num"]
    if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_LAUNCHES:
        raise GridError(f"grid.{key}.num = {num!r} must be an integer in [1, {MAX_LAUNCHES}]")
    log = spec.get("log", False)
    if not isinstance(log, bool):
        raise GridError(f"grid.{key}.log = {log!r} must be true or false")
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise GridError(f"grid.{key}: start and stop must be finite")
    if log:
        if start <= 0 or stop <= 0:
            raise GridError(f"grid.{key}: a log range needs start > 0 and stop > 0, got {start!r}, {stop!r}")
        vals = np.geomspace(start, stop, num)
    else:
        vals = np.linspace(start, stop, num)
    return [float(v) for v in vals]


def _resolve_scenario(ref: Any, grid_dir: Path) -> dict[str, Any]:
    """The base scenario of a grid as a plain mapping (thermal section included)."""
    if isinstance(ref, Mapping):
        return copy.deepcopy(dict(ref))
    if not isinstance(ref, str):
        raise GridError(f"scenario = {ref!r} must be a scenario name, a YAML path or a mapping")
    p = Path(ref)
    if p.suffix in (".yaml", ".yml"):
        p = p if p.is_absolute() else grid_dir / p
    else:
        p = SCENARIO_DIR / f"{ref}.yaml"
    try:
        regular_file(p)
        data = load_yaml_file(p) or {}
    except FileNotFoundError:
        raise GridError(f"scenario = {ref!r}: no such scenario ({p} does not exist)") from None
    except (UnsafeInputError, YAMLInputError) as exc:
        raise GridError(f"scenario = {ref!r}: {exc}") from None
    if not isinstance(data, Mapping):
        raise GridError(f"scenario = {ref!r}: {p} is not a mapping")
    data = dict(data)
    data.setdefault("name", p.stem)
    return data


def load_grid(source: str | Path | Mapping[str, Any]) -> Grid:
    """Parse a grid file (or mapping) into a :class:`Grid`; nothing is validated against the schema yet.

    Raises
    ------
    GridError
        For an unknown key, a malformed range, or more than :data:`MAX_LAUNCHES` points.
    """
    if isinstance(source, Mapping):
        data, grid_dir = dict(source), Path.cwd()
    else:
        path = Path(source)
        try:
            regular_file(path)
            data = load_yaml_file(path) or {}
        except FileNotFoundError:
            raise GridError(f"grid file {str(path)!r} does not exist") from None
        except (UnsafeInputError, YAMLInputError) as exc:
            raise GridError(str(exc)) from None
        grid_dir = path.resolve().parent
        if not isinstance(data, Mapping):
            raise GridError(f"{path}: a grid file must be a mapping")
    unknown = set(data) - GRID_KEYS
    if unknown:
        raise GridError(f"unknown grid key(s) {sorted(unknown)}; known: {', '.join(sorted(GRID_KEYS))}")
    base = _resolve_scenario(data.get("scenario", "seed"), grid_dir)
    if "thermal" in data:
        th = data["thermal"]
        if th is not None and not isinstance(th, Mapping):
            raise GridError(f"thermal = {th!r} must be a mapping (the scenario's thermal section)")
        base["thermal"] = {**(base.get("thermal") or {}), **dict(th or {})}
    shared = data.get("set") or {}
    axes = data.get("grid") or {}
    points = data.get("points") or [{}]
    for name, val in (("set", shared), ("grid", axes)):
        if not isinstance(val, Mapping):
            raise GridError(f"{name} must be a mapping of dotted keys, got {val!r}")
    if not isinstance(points, list) or not all(isinstance(p, Mapping) for p in points):
        raise GridError("points must be a list of mappings of dotted keys")
    cpus = data.get("cpus_per_launch", 1)
    if isinstance(cpus, bool) or not isinstance(cpus, (int, float)) or not 0 < cpus <= 1024:
        raise GridError(f"cpus_per_launch = {cpus!r} is out of range; allowed (0, 1024]")
    values = {str(k): _values(str(k), v) for k, v in axes.items()}
    n = len(points) * math.prod(len(v) for v in values.values())
    if n > MAX_LAUNCHES:
        raise GridError(f"the grid has {n} points; allowed at most {MAX_LAUNCHES} (split the study)")
    keys: list[str] = []
    for p in points:
        keys.extend(str(k) for k in p if str(k) not in keys)
    keys.extend(k for k in values if k not in keys)
    out = []
    for p in points:
        for combo in itertools.product(*values.values()):
            out.append({**{str(k): v for k, v in shared.items()}, **{str(k): v for k, v in p.items()},
                        **dict(zip(values, combo, strict=True))})
    return Grid(base=base, points=out, keys=keys, cpus_per_launch=float(cpus))


def _build(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> Scenario:
    from mdep_env.physics.sail_thermal import thermal_config

    data = copy.deepcopy(dict(base))
    plain = {}
    for key, value in overrides.items():
        if key.startswith("thermal."):
            data["thermal"] = {**(data.get("thermal") or {}), key.split(".", 1)[1]: value}
        else:
            plain[key] = value
    s = load_env_scenario(data, plain)  # the env's loader: a randomisation is checked against the budget too
    if "thermal" in s.extra:
        thermal_config(s)  # validates the section (names the thermal.KEY field)
    return s


def _label(keys: Sequence[str], overrides: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={overrides[k]!r}" for k in keys if k in overrides)


def validate(grid: Grid) -> list[Launch]:
    """Build and validate every point's scenario.

    Raises
    ------
    GridError
        Listing every failing point, one line each: ``grid point I (KEY=VALUE, ...): <field error>``.
    """
    launches, errors = [], []
    for i, ov in enumerate(grid.points):
        try:
            launches.append(Launch(i, dict(ov), _build(grid.base, ov)))
        except ScenarioError as exc:
            errors.append(f"grid point {i} ({_label(grid.keys, ov) or 'base scenario'}): {exc}")
    if errors:
        raise GridError("\n".join(errors))
    return launches


# -- running ------------------------------------------------------------------------------------------


def run_launch(launch: Launch) -> LaunchResult:
    """``mdep simulate`` of one launch, with the scenario's thermal model when it has one."""
    from mdep_env.physics.cavity import Simulator

    s = launch.scenario
    thermal = None
    if "thermal" in s.extra:
        from mdep_env.physics.sail_thermal import thermal_for_scenario

        thermal = thermal_for_scenario(s)
    sim = Simulator(s, record=None, thermal=thermal.table if thermal else None, sail=thermal.mirror if thermal else None)
    t0 = time.perf_counter()
    r = sim.run()
    wall = time.perf_counter() - t0
    return LaunchResult(
        index=launch.index,
        overrides=launch.overrides,
        delta_v_over_c=float(r.delta_v_over_c),
        peak_temperature_K=float(r.peak_temperature_K),
        ledger_relative_residual=float(r.ledger.relative_residual),
        wall_time_s=wall,
        node_id=node_id(),
    )


def _failed(launch: Launch, exc: BaseException) -> LaunchResult:
    msg = " ".join(str(exc).split()) or type(exc).__name__
    nan = float("nan")
    return LaunchResult(launch.index, launch.overrides, nan, nan, nan, nan, "", f"{type(exc).__name__}: {msg}")


def run_serial(
    launches: Sequence[Launch], progress: bool = False, on_result: Callable[[LaunchResult], None] | None = None
) -> list[LaunchResult]:
    """The plain loop (no Ray): the reference the Ray run is compared with."""
    from tqdm import tqdm

    out = []
    for launch in tqdm(launches, disable=not progress, desc="launches", unit="launch"):
        try:
            out.append(run_launch(launch))
        except Exception as exc:  # noqa: BLE001 - a failed launch becomes a row with its error
            out.append(_failed(launch, exc))
        if on_result:
            on_result(out[-1])
    return out


RAY_RETRIES = 1
"""Times Ray reruns a launch whose worker process or node died, before its row is a failure."""


def _apply(fn: Callable[[Launch], LaunchResult], launch: Launch) -> LaunchResult:
    return fn(launch)  # a Ray task of any callable (ray.remote takes functions only, not partials)


def run_ray(
    launches: Sequence[Launch],
    cpus_per_launch: float = 1.0,
    progress: bool = True,
    on_result: Callable[[LaunchResult], None] | None = None,
    fn: Callable[[Launch], LaunchResult] = run_launch,
) -> list[LaunchResult]:
    """Run ``fn`` (default :func:`run_launch`) of every launch as a Ray task on the connected instance, in table order.

    A launch that raises is a failed row with its error. A launch whose worker process or node
    dies is rerun :data:`RAY_RETRIES` time(s) by Ray, then is a failed row naming the Ray error
    (``WorkerCrashedError``, ``NodeDiedError``...): every other launch still gets its row.
    """
    import ray
    from tqdm import tqdm

    task = ray.remote(_apply).options(num_cpus=cpus_per_launch, max_retries=RAY_RETRIES, retry_exceptions=False)
    refs = {task.remote(fn, launch): launch for launch in launches}
    pending = list(refs)
    results: dict[int, LaunchResult] = {}
    with tqdm(total=len(pending), disable=not progress, desc="launches", unit="launch") as bar:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                launch = refs[ref]
                try:
                    res = ray.get(ref)
                except ray.exceptions.RayTaskError as exc:  # the launch itself raised
                    res = _failed(launch, exc.cause if exc.cause is not None else exc)
                except ray.exceptions.RayError as exc:  # its worker or node died (after Ray's retries)
                    res = _failed(launch, RuntimeError(f"{type(exc).__name__} after {RAY_RETRIES} retry: {exc}"))
                results[launch.index] = res
                if on_result:
                    on_result(res)
                bar.update(1)
    return [results[launch.index] for launch in launches]


def estimated_seconds(launches: Sequence[Launch], sample: int = 500) -> float:
    """The budget estimate (:func:`mdep_env.physics.budget.estimate_work`) summed over the launches, CPU seconds.

    Above ``sample`` launches, an evenly spread sample of that many is estimated and scaled.
    """
    from mdep_env.physics.budget import estimate_work

    if not launches:
        return 0.0
    step = max(1, len(launches) // sample)
    picked = launches[::step]
    return sum(estimate_work(launch.scenario, record=None).seconds for launch in picked) * len(launches) / len(picked)


# -- the table ----------------------------------------------------------------------------------------

COLUMNS = ("delta_v_over_c", "peak_temperature_K", "ledger_relative_residual", "wall_time_s", "node_id", "error")


def table_rows(results: Sequence[LaunchResult], keys: Sequence[str]) -> list[dict[str, Any]]:
    """One flat dict per launch: index, the override keys, then :data:`COLUMNS`."""
    rows = []
    for r in results:
        row: dict[str, Any] = {"index": r.index}
        for k in keys:
            row[k] = r.overrides.get(k)
        for c in COLUMNS:
            row[c] = getattr(r, c)
        rows.append(row)
    return rows


def write_table(results: Sequence[LaunchResult], keys: Sequence[str], out: str | Path) -> list[Path]:
    """Write ``results.csv`` (and ``results.parquet`` with pyarrow) into ``out``; return the paths."""
    outp = Path(out)
    outp.mkdir(parents=True, exist_ok=True)
    rows = table_rows(results, keys)
    cols = ["index", *keys, *COLUMNS]
    csv_path = outp / "results.csv"
    with atomic_write(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else (repr(v) if isinstance(v, float) else v))
                        for k, v in row.items()})
    paths = [csv_path]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return paths
    # override columns may mix types (e.g. 1 and 1.5): store each as its values' common type, else text
    arrays = {}
    for c in cols:
        vals = [row[c] for row in rows]
        try:
            arrays[c] = pa.array(vals)
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            arrays[c] = pa.array([repr(v) for v in vals])
    with atomic_path(outp / "results.parquet") as tmp:
        pq.write_table(pa.table(arrays), tmp)
    paths.append(outp / "results.parquet")
    return paths


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="mdep sweep", description=__doc__.splitlines()[0])
    p.add_argument("grid", help="grid file (YAML), e.g. configs/grids/cutoff.yaml")
    p.add_argument("--address", default=None, help="attach to a running Ray cluster: auto, HOST:PORT or ray://HOST:PORT")
    p.add_argument("--out", default=None, help="output folder (default out/sweep-<grid name>)")
    p.add_argument("--num-cpus", type=bounded_int(1, 4096), default=None,
                   help="CPUs of the embedded Ray instance (default: all)")
    p.add_argument("--serial", action="store_true", help="run the launches in a plain loop, without Ray")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    try:
        grid = load_grid(a.grid)
        launches = validate(grid)
    except GridError as exc:
        for line in str(exc).splitlines():
            print(f"mdep sweep: {line}", file=sys.stderr)
        return 2
    out = Path(a.out) if a.out else Path("out") / f"sweep-{Path(a.grid).stem}"
    check_writable_folder(out)  # before any launch runs, not after all of them
    cpu_s = estimated_seconds(launches)
    if len(launches) > 1:
        print(f"mdep sweep: {len(launches)} launches, estimated {cpu_s:.3g} CPU-s in all "
              f"({cpu_s / 3600:.3g} CPU-h; the budget estimate of mdep simulate)", file=sys.stderr)
    t0 = time.perf_counter()
    where = " serially"
    finished: list[LaunchResult] = []
    try:
        if a.serial:
            results = run_serial(launches, progress=not a.no_progress, on_result=finished.append)
        else:
            try:
                started = start_ray(a.address, a.num_cpus)
            except RayUnavailableError as exc:
                print(f"mdep sweep: {exc}", file=sys.stderr)
                return 2
            try:
                where = f" on Ray nodes at {', '.join(ray_node_addresses())}"
                results = run_ray(launches, grid.cpus_per_launch, progress=not a.no_progress, on_result=finished.append)
            finally:
                if started:
                    import ray

                    ray.shutdown()
    except BaseException:
        if finished:  # an interrupt or a lost cluster: keep the table of every launch that finished
            paths = write_table(sorted(finished, key=lambda r: r.index), grid.keys, out)
            print(f"mdep sweep: stopped after {len(finished)}/{len(launches)} launches; wrote "
                  f"{', '.join(str(x) for x in paths)}", file=sys.stderr)
        raise
    wall = time.perf_counter() - t0
    paths = write_table(results, grid.keys, out)
    failed = [r for r in results if r.error]
    for r in failed:
        print(f"mdep sweep: launch {r.index} ({_label(grid.keys, r.overrides)}) failed: {r.error}", file=sys.stderr)
    print(f"{len(results)} launches{where} in {wall:.1f} s; wrote {', '.join(str(x) for x in paths)}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(run_command(main, "mdep sweep"))
