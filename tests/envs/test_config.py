"""Configuration errors name the field and its allowed range."""

from __future__ import annotations

import re

import pytest

from mdep_env.envs.mdep import MDEPEnv, load_env_scenario
from mdep_env.scenario import ScenarioError


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"control_interval_s": 0.0}, r"env\.control_interval_s = 0.0 is out of range; allowed \(0, 500\]"),
        ({"control_interval_s": "often"}, r"env\.control_interval_s = 'often' must be a number"),
        ({"spectrum_bins": 0}, r"env\.spectrum_bins = 0 is out of range; allowed \[1, 64\]"),
        ({"spectrum_bins": 2.5}, r"env\.spectrum_bins = 2.5 must be an integer"),
        ({"clip_actions": "yes"}, r"env\.clip_actions = 'yes' must be a boolean"),
        ({"thermal_penalty": -1}, r"env\.thermal_penalty = -1 is out of range; allowed \[0, 1e\+06\]"),
        ({"cutoff_ratio_range": [0.6, 0.5]}, r"env\.cutoff_ratio_range .* low < high"),
        (
            {"cutoff_ratio_range": [0.2, 11.0]},
            r"env\.cutoff_ratio_range\[1\] = 11.0 is out of range; allowed \[0, 10\]",
        ),
        ({"power_fraction_range": 1.0}, r"env\.power_fraction_range = 1.0 must be a pair"),
        ({"focus_defocus_max": 0.9}, r"env\.focus_defocus_max = 0.9 is out of range; allowed \(0, 0.5\]"),
        ({"info_ledger": "sometimes"}, r"env\.info_ledger = 'sometimes' is not allowed"),
        ({"fixed": {"thrust": 1.0}}, r"env\.fixed has unknown control 'thrust'"),
        (
            {"fixed": {"power_fraction": 2.0}},
            r"env\.fixed: launch\.power_fraction = 2.0 is out of range; allowed \[0.0, 1.0\]",
        ),
        ({"randomization": {"q0": -0.1}}, r"randomization\.q0 = -0.1 is out of range; allowed \[0, 1\)"),
        ({"randomization": {"mass": 0.1}}, r"unknown randomization key"),
        ({"randomization": {"payload_ratio": [2.0, 1.0]}}, r"randomization\.payload_ratio .* low <= high"),
        ({"overrides": {"thermal.limit_K": 1e6}}, r"thermal\.limit_K = 1000000.0 is out of range"),
        ({"overrides": {"env": 3}}, r"needs a field"),
        ({"overrides": {"sail.colour": "red"}}, r"unknown scenario key 'sail\.colour'"),
        ({"render_mode": "human"}, r"render_mode = 'human' is not supported"),
        (
            {"scenario": "seed", "randomization": {"absorptance": 0.1}},
            r"randomization\.absorptance needs a sail",
        ),
    ],
)
def test_bad_arguments_name_the_field(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        MDEPEnv(**kwargs)


def test_options_precedence_kwargs_over_overrides_over_scenario():
    env = MDEPEnv(overrides={"env.spectrum_bins": 4})
    assert env.options["spectrum_bins"] == 4
    env = MDEPEnv(overrides={"env.spectrum_bins": 4}, spectrum_bins=2)
    assert env.options["spectrum_bins"] == 2
    assert MDEPEnv().options["spectrum_bins"] == 8  # the scenario's env section
    assert MDEPEnv().n_steps == 100  # control interval t_F / 100


def test_env_sections_in_yaml_are_validated(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("name: bad\nenv:\n  spectrum_bins: 100\n")
    with pytest.raises(ScenarioError, match=r"env\.spectrum_bins = 100 is out of range"):
        MDEPEnv(str(p))
    p.write_text("name: bad\nenv:\n  speed: 3\n")
    with pytest.raises(ScenarioError, match="unknown env option"):
        MDEPEnv(str(p))
    s = load_env_scenario("mdep_default", {"randomization.q0": 0.2, "laser.power_W": 4e10})
    assert s.extra["randomization"] == {"q0": 0.2} and s.laser.power_W == 4e10


def test_env_sections_are_validated_when_the_scenario_loads(tmp_path):
    """Without building the env: `mdep simulate` of a file with a bad env section fails too, naming the line."""
    from mdep_env.scenario import load_scenario

    p = tmp_path / "bad.yaml"
    p.write_text("name: bad\nenv:\n  spectrum_bins: 4\n  speed: 3\n")
    with pytest.raises(ScenarioError, match=r"bad\.yaml:4: unknown env option\(s\) \['speed'\]"):
        load_scenario(str(p))
    p.write_text("name: bad\nrandomization:\n  q0: 1.5\n")
    with pytest.raises(ScenarioError, match=r"bad\.yaml:3: randomization\.q0 = 1\.5 is out of range"):
        load_scenario(str(p))
    s = load_scenario("seed", {"env.info_ledger": "step", "randomization.payload_ratio": [0.0, 2.0]})
    assert s.extra == {"env": {"info_ledger": "step"}, "randomization": {"payload_ratio": [0.0, 2.0]}}


def test_scenario_layer_checks_the_randomization_form_and_the_env_loader_its_budget(tmp_path):
    from mdep_env.scenario import load_scenario

    with pytest.raises(ScenarioError, match=r"^randomization\.q0\[0\] = 'wide' must be a number"):
        load_scenario({}, {"randomization.q0": ["wide", 1.0]})  # the form needs no physics
    wide = {"randomization.q0": [1.0, 3.5e7]}
    assert load_scenario({}, wide).extra["randomization"]["q0"] == [1.0, 3.5e7]  # no draw is made here
    with pytest.raises(ScenarioError, match=r"^randomization\.q0 reaches past the solver budget"):
        load_env_scenario({}, wide)
    path = tmp_path / "wide.yaml"
    path.write_text("name: wide\nrandomization:\n  q0: [1.0, 3.5e7]\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match=rf"^{re.escape(str(path))}:3: randomization\.q0 reaches past"):
        load_env_scenario(path)  # the env loader's check is placed in the file like every other error
