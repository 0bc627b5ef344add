"""Documents that cannot drift: a fresh run of the cheap generators equals what is committed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_generated_pages_tables_and_figure_numbers_match_a_fresh_run():
    out = subprocess.run([sys.executable, str(ROOT / "docs" / "regenerate.py"), "--check"], capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "generated text files match a fresh run" in out.stdout


def test_every_registered_id_has_a_page_and_a_readme_row():
    from gymnasium.envs.registration import registry

    import mdep_env  # noqa: F401

    readme = (ROOT / "README.md").read_text()
    ids = [i for i in registry if i.startswith("MDEP-")]
    assert len(ids) >= 6
    for env_id in ids:
        assert (ROOT / "docs" / "envs" / f"{env_id}.md").exists()
        assert f"| [`{env_id}`](docs/envs/{env_id}.md) |" in readme
    head = readme.splitlines()[:60]
    assert any("gym.make(" in line for line in head), "gym.make must appear within the README's first 60 lines"
