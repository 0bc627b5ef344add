"""Every test gets its own user cache and log folder: generated data (oracle results, tunings, internal-error
logs, agents.cache) never reaches the real ones, and no test sees another's."""

import pytest


@pytest.fixture(autouse=True)
def _isolated_user_folders(tmp_path_factory, monkeypatch):
    root = tmp_path_factory.mktemp("user")
    monkeypatch.setenv("XDG_CACHE_HOME", str(root / "cache"))
    monkeypatch.setenv("XDG_STATE_HOME", str(root / "state"))
