"""``python -m agents.controllers.tuning``: retune the classical controllers of every task (or some).

The command line of :mod:`agents.controllers.tuning`, kept out of the library because it imports the
controllers it tunes (:mod:`~agents.controllers.constant`, :mod:`~agents.controllers.thermostat`),
which import the library: from here the imports run one way. Results go to the user cache
(:func:`agents.controllers.tuning.save_tuned`); the shipped ``agents/tuning_cache/<task id>.json`` stay as they are.
"""

from __future__ import annotations

from agents.controllers import constant, thermostat
from mdep_env.cli_errors import ArgumentParser, run_command
from mdep_env.envs.tasks import TASKS

PROG = "python -m agents.controllers.tuning"
KINDS = ("best_constant", "thermostat", "predictive_thermostat")


def main(argv: list[str] | None = None) -> int:
    """``python -m agents.controllers.tuning [--tasks ...] [--only ...]``: retune into the user cache.

    The shipped ``agents/tuning_cache/`` stays as it is.
    """
    ap = ArgumentParser(prog=PROG, description=main.__doc__)
    ap.add_argument("--tasks", nargs="+", default=list(TASKS), choices=list(TASKS))
    ap.add_argument("--only", nargs="+", default=list(KINDS), choices=list(KINDS))
    a = ap.parse_args(argv)
    for tid in a.tasks:
        for kind in a.only:
            out = constant.tune(tid) if kind == "best_constant" else thermostat.tune(tid, kind)
            print(tid, kind, out["best"], f"{out['search_s']:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(run_command(main, PROG))
