"""The registered ids and the keyword arguments each passes to the env: plain data, no Gymnasium.

Kept apart from :mod:`mdep_env.envs.registration` because the env reads it too (to title a
rendered frame with the id it was made as) and registration names the env by its entry point:
one table both import keeps the imports one way.
"""

from __future__ import annotations

from mdep_env.envs.tasks import TASKS

__all__ = ["ENV_IDS"]

ENV_IDS: dict[str, dict[str, object]] = {
    "MDEP-v0": {"scenario": "mdep_default"},
    "MDEP-Seed-v0": {"scenario": "seed"},
    "MDEP-Payload-v0": {"scenario": "mdep_payload"},
    "MDEP-Randomized-v0": {"scenario": "mdep_randomized"},
    **{env_id: t.env_kwargs() for env_id, t in TASKS.items() if env_id != "MDEP-v0"},
}
"""Registered ids and the keyword arguments each one passes to :class:`~mdep_env.envs.mdep.MDEPEnv`
(the benchmark tasks of :mod:`mdep_env.envs.tasks` included)."""
