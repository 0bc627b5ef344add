"""The project's seed ranges, one home: what each range is for (the brief's convention).

* training and tuning: seeds below :data:`SELECTION_SEED_0` (a run's launches ``seed + i``, the tuned
  controllers' seeds 0-15);
* selection: :data:`SELECTION_SEEDS`, 1,000-1,099, to choose between runs, variants or sweep trials;
* held-out evaluation: :data:`HELD_OUT_SEED_0` up, only to report (the benchmark), never to choose.
"""

from __future__ import annotations

__all__ = ["HELD_OUT_SEED_0", "SELECTION_SEEDS", "SELECTION_SEED_0"]

SELECTION_SEED_0 = 1_000
"""First selection seed; training and tuning seeds are below it."""

SELECTION_SEEDS = range(SELECTION_SEED_0, 1_100)
"""The selection seeds, 1,000-1,099."""

HELD_OUT_SEED_0 = 10_000
"""First held-out evaluation seed."""
