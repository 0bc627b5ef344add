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
    # the observation layout's one home is the env's (issue 27): the agents' names are the env's indices
    "agents.controllers.ground": {"mdep_env.envs.layout": ["OBS_BETA", "OBS_ELAPSED", "OBS_LIGHT_TIME", "OBS_T",
                                                           "OBS_T_PEAK_STEP"]},
    "agents.delay_aware": {"mdep_env.envs.layout": ["OBS_ELAPSED", "OBS_LIGHT_TIME"]},
    "mdep_env.envs.observation": {"mdep_env.envs.layout": ["N_HEAD"]},
    # the Ray bootstrap both sweeps share (issue 27's target: mdep_env/parallel.py)
    "mdep_env.sweep": {"mdep_env.parallel": ["prepare_embedded", "ray_node_addresses", "start_ray"]},
    # the numbers behind the seed paper's figures, apart from their drawing
    "mdep_env.figures": {"mdep_env.studies.paper_figures": [
        "CONVENTIONS", "CUTOFFS", "LIMIT_K", "RTOL", "SPECTRA_Q0_OVER_LREL", "cutoff_data", "diffraction_data",
        "merit_claims", "merit_data", "p_over_pinst_data", "photon_conservation", "q0_independence",
        "reflectance_data", "robustness_data", "spectra_data"]},
}


def test_the_thermal_package_names_every_name_of_both_halves() -> None:
    # mdep_env.physics.thermal was one module: every public name of its two halves is importable from it
    import mdep_env.physics.thermal as thermal
    import mdep_env.physics.thermal.radiation as radiation
    import mdep_env.physics.thermal.sail_models as sail_models

    assert set(thermal.__all__) == set(radiation.__all__) | set(sail_models.__all__)
    for half in (radiation, sail_models):
        for name in half.__all__:
            assert getattr(thermal, name) is getattr(half, name), name
    assert {"seed_band_model", "multilayer_sail_optics", "SailThermalOptics", "SEED_ABSORPTANCE_IN_BAND",
            "ThermalTable", "temperature_from_table", "EmissionModel", "absorbed_power_W"} <= set(thermal.__all__)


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
    # one class per idea: the constant protocol under its old name
    import agents.controllers.constant

    assert agents.baselines.ConstantProtocol is agents.controllers.constant.Constant
    assert agents.baselines.CACHE_PATH == agents.cache.BASELINES_PATH
