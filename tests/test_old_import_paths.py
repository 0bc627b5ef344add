"""The paths moved to ``mdep_env.core`` keep working for one release, as the very same objects."""

from __future__ import annotations

import mdep_env.core.constants as core_constants
import mdep_env.core.errors as core_errors
import mdep_env.core.mirrors as core_mirrors
import mdep_env.physics.constants as old_constants
import mdep_env.physics.mirrors as old_mirrors
import mdep_env.scenario as scenario


def test_old_paths_re_export_the_core_objects() -> None:
    for name in old_constants.__all__:
        assert getattr(old_constants, name) is getattr(core_constants, name)
    for name in old_mirrors.__all__:
        assert getattr(old_mirrors, name) is getattr(core_mirrors, name)
    assert scenario.ScenarioError is core_errors.ScenarioError
    assert scenario.short_repr is core_errors.short_repr


def test_old_paths_name_every_public_core_name() -> None:
    defined = {n for n, v in vars(core_mirrors).items()
               if not n.startswith("_") and getattr(v, "__module__", None) == core_mirrors.__name__}
    kinds = {n for n in vars(core_mirrors) if n.startswith("KIND_")}
    assert defined | kinds == set(old_mirrors.__all__)
    assert {n for n in vars(core_constants) if n.isupper()} == set(old_constants.__all__)


# agents' names that moved to their one home (issue 27): old path -> new module, the same objects
AGENT_MOVES = {
    "agents.common": {
        "agents.controllers.ground": ["OBS_BETA", "OBS_ELAPSED", "OBS_LIGHT_TIME", "OBS_T", "OBS_T_PEAK_STEP",
                                      "EpisodeRecord", "Policy", "cutoff_threshold", "finish_record", "run_episode"],
        "agents.wrappers": ["MARGIN_HI", "MARGIN_LO", "StructuredActionWrapper", "structured_to_controls"],
    },
    "agents.baselines": {
        "agents.controllers.thermostat": ["FeedbackHeuristic"],
        "agents.controllers.open_loop": ["OPEN_LOOP_EDGES", "OpenLoopSchedule", "control_step", "edge_steps",
                                         "open_loop", "optimise_open_loop", "schedule_segment"],
    },
    "agents.policy": {
        "agents.controllers.learned": ["SHIPPED_POLICIES_DIR", "model_hyperparameters", "run_hyperparameters"],
    },
    "agents.train_config": {"agents.algorithms": ["ConfigError", "algo_kwargs"]},
}


def test_agents_old_paths_are_the_same_objects() -> None:
    import importlib

    import agents.baselines
    import agents.cache

    for old, homes in AGENT_MOVES.items():
        old_module = importlib.import_module(old)
        for home, names in homes.items():
            new_module = importlib.import_module(home)
            for name in names:
                assert getattr(old_module, name) is getattr(new_module, name), (old, name)
    assert agents.baselines.load_cache is agents.cache.load_baselines
    assert agents.baselines.CACHE_PATH == agents.cache.BASELINES_PATH
