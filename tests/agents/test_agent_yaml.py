"""The agents' YAML readers (training configs, sweeps, run folders) are the bounded loader's."""

from __future__ import annotations

import pytest

from agents.policy import run_hyperparameters
from agents.sweep import SweepError, load_sweep
from agents.train_config import ConfigError, load_config

BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{k}: &{k} [{', '.join(['*' + p] * 10)}]\n" for p, k in zip("abcdefgh", "bcdefghi", strict=True)
)
DUPLICATE = "MDEP-v0:\n  n_envs: 1\n  n_envs: 2\n"


@pytest.mark.parametrize(("text", "why"), [(BOMB, "alias"), (DUPLICATE, "duplicated key")])
def test_training_config_is_read_bounded(tmp_path, text, why):
    f = tmp_path / "c.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=why) as e:
        load_config(f)
    assert "\n" not in str(e.value) and len(str(e.value)) < 400


@pytest.mark.parametrize(("text", "why"), [(BOMB, "alias"), (DUPLICATE, "duplicated key")])
def test_sweep_file_is_read_bounded(tmp_path, text, why):
    f = tmp_path / "s.yaml"
    f.write_text(text)
    with pytest.raises(SweepError, match=why):
        load_sweep(f)


def test_run_folder_config_is_read_bounded(tmp_path):
    f = tmp_path / "config.yaml"
    f.write_text(DUPLICATE)
    with pytest.raises(ValueError, match="duplicated key"):
        run_hyperparameters(f)


def test_a_wrapper_named_by_its_old_path_still_loads():
    # configs and run folders written before the wrappers had one home name them where they were
    from agents.train_config import MOVED_WRAPPERS, _wrapper_class
    from agents.wrappers import SafetyMarginReward, StructuredActionWrapper

    assert _wrapper_class("agents.controllers.learned.SafetyMarginReward") is SafetyMarginReward
    assert _wrapper_class("agents.common.StructuredActionWrapper") is StructuredActionWrapper
    assert {_wrapper_class(new) for new in MOVED_WRAPPERS.values()} == {SafetyMarginReward, StructuredActionWrapper}
