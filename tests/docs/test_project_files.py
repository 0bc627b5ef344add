"""Project basics a user looks for first: LICENSE, CITATION.cff, CHANGELOG.md, ``mdep --version``, the frame's title."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import jsonschema
import numpy as np
import yaml

import mdep_env  # noqa: F401  (registers the ids)

ROOT = Path(__file__).resolve().parents[2]
_TOML = (ROOT / "pyproject.toml").read_text()
PYPROJECT = {k: re.search(rf'^{k} = "(.+)"$', _TOML, re.M).group(1) for k in ("version", "license")}
SCHEMA = ROOT / "tests" / "data" / "cff-1.2.0.schema.json"  # the Citation File Format 1.2.0 schema, as cffconvert ships it


def test_license_is_the_mit_text_pyproject_names():
    text = (ROOT / "LICENSE").read_text()
    assert PYPROJECT["license"] == "MIT"
    assert text.startswith("MIT License") and "WITHOUT WARRANTY OF ANY KIND" in text


def test_citation_is_schema_valid_and_names_this_version_and_the_paper():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    # the schema is JSON Schema draft 07; dates would be parsed by YAML, so compare as JSON values
    jsonschema.validate(json.loads(json.dumps(cff, default=str)), json.loads(SCHEMA.read_text()))
    assert cff["version"] == PYPROJECT["version"]
    assert cff["license"] == PYPROJECT["license"]
    paper = cff["references"][0]
    assert "2508.12442" in paper["doi"] and paper["authors"][0]["family-names"] == "Lorenzi"


def test_changelog_has_this_version():
    text = (ROOT / "CHANGELOG.md").read_text()
    assert f"## [{PYPROJECT['version']}]" in text


def test_mdep_version_prints_the_package_version():
    out = subprocess.run([sys.executable, "-m", "mdep_env.cli", "--version"], capture_output=True, text=True,
                         check=True, timeout=60)
    assert out.stdout.strip() == f"mdep-env {PYPROJECT['version']}"


def test_frame_title_names_the_env_id_and_the_limits_are_labelled():
    env = gym.make("MDEP-Delayed-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    frame = env.render()
    r = env.unwrapped._renderer
    assert frame.ndim == 3
    assert r.fig.get_suptitle().startswith("MDEP-Delayed-v0")
    assert "mdep_default" not in r.fig.get_suptitle()
    # the user's overrides merge over the task's own: still the task, with overrides
    other = gym.make("MDEP-Delayed-v0", overrides={"launch.t_final_s": 20.0}).unwrapped
    assert other._title == "MDEP-Delayed-v0 with overrides"
    # a task whose own overrides were replaced is no longer that task, and says so
    other = gym.make("MDEP-Delayed-v0", task_overrides={}).unwrapped
    assert other._title == "MDEP-v0 with randomization, task_overrides, telemetry_delay"
    labels = r.ax_temp.get_legend_handles_labels()[1]
    assert "limit 1000 K" in labels and any(lab.startswith("failure") for lab in labels)
    ctl = r.ax_ctl.get_legend_handles_labels()[1]
    assert "laser power / P0" in ctl and "M_DE cut-off w_c / w_L" in ctl
    env.close()
