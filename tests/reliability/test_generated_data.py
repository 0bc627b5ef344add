"""Generated data goes to the user cache: the benchmark on new seeds writes nothing inside the package or configs/.

"Read-only install" is checked by an audit hook that records every file the benchmark opens for writing,
renames or creates (root ignores file permissions, so a chmod would prove nothing here); and, in a git
checkout, by ``git status`` before and after.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = """
import json, os, sys
writes = []

def hook(event, args):
    if event == "open":
        path, mode, flags = args
        if isinstance(path, (str, bytes, os.PathLike)) and ((mode and any(c in mode for c in "wax+"))
                                                             or (flags or 0) & (os.O_WRONLY | os.O_RDWR | os.O_CREAT)):
            writes.append(os.fsdecode(path))
    elif event in ("os.rename", "os.replace"):
        writes.append(os.fsdecode(args[1]))
    elif event == "os.mkdir":
        writes.append(os.fsdecode(args[0]))

sys.addaudithook(hook)
import agents.benchmark as b
from agents.controllers.constant import Constant
b.baselines = lambda env_id: {"constant": lambda: Constant(0.7, 0.56)}
rc = b.main(["--tasks", "MDEP-v0", "--episodes", "1", "--seed-offset", sys.argv[1], "--out", sys.argv[2],
             "--runs", sys.argv[3]])
roots = [os.path.realpath(p) for p in sys.argv[4:]]
inside = sorted({w for w in writes if "__pycache__" not in w
                 and any(os.path.realpath(w).startswith(r + os.sep) for r in roots)})
print(json.dumps({"rc": rc, "inside": inside}))
"""


def _git_status() -> str | None:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        return None
    r = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=all"],
                       capture_output=True, text=True)
    return r.stdout if r.returncode == 0 else None


@pytest.mark.slow
def test_the_benchmark_on_new_seeds_writes_only_the_user_cache_and_its_out_folder(tmp_path):
    before = _git_status()
    cache = tmp_path / "cache"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "XDG_CACHE_HOME": str(cache)}
    seed = "19876"  # a held-out seed no shipped oracle entry has
    assert seed not in json.loads((ROOT / "agents" / "oracle_cache" / "MDEP-v0.json").read_text())
    out, runs = tmp_path / "out", tmp_path / "runs"
    package = [ROOT / "agents", ROOT / "mdep_env", ROOT / "configs"]
    r = subprocess.run([sys.executable, "-c", SCRIPT, seed, str(out), str(runs), *map(str, package)],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    report = json.loads(r.stdout.strip().splitlines()[-1])
    assert report["rc"] == 0
    assert report["inside"] == [], report["inside"]
    assert seed in json.loads((cache / "mdep-env" / "oracle" / "MDEP-v0.json").read_text())
    assert (out / "results.json").exists()
    if before is not None:
        assert _git_status() == before


SHIPPED_KINDS = ("oracle", "tuning", "baselines")


def test_configs_hold_only_what_a_person_writes() -> None:
    """Generated results are shipped in agents/<kind>_cache/, not configs/ (YAML a person writes)."""
    assert sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "configs").rglob("*.json")) == []
    for kind in SHIPPED_KINDS:
        assert sorted(p.name for p in (ROOT / "agents" / f"{kind}_cache").glob("*.json")), kind


def test_every_shipped_cache_matches_its_checksums() -> None:
    from agents.artifacts import verify_checksums
    from agents.cache import shipped_dir

    for kind in SHIPPED_KINDS:
        folder = shipped_dir(kind)
        assert verify_checksums(folder) == sorted(p.name for p in folder.iterdir() if p.name != "SHA256SUMS")


def test_an_edited_shipped_copy_is_refused_in_one_line(tmp_path) -> None:
    from agents.artifacts import write_checksums
    from agents.cache import load_layered
    from mdep_env.safe_io import UnsafeInputError

    (tmp_path / "MDEP-v0.json").write_text(json.dumps({"constant": {"power": 0.5}}))
    write_checksums(tmp_path)
    assert load_layered(tmp_path / "MDEP-v0.json", "tuning", "no-such-user-file.json") == {"constant": {"power": 0.5}}
    (tmp_path / "MDEP-v0.json").write_text(json.dumps({"constant": {"power": 0.9}}))
    with pytest.raises(UnsafeInputError, match="does not match SHA256SUMS") as err:
        load_layered(tmp_path / "MDEP-v0.json", "tuning", "no-such-user-file.json")
    assert "\n" not in str(err.value) and "shipped cache" in str(err.value)
    (tmp_path / "SHA256SUMS").unlink()
    with pytest.raises(UnsafeInputError, match="no SHA256SUMS"):
        load_layered(tmp_path / "MDEP-v0.json", "tuning", "no-such-user-file.json")
