"""The configs folder is found in a checkout, in a regular install, or through $MDEP_CONFIG_DIR."""

from __future__ import annotations

import pytest

from mdep_env import config_dir as cd


def test_checkout_configs_hold_the_scenarios_and_mirrors():
    d = cd.config_dir()
    assert (d / "scenarios" / "mdep_default.yaml").is_file()
    assert (d / "mirrors" / "M_DE.yaml").is_file()


def test_installed_copy_is_used_without_a_checkout(tmp_path, monkeypatch):
    monkeypatch.delenv("MDEP_CONFIG_DIR", raising=False)
    (tmp_path / "share" / "scenarios").mkdir(parents=True)
    monkeypatch.setattr(cd, "_REPO", tmp_path / "no-checkout")
    monkeypatch.setattr(cd, "_INSTALLED", tmp_path / "share")
    assert cd.config_dir() == tmp_path / "share"


def test_environment_variable_overrides(tmp_path, monkeypatch):
    monkeypatch.setenv("MDEP_CONFIG_DIR", str(tmp_path))
    assert cd.config_dir() == tmp_path


def test_no_configs_anywhere_names_both_places(tmp_path, monkeypatch):
    monkeypatch.delenv("MDEP_CONFIG_DIR", raising=False)
    monkeypatch.setattr(cd, "_REPO", tmp_path / "a")
    monkeypatch.setattr(cd, "_INSTALLED", tmp_path / "b")
    with pytest.raises(FileNotFoundError, match="MDEP_CONFIG_DIR") as err:
        cd.config_dir()
    assert str(tmp_path / "a") in str(err.value) and str(tmp_path / "b") in str(err.value)
