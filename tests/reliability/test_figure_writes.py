"""Figures (PNG, GIF) are written atomically: a write that fails leaves the previous file intact, no temporary left.

The disk is "full" for a subprocess through ``RLIMIT_FSIZE`` (as in ``test_full_disk.py``); every
figure writer of the project goes through :mod:`mdep_env.safe_io`, which the static check below keeps so.
"""

from __future__ import annotations

import ast
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

LIMITED = """
import resource, signal, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
{warm}
fig, ax = plt.subplots(figsize=(8, 6))
ax.imshow(np.random.default_rng(0).random((400, 400)))  # noise: a PNG far above the limit
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))
{body}
"""

WRITERS = {
    "save_figure_atomic": ("from mdep_env.safe_io import save_figure_atomic",
                           "save_figure_atomic(fig, TARGET, dpi=100)", "fig.png"),
    "figures._save": ("from mdep_env.figures import _save", "_save(fig, TARGET)", "fig.png"),
    "animation.write_gif": ("from mdep_env.animation import write_gif",
                            "write_gif([(np.random.default_rng(i).random((200, 200, 3)) * 255).astype(np.uint8)"
                            " for i in range(4)], TARGET)", "episode.gif"),
}


@pytest.mark.parametrize("writer", sorted(WRITERS))
def test_a_figure_write_past_the_disk_leaves_the_previous_file(tmp_path, writer):
    warm, call, name = WRITERS[writer]
    target = tmp_path / name
    target.write_bytes(b"previous figure")
    body = f"TARGET = {str(target)!r}\n{call}"
    code = LIMITED.format(warm=warm + ("\nimport imageio.v3" if "gif" in name else ""), body=body)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode != 0 and "File too large" in r.stderr, r.stderr[-2000:]
    assert target.read_bytes() == b"previous figure"
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_an_atomic_write_gets_the_mode_a_plain_open_would_give(tmp_path):
    """mkstemp's temporary file is private (0600); the file renamed into place must not be."""
    from mdep_env.safe_io import write_text_atomic

    umask = os.umask(0o022)
    os.umask(umask)  # this process's umask (unchanged since mdep_env.safe_io was imported)
    new = write_text_atomic(tmp_path / "new.txt", "x")
    assert stat.S_IMODE(new.stat().st_mode) == 0o666 & ~umask
    kept = tmp_path / "kept.txt"
    kept.write_text("old")
    kept.chmod(0o640)
    write_text_atomic(kept, "new")
    assert stat.S_IMODE(kept.stat().st_mode) == 0o640 and kept.read_text() == "new"


def _calls(tree: ast.AST, attr: str) -> list[ast.Call]:
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute)
            and n.func.attr == attr]


def test_every_figure_and_text_write_in_the_package_goes_through_safe_io():
    """``savefig``/``imwrite`` only into memory or an ``atomic_path`` temporary; no ``write_text``/``write_bytes``
    (in the package and in the scripts that write the docs)."""
    bad = []
    for folder in ("mdep_env", "agents", "docs"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path.name == "safe_io.py":
                continue
            tree = ast.parse(path.read_text(encoding="utf-8"))
            for call in _calls(tree, "savefig") + _calls(tree, "imwrite"):
                first = call.args[0] if call.args else None
                if not (isinstance(first, ast.Name) and first.id in ("buf", "tmp")):
                    bad.append(f"{path.relative_to(ROOT)}:{call.lineno} {call.func.attr}")
            for call in _calls(tree, "write_text") + _calls(tree, "write_bytes"):
                bad.append(f"{path.relative_to(ROOT)}:{call.lineno} {call.func.attr}")
    assert not bad, bad
