"""No tracked text file holds a merge's conflict markers (a kernel merge once committed some to CHANGELOG.md)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MARKER = re.compile(r"^(<{7}|>{7})( |$)", re.MULTILINE)
TEXT = (".py", ".md", ".yaml", ".yml", ".toml", ".json", ".sh", ".cff", ".txt", ".ipynb")


def tracked_text_files() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
        names = out.splitlines()
    except (OSError, subprocess.CalledProcessError):  # an installed tree without git: read what is there
        names = [p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*") if p.is_file() and ".venv" not in p.parts]
    return [ROOT / n for n in names if n.endswith(TEXT) and (ROOT / n).is_file()]


def conflicted(paths: list[Path], root: Path = ROOT) -> list[str]:
    return [p.relative_to(root).as_posix() for p in paths if MARKER.search(p.read_text(encoding="utf-8", errors="replace"))]


def test_no_conflict_markers() -> None:
    assert conflicted(tracked_text_files()) == []


def test_the_check_sees_a_marker(tmp_path: Path) -> None:
    bad, good = tmp_path / "bad.md", tmp_path / "good.md"
    bad.write_text("a\n" + "<" * 7 + " HEAD\nb\n" + "=" * 7 + "\nc\n" + ">" * 7 + " other\n", encoding="utf-8")
    good.write_text("Title\n" + "=" * 7 + "\n<<< not a marker\n", encoding="utf-8")
    assert conflicted([bad, good], tmp_path) == ["bad.md"]
