"""Training sweeps on Ray Tune: a search space of ``agents.train`` runs, each scored on selection seeds.

    python -m agents.sweep --config configs/sweeps/NAME.yaml [--address auto | ray://HOST:10001]
                           [--out DIR] [--resume] [--num-cpus N]

A sweep file (YAML)::

    name: ppo_seeds                  # the Tune experiment's name
    train_config: ../ppo/default.yaml  # the agents.train config every trial starts from (relative: this file's folder)
    n_timesteps: 2000000             # optional: overrides the config's n_timesteps
    param_space:                     # Tune's search space over the config's keys
      seed: {grid_search: [0, 1, 2, 3, 4]}         # seed = agents.seed, the training seed
      learning_rate: {grid_search: [1.0e-4, 3.0e-4]}   # a hyper-parameter of the env's section
      agents.vec_env: dummy                         # agents.KEY: an agents.train setting
      # distributions: {choice: [...]}, {uniform: [lo, hi]}, {loguniform: [lo, hi]}, {randint: [lo, hi]}
    num_samples: 1                   # Tune's samples of the space (each grid repeated num_samples times)
    search_alg: null                 # optional: {name: hyperopt | optuna | ..., KEY: VALUE} (tune.create_searcher)
    max_concurrent_trials: null
    cpus_per_trial: 1
    evaluation:
      env: null                      # env id of the trials' evaluation (default: agents.eval_env or the training env)
      episodes: 10                   # episodes: seeds seed_offset .. seed_offset + episodes - 1
      seed_offset: 1000              # selection seeds (1,000-1,099): a sweep chooses, so never held-out ones
      every: 100000                  # env steps between intermediate evaluations (each one a Tune checkpoint)
    metric: delta_v_mean             # what Tune ranks trials by
    mode: max

Each trial is one ``agents.train`` run (its run folder in ``<out>/runs/<trial name>``, as agents.train writes
it); every ``evaluation.every`` env steps the current policy runs the selection episodes and the trial reports
the result to Tune with a checkpoint (model + VecNormalize statistics), and at the end the final model does.
A stopped sweep (Ctrl-C, a lost node) continues with ``--resume``: finished trials are kept, unfinished ones
continue from their last checkpoint (:meth:`ray.tune.Tuner.restore`). A trial whose worker dies (or that
raises) is restarted once from its last checkpoint; one that fails again is listed as failed in the table
with its error, beside every trial that finished. The results, aggregated over training
seeds with :mod:`agents.stats` (IQM and mean with 95 % bootstrap intervals, paired differences against the first
configuration), are written to ``<out>/results.md`` and ``<out>/results.json``; Tune's own records are in
``<out>/tune/<name>``. Without ``--address`` Ray starts embedded on loopback (:func:`mdep_env.parallel.start_ray`).
"""

from __future__ import annotations

import copy
import json
import shutil
import sys
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.algorithms import ALGORITHMS
from agents.literals import parse_kwargs
from agents.seeds import SELECTION_SEED_0, SELECTION_SEEDS
from agents.train_config import AGENT_DEFAULTS, ZOO_KEYS, load_config
from mdep_env.parallel import prepare_embedded, start_ray
from mdep_env.safe_io import read_json, write_json_atomic, write_text_atomic
from mdep_env.yaml_input import YAMLInputError, load_yaml_file

__all__ = ["SweepError", "SweepSpec", "aggregate", "load_sweep", "run_sweep", "run_trial", "search_space", "train_run"]

SWEEP_KEYS = {
    "name",
    "train_config",
    "n_timesteps",
    "param_space",
    "num_samples",
    "search_alg",
    "max_concurrent_trials",
    "cpus_per_trial",
    "evaluation",
    "metric",
    "mode",
}
EVAL_DEFAULTS: dict[str, Any] = {"env": None, "episodes": 10, "seed_offset": SELECTION_SEED_0, "every": 100_000}
SEED_KEY = "agents.seed"
# Tune's search-space constructors a sweep file may name: {constructor: arguments}
SPACE_FUNCTIONS = ("grid_search", "choice", "uniform", "loguniform", "randint", "lograndint", "randn")
# numbers of a report that do not depend on where or when the trial ran
TIMING_KEYS = ("wall_time_s", "steps_per_s", "node_id")

MAX_TRIAL_RETRIES = 1
"""Restarts of a trial whose worker died or that raised, before it is reported as failed (Tune's max_failures)."""


class SweepError(ValueError):
    """A sweep file is malformed; the message names the field and what is allowed."""


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file (see the module docstring for every field)."""

    name: str
    train_config: Path
    env_id: str
    param_space: dict[str, Any]
    algo: str = "ppo"
    n_timesteps: int | None = None
    num_samples: int = 1
    search_alg: dict[str, Any] | None = None
    max_concurrent_trials: int | None = None
    cpus_per_trial: float = 1.0
    evaluation: dict[str, Any] = field(default_factory=lambda: dict(EVAL_DEFAULTS))
    metric: str = "delta_v_mean"
    mode: str = "max"


def _int(path: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise SweepError(f"{path} = {value!r} must be an integer in [{lo}, {hi}]")
    return value


def _hp_names(algo: str) -> set[str]:
    """The hyper-parameters a config of algorithm ``algo`` may set (what agents.train accepts)."""
    return set(ALGORITHMS[algo].keys) | ZOO_KEYS


def _param_key(key: str, algo: str) -> str:
    """A param_space key -> its canonical form (``seed`` -> ``agents.seed``), or SweepError."""
    if key == "seed":
        return SEED_KEY
    if key.startswith("agents."):
        if key[7:] not in AGENT_DEFAULTS:
            raise SweepError(f"param_space.{key}: unknown agents setting; known {sorted(AGENT_DEFAULTS)}")
        return key
    hp_names = _hp_names(algo)
    if key not in hp_names:
        raise SweepError(
            f"param_space.{key}: not a {ALGORITHMS[algo].class_name} or rl-zoo3 hyper-parameter (nor seed / "
            f"agents.KEY; the train_config's algorithm is {algo}); known {sorted(hp_names)}"
        )
    return key


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file.

    Raises
    ------
    SweepError
        For an unknown key, a wrong value, or a param_space key that agents.train would not use.
    """
    p = Path(path)
    if not p.exists():
        raise SweepError(f"sweep file {str(p)!r} does not exist")
    try:  # bounded: size, alias expansion, depth and duplicate keys (mdep_env.yaml_input)
        data = load_yaml_file(p) or {}
    except YAMLInputError as exc:
        raise SweepError(str(exc)) from None
    if not isinstance(data, Mapping):
        raise SweepError(f"{p}: a sweep file must be a mapping")
    unknown = set(data) - SWEEP_KEYS
    if unknown:
        raise SweepError(f"unknown sweep key(s) {sorted(unknown)}; known: {', '.join(sorted(SWEEP_KEYS))}")
    if "train_config" not in data:
        raise SweepError("train_config is missing: the agents.train YAML every trial starts from")
    cfg = Path(str(data["train_config"]))
    cfg = (cfg if cfg.is_absolute() else p.resolve().parent / cfg).resolve()
    if not cfg.exists():
        raise SweepError(f"train_config = {data['train_config']!r}: {cfg} does not exist")
    try:
        env_id, _, agent = load_config(cfg)
    except ValueError as exc:
        raise SweepError(f"train_config: {exc}") from None
    raw_space = data.get("param_space") or {}
    if not isinstance(raw_space, Mapping):
        raise SweepError("param_space must be a mapping of config keys to values or search-space entries")
    # the train_config's algorithm (agents.algo, or its folder's name as rl-zoo3 has it)
    algo = agent["algo"]
    space = {}
    for key, val in raw_space.items():
        if isinstance(val, Mapping):
            if len(val) != 1 or next(iter(val)) not in SPACE_FUNCTIONS:
                raise SweepError(f"param_space.{key} = {dict(val)!r}: a search-space entry is one of "
                                 f"{{{', '.join(SPACE_FUNCTIONS)}: [arguments]}}")
            ((fn, args),) = val.items()
            if not isinstance(args, list) or not args:
                raise SweepError(f"param_space.{key}.{fn} takes a non-empty list, got {args!r}")
        space[_param_key(str(key), algo)] = copy.deepcopy(val)
    ev = {**EVAL_DEFAULTS, **(data.get("evaluation") or {})}
    if set(ev) - set(EVAL_DEFAULTS):
        raise SweepError(f"unknown evaluation key(s) {sorted(set(ev) - set(EVAL_DEFAULTS))}; known {sorted(EVAL_DEFAULTS)}")
    # a sweep chooses between trials, so it scores them on selection seeds, never on held-out ones
    _int("evaluation.episodes", ev["episodes"], 1, len(SELECTION_SEEDS))
    _int("evaluation.seed_offset", ev["seed_offset"], SELECTION_SEEDS.start, SELECTION_SEEDS.stop - ev["episodes"])
    _int("evaluation.every", ev["every"], 1, 10**12)
    n_ts = data.get("n_timesteps")
    if n_ts is not None:
        n_ts = _int("n_timesteps", int(float(n_ts)) if isinstance(n_ts, (float, str)) else n_ts, 1, 10**12)
    cpus = data.get("cpus_per_trial", 1)
    if isinstance(cpus, bool) or not isinstance(cpus, (int, float)) or not 0 < cpus <= 1024:
        raise SweepError(f"cpus_per_trial = {cpus!r} is out of range; allowed (0, 1024]")
    mode = data.get("mode", "max")
    if mode not in ("max", "min"):
        raise SweepError(f"mode = {mode!r} is not allowed; allowed 'max', 'min'")
    alg = data.get("search_alg")
    if alg is not None and (not isinstance(alg, Mapping) or "name" not in alg):
        raise SweepError(f"search_alg = {alg!r} must be a mapping with a name (see ray.tune.create_searcher)")
    mct = data.get("max_concurrent_trials")
    return SweepSpec(
        name=str(data.get("name", p.stem)),
        train_config=cfg,
        env_id=env_id,
        algo=algo,
        param_space=space,
        n_timesteps=n_ts,
        num_samples=_int("num_samples", data.get("num_samples", 1), 1, 1_000_000),
        search_alg=dict(alg) if alg else None,
        max_concurrent_trials=None if mct is None else _int("max_concurrent_trials", mct, 1, 100_000),
        cpus_per_trial=float(cpus),
        evaluation=ev,
        metric=str(data.get("metric", "delta_v_mean")),
        mode=mode,
    )


def search_space(spec: SweepSpec) -> dict[str, Any]:
    """The sweep's param_space as Tune's search space (``{grid_search: [...]}`` -> ``tune.grid_search([...])``)."""
    from ray import tune

    out = {}
    for key, val in spec.param_space.items():
        if isinstance(val, Mapping):
            ((fn, args),) = val.items()
            out[key] = tune.grid_search(args) if fn == "grid_search" else getattr(tune, fn)(*args)
        else:
            out[key] = val
    return out


def n_trials(spec: SweepSpec) -> int:
    """Trials the sweep runs: num_samples times the grid's size (Tune creates them lazily)."""
    sizes = [len(v["grid_search"]) for v in spec.param_space.values() if isinstance(v, Mapping) and "grid_search" in v]
    return spec.num_samples * int(np.prod(sizes, dtype=np.int64))


# -- one trial ----------------------------------------------------------------------------------------


def trial_config(spec: SweepSpec, params: Mapping[str, Any]) -> dict[str, Any]:
    """The agents.train YAML of one trial: the sweep's train_config with the trial's parameters applied."""
    data = load_yaml_file(spec.train_config)
    hp = data[spec.env_id]
    agents = data.setdefault("agents", {}) or {}
    data["agents"] = agents
    # the trial's YAML lives in its run folder, whose name is no algorithm: say it
    agents["algo"] = spec.algo
    if spec.n_timesteps is not None:
        hp["n_timesteps"] = spec.n_timesteps
    for key, val in params.items():
        if key.startswith("agents."):
            agents[key[7:]] = val
        else:
            hp[key] = val
    return data


def train_run(config: Path, run_dir: Path, callback, resume: Path | None = None) -> Path:
    """The sweep's one call into agents.train: train a run folder, with ``callback`` as a progress hook."""
    from agents.train import train

    return train(config, out=run_dir, resume=resume, progress_bar=False, verbose=0, callbacks=[callback])


def _eval_env(spec: SweepSpec, data: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    """The trials' evaluation env id and gym.make keyword arguments (the training env's env_kwargs)."""
    env_id = spec.evaluation["env"] or (data.get("agents") or {}).get("eval_env") or spec.env_id
    return env_id, parse_kwargs(data[spec.env_id].get("env_kwargs"), "env_kwargs")


def evaluate_folder(folder: Path, spec: SweepSpec, data: Mapping[str, Any]) -> dict[str, Any]:
    """Run the selection episodes of the policy in ``folder`` (model.zip, vecnormalize.npz, config.yaml)."""
    from agents.evaluate import evaluate
    from agents.policy import PPOPolicy

    env_id, kwargs = _eval_env(spec, data)
    pol = PPOPolicy(folder, name="trial")
    ev = spec.evaluation
    results, records = evaluate(
        [pol], ev["episodes"], [env_id], env_kwargs=kwargs, figures=False, verbose=False, seed_offset=ev["seed_offset"]
    )
    s = dict(results[env_id]["trial"])
    s.pop("wall_s", None)
    s["episode_delta_v"] = [r.delta_v_over_c for r in records[env_id]["trial"]]
    s["eval_env"] = env_id
    return s


def _snapshot(model, run_dir: Path) -> Path:
    """model.zip, vecnormalize.npz and config.yaml of the current model in a new temporary folder."""
    d = Path(tempfile.mkdtemp(prefix="sweep-ckpt-"))
    model.save(d / "model.zip")
    vn = model.get_vec_normalize_env()
    if vn is not None:
        from agents.artifacts import NormalizationStats

        NormalizationStats.from_vecnormalize(vn).save(d / "vecnormalize.npz")
    shutil.copy(run_dir / "config.yaml", d / "config.yaml")
    return d


def _reporter(spec: SweepSpec, data: Mapping[str, Any], run_dir: Path, report: Callable[[dict, Path], None]):
    """An SB3 callback: every evaluation.every env steps, evaluate the current policy and report it."""
    from stable_baselines3.common.callbacks import BaseCallback

    every = int(spec.evaluation["every"])

    class TuneReport(BaseCallback):
        def _on_training_start(self) -> None:
            self.next_at = (self.num_timesteps // every + 1) * every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_at:
                self.next_at += every
                snap = _snapshot(self.model, run_dir)
                try:
                    metrics = evaluate_folder(snap, spec, data)
                    report({"timesteps": int(self.num_timesteps), "final": False, **metrics}, snap)
                finally:
                    shutil.rmtree(snap, ignore_errors=True)
            return True

    return TuneReport()


def run_trial(
    spec: SweepSpec,
    params: Mapping[str, Any],
    run_dir: str | Path,
    report: Callable[[dict, Path], None],
    resume_from: str | Path | None = None,
) -> dict[str, Any]:
    """One trial: train the run folder, reporting intermediate evaluations, then evaluate the final model.

    Parameters
    ----------
    report : callable(metrics, folder)
        Called at every evaluation with the metrics and a folder holding the model to checkpoint
        (``tune.report`` in a sweep; a list's append for a serial run).
    resume_from : path, optional
        A checkpoint folder of this trial (model.zip, vecnormalize.npz) to continue from.

    Returns
    -------
    dict
        The final report's metrics.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    data = trial_config(spec, params)
    cfg = run_dir / "trial_config.yaml"
    write_text_atomic(cfg, yaml.safe_dump(data, sort_keys=False))
    resume = None
    if resume_from is not None:
        # agents.train resumes from model.zip with vecnormalize.npz beside it
        keep = run_dir / "resumed_from"
        shutil.rmtree(keep, ignore_errors=True)
        shutil.copytree(resume_from, keep)
        resume = keep / "model.zip"
    train_run(cfg, run_dir, _reporter(spec, data, run_dir, report), resume)
    meta = read_json(run_dir / "meta.json")
    final = {"timesteps": int(meta["timesteps"]), "final": True, **evaluate_folder(run_dir, spec, data)}
    final.update(wall_time_s=meta["wall_time_s"], steps_per_s=meta["steps_per_s"], run_dir=str(run_dir))
    write_json_atomic(run_dir / "sweep_result.json", {"params": dict(params), **final}, indent=1)
    report(final, run_dir)
    return final


def trial(config: dict[str, Any], spec: SweepSpec, runs_dir: str) -> None:
    """The Tune trainable: one :func:`run_trial`, reported with tune.report and checkpoints."""
    import ray
    from ray import tune

    node = ray.get_runtime_context().get_node_id()

    def report(metrics: dict, folder: Path) -> None:
        ckpt = Path(tempfile.mkdtemp(prefix="sweep-tune-"))
        try:
            for name in ("model.zip", "vecnormalize.npz", "config.yaml"):
                if (folder / name).exists():
                    shutil.copy(folder / name, ckpt / name)
            tune.report({**metrics, "node_id": node}, checkpoint=tune.Checkpoint.from_directory(str(ckpt)))
        finally:
            shutil.rmtree(ckpt, ignore_errors=True)

    run_dir = Path(runs_dir) / tune.get_context().get_trial_name()
    ckpt = tune.get_checkpoint()
    if ckpt is None:
        run_trial(spec, config, run_dir, report)
        return
    with ckpt.as_directory() as d:
        run_trial(spec, config, run_dir, report, resume_from=d)


# -- the sweep ----------------------------------------------------------------------------------------


def run_sweep(
    config: str | Path,
    out: str | Path | None = None,
    address: str | None = None,
    resume: bool = False,
    num_cpus: int | None = None,
    callbacks: list | None = None,
    trainable: Callable[..., None] | None = None,
) -> dict[str, Any]:
    """Run (or, with ``resume``, continue) a sweep; write the results table; return it as a dict.

    ``callbacks``: Ray Tune callbacks (``ray.tune.Callback``) added to the run. ``trainable``: the
    function Tune runs per trial, called as ``trainable(config, spec=..., runs_dir=...)`` (default
    :func:`trial`; the tests give one whose worker dies). A trial whose worker dies (or that raises)
    is restarted once from its last checkpoint (``FailureConfig(max_failures=1)``); one that fails
    again is a row of ``failed`` in the table, with its error, and every finished trial is kept.
    """
    prepare_embedded(address)  # before Ray is imported
    from ray import tune

    spec = load_sweep(config)
    outp = Path(out or Path("runs") / "sweeps" / spec.name).resolve()
    storage = outp / "tune"
    exp = storage / spec.name
    if resume and not tune.Tuner.can_restore(str(exp)):
        raise SweepError(f"--resume: no sweep to resume in {exp}")
    if not resume and exp.exists():
        raise SweepError(f"{exp} exists: continue it with --resume, or choose another --out")
    wrapped = tune.with_resources(
        tune.with_parameters(trainable or trial, spec=spec, runs_dir=str(outp / "runs")), {"cpu": spec.cpus_per_trial}
    )
    started = start_ray(address, num_cpus)
    try:
        if resume:
            tuner = tune.Tuner.restore(str(exp), wrapped, resume_unfinished=True, resume_errored=True)
        else:
            search_alg = None
            if spec.search_alg:
                kw = dict(spec.search_alg)
                search_alg = tune.create_searcher(kw.pop("name"), metric=spec.metric, mode=spec.mode, **kw)
            tuner = tune.Tuner(
                wrapped,
                param_space=search_space(spec),
                tune_config=tune.TuneConfig(
                    metric=spec.metric,
                    mode=spec.mode,
                    num_samples=spec.num_samples,
                    search_alg=search_alg,
                    max_concurrent_trials=spec.max_concurrent_trials,
                ),
                run_config=tune.RunConfig(
                    name=spec.name,
                    storage_path=str(storage),
                    callbacks=callbacks,
                    checkpoint_config=tune.CheckpointConfig(num_to_keep=2),
                    failure_config=tune.FailureConfig(max_failures=MAX_TRIAL_RETRIES),
                    verbose=1,
                ),
            )
        grid = tuner.fit()
    finally:
        if started:
            import ray

            ray.shutdown()
    trials, failed = [], []
    for r in grid:
        params = {k: r.config[k] for k in sorted(r.config)}
        if r.error is not None:
            failed.append({"params": params, "error": _one_line(r.error), "path": r.path})
        elif r.metrics and r.metrics.get("final"):
            trials.append({"params": params, "metrics": dict(r.metrics)})
        # else: not finished (a stopped sweep): neither row; --resume continues it
    table = aggregate(trials, n_expected=n_trials(spec))
    table["failed"] = failed
    outp.mkdir(parents=True, exist_ok=True)
    write_text_atomic(outp / "results.json", json.dumps(table, indent=1, default=str))
    write_text_atomic(outp / "results.md", markdown(table))
    return table


def _one_line(error: BaseException) -> str:
    """A failed trial's error in one line: its type and first line (Tune's own record keeps the traceback)."""
    first = next((ln for ln in str(error).splitlines() if ln.strip()), "")
    return f"{type(error).__name__}: {first}"[:300]


def aggregate(trials: list[dict[str, Any]], n_expected: int | None = None) -> dict[str, Any]:
    """Group finished trials by their parameters except the training seed; IQM and mean over seeds.

    Each trial's score is its final ``delta_v_mean`` on the selection episodes. Groups after the first get the paired
    difference to the first group over the seeds both have.
    """
    from agents.stats import iqm_interval, mean_interval, paired_difference

    groups: dict[str, list[dict[str, Any]]] = {}
    for t in trials:
        key = json.dumps({k: v for k, v in t["params"].items() if k != SEED_KEY}, sort_keys=True, default=str)
        groups.setdefault(key, []).append(t)
    rows = []
    first: dict[Any, float] | None = None
    for key, ts in groups.items():
        ts.sort(key=lambda t: str(t["params"].get(SEED_KEY)))
        by_seed = {t["params"].get(SEED_KEY): float(t["metrics"]["delta_v_mean"]) for t in ts}
        scores = np.array(list(by_seed.values()))
        row: dict[str, Any] = {
            "params": json.loads(key),
            "seeds": list(by_seed),
            "runs": len(ts),
            "delta_v_iqm": iqm_interval(scores).as_dict(),
            "delta_v_mean": mean_interval(scores).as_dict(),
            "violations": int(sum(t["metrics"]["violations"] for t in ts)),
            "episodes": int(sum(t["metrics"]["episodes"] for t in ts)),
            "run_dirs": [t["metrics"].get("run_dir") for t in ts],
        }
        if first is None:
            first = by_seed
        else:
            common = [s for s in by_seed if s in first]
            if common:
                diff, wins = paired_difference([by_seed[s] for s in common], [first[s] for s in common])
                row["vs_first"] = {**diff.as_dict(), "probability_of_improvement": wins, "seeds": common}
        rows.append(row)
    return {"groups": rows, "trials": trials, "finished": len(trials), "expected": n_expected}


def markdown(table: dict[str, Any]) -> str:
    """The aggregated table as markdown."""
    lines = [
        f"{table['finished']} of {table['expected']} trials finished. Score: each run's mean Delta v/c over the "
        "selection episodes; IQM and mean over training seeds with 95 % bootstrap intervals.",
        "",
        "| parameters | seeds | Delta v/c IQM [95 % CI] | mean [95 % CI] | violations / episodes "
        "| vs first: mean diff [CI], P(better) |",
        "|---|---|---|---|---|---|",
    ]
    for g in table["groups"]:
        iq, mn = g["delta_v_iqm"], g["delta_v_mean"]
        vs = g.get("vs_first")
        vs_txt = ""
        if vs:
            vs_txt = f"{vs['point']:+.4g} [{vs['low']:+.4g}, {vs['high']:+.4g}], {vs['probability_of_improvement']:.2f}"
        params = ", ".join(f"{k}={v}" for k, v in g["params"].items()) or "(base config)"
        lines.append(
            f"| {params} | {len(g['seeds'])} | {iq['point']:.5f} [{iq['low']:.5f}, {iq['high']:.5f}] "
            f"| {mn['point']:.5f} [{mn['low']:.5f}, {mn['high']:.5f}] | {g['violations']} / {g['episodes']} | {vs_txt} |"
        )
    lines += ["", "| trial run folder | seed | Delta v/c (selection mean) | node |", "|---|---|---|---|"]
    for t in table["trials"]:
        m = t["metrics"]
        seed = t["params"].get(SEED_KEY)
        lines.append(f"| {m.get('run_dir')} | {seed} | {m['delta_v_mean']:.5f} | {m.get('node_id', '')} |")
    failed = table.get("failed", [])
    if failed:
        lines += ["", f"{len(failed)} trial(s) failed (each retried {MAX_TRIAL_RETRIES} time(s)); Tune's record "
                  "has the traceback:", "", "| parameters | error | Tune record |", "|---|---|---|"]
        for f in failed:
            params = ", ".join(f"{k}={v}" for k, v in f["params"].items())
            lines.append(f"| {params} | {f['error'].replace('|', '/')} | {f['path']} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    from mdep_env.cli_errors import ArgumentParser, bounded_int

    ap = ArgumentParser(prog="python -m agents.sweep", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", required=True, help="sweep YAML, e.g. configs/sweeps/tiny.yaml")
    ap.add_argument("--address", default=None, help="attach to a running Ray cluster: auto, HOST:PORT or ray://HOST:PORT")
    ap.add_argument("--out", default=None, help="sweep folder (default runs/sweeps/<name>); shared storage on a cluster")
    ap.add_argument("--resume", action="store_true", help="continue the sweep stored in --out")
    ap.add_argument("--num-cpus", type=bounded_int(1, 4096), default=None, help="CPUs of the embedded Ray (default: all)")
    a = ap.parse_args(argv)
    prepare_embedded(a.address)  # before Ray is imported
    try:
        import ray  # noqa: F401
    except ImportError:
        print("agents.sweep: Ray is not installed: pip install 'mdep-env[ray]'", file=sys.stderr)
        return 2
    try:
        table = run_sweep(a.config, a.out, a.address, a.resume, a.num_cpus)
    except SweepError as exc:
        print(f"agents.sweep: {exc}", file=sys.stderr)
        return 2
    print(markdown(table))
    return 0 if table["finished"] == table["expected"] else 1


if __name__ == "__main__":
    from mdep_env.cli_errors import run_command

    sys.exit(run_command(main, "python -m agents.sweep"))
