"""Kept for one release: the names of this module moved to their homes (import them from there).

* the env-side policy interface :class:`Policy`, :class:`EpisodeRecord`, the runner
  :func:`run_episode`, :func:`cutoff_threshold` and the observation indices: :mod:`agents.controllers.ground`;
* :class:`StructuredActionWrapper` and :func:`structured_to_controls`: :mod:`agents.wrappers`
  (``agents.common.StructuredActionWrapper`` in a config still loads it).
"""

from __future__ import annotations

from agents.controllers.ground import (
    OBS_BETA,
    OBS_ELAPSED,
    OBS_LIGHT_TIME,
    OBS_T,
    OBS_T_PEAK_STEP,
    EpisodeRecord,
    Policy,
    cutoff_threshold,
    finish_record,
    run_episode,
)
from agents.wrappers import MARGIN_HI, MARGIN_LO, StructuredActionWrapper, structured_to_controls

__all__ = [
    "MARGIN_HI",
    "MARGIN_LO",
    "OBS_BETA",
    "OBS_ELAPSED",
    "OBS_LIGHT_TIME",
    "OBS_T",
    "OBS_T_PEAK_STEP",
    "EpisodeRecord",
    "Policy",
    "StructuredActionWrapper",
    "cutoff_threshold",
    "finish_record",
    "run_episode",
    "structured_to_controls",
]
