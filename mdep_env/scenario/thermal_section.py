"""The ``thermal`` section of a scenario: its keys, defaults and validation (no physics needed).

The thermal model built from it lives in :mod:`mdep_env.physics.sail_thermal`; see ``docs/thermal.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from mdep_env.core.errors import ScenarioError

__all__ = ["THERMAL_DEFAULTS", "thermal_config"]

THERMAL_DEFAULTS: dict[str, Any] = {"model": "band", "variant": "nominal", "absorptance_in_band": None,
                                    "emissivity_ir": 0.9, "limit_K": 1000.0, "failure_K": 1500.0,
                                    "emitter_nm": 1000.0, "emitter_extra_k": 1e-6, "combine": "two_part"}
"""Every key of the ``thermal`` section with its default (see :mod:`mdep_env.physics.sail_thermal`)."""


def _num(cfg: dict, key: str, lo: float, hi: float) -> float:
    val = cfg[key]
    try:
        x = float(val)
    except (TypeError, ValueError):
        raise ScenarioError(f"thermal.{key} = {val!r} must be a number; allowed [{lo}, {hi}]") from None
    if not (lo <= x <= hi) or math.isnan(x):
        raise ScenarioError(f"thermal.{key} = {val!r} is out of range; allowed [{lo}, {hi}]")
    return x


def thermal_config(raw: Mapping[str, Any] | None) -> dict[str, Any]:
    """The validated ``thermal`` section ``raw`` merged onto :data:`THERMAL_DEFAULTS`."""
    raw = raw or {}
    unknown = set(raw) - set(THERMAL_DEFAULTS)
    if unknown:
        raise ScenarioError(f"unknown thermal key(s) {sorted(unknown)}; known: {sorted(THERMAL_DEFAULTS)}")
    cfg = {**THERMAL_DEFAULTS, **raw}
    if cfg["model"] not in ("band", "grey", "multilayer"):
        raise ScenarioError(
            f"thermal.model = {cfg['model']!r} is not allowed; allowed 'band', 'grey', 'multilayer'")
    if cfg["combine"] not in ("two_part", "full"):
        raise ScenarioError(f"thermal.combine = {cfg['combine']!r} is not allowed; allowed 'two_part', 'full'")
    cfg["emitter_nm"] = _num(cfg, "emitter_nm", 1.0, 1e5)
    cfg["emitter_extra_k"] = _num(cfg, "emitter_extra_k", 0.0, 1.0)
    if cfg["variant"] not in ("nominal", "low"):
        raise ScenarioError(f"thermal.variant = {cfg['variant']!r} is not allowed; allowed 'nominal', 'low'")
    if cfg["absorptance_in_band"] is not None:
        cfg["absorptance_in_band"] = _num(cfg, "absorptance_in_band", 0.0, 1.0)
    cfg["emissivity_ir"] = _num(cfg, "emissivity_ir", 1e-6, 1.0)
    cfg["limit_K"] = _num(cfg, "limit_K", 3.0, 5000.0)
    cfg["failure_K"] = _num(cfg, "failure_K", cfg["limit_K"], 1e5)
    return cfg
