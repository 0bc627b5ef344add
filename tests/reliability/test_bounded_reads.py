"""Small hostile files cost bounded time and memory: FIFOs, /dev/zero symlinks, inflating zip members, huge npz shapes.

Each case that could hang runs in a subprocess with a timeout, so a regression fails instead of blocking the suite.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from agents import policy as policy_module
from agents.artifacts import ChecksumError, NormalizationStats, UnsafeFileError, load_model, verify_checksums
from agents.controllers import learned as learned_mod
from mdep_env.safe_io import UnsafeInputError, check_zip, load_npz, read_bytes, read_zip_member, regular_file

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT_S = 60
MEMORY_CAP_BYTES = 3 << 30  # a regression must fail here, not take the machine's memory


def _cap_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP_BYTES, MEMORY_CAP_BYTES))


def _run(code: str, cwd: Path) -> subprocess.CompletedProcess:
    """``python -c code`` with a timeout and an address-space cap (numpy only: torch is not imported)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=TIMEOUT_S, cwd=cwd, env=env,
        preexec_fn=_cap_memory,
    )


def _refused(call: str, error: str, cwd: Path) -> str:
    """Run ``call`` in a capped subprocess; return the message of the ``error`` it raised (fails otherwise)."""
    r = _run(f"try:\n    {call}\nexcept {error} as e:\n    print('refused:', e)\n", cwd)
    assert r.returncode == 0 and r.stdout.startswith("refused:"), (r.stdout, r.stderr[-2000:])
    return r.stdout


@pytest.fixture
def fifo(tmp_path) -> Path:
    p = tmp_path / "pipe.yaml"
    os.mkfifo(p)
    return p


def test_a_fifo_is_refused_without_blocking(fifo):
    with pytest.raises(UnsafeInputError, match="a FIFO"):
        read_bytes(fifo)


def test_a_sweep_grid_that_is_a_fifo_fails_with_one_line(fifo, tmp_path):
    r = _run(f"from mdep_env.sweep import main; raise SystemExit(main([{str(fifo)!r}, '--serial']))", tmp_path)
    assert r.returncode == 2, r.stderr
    assert "FIFO" in r.stderr and r.stderr.strip().count("\n") == 0 and "Traceback" not in r.stderr


def test_a_grid_whose_scenario_is_a_fifo_fails_with_one_line(fifo, tmp_path):
    grid = tmp_path / "grid.yaml"
    grid.write_text(f"scenario: {fifo.name}\ngrid:\n  launch.t_final_s: [1.0, 2.0]\n")
    r = _run(f"from mdep_env.sweep import main; raise SystemExit(main([{str(grid)!r}, '--serial']))", tmp_path)
    assert r.returncode == 2, r.stderr
    assert "FIFO" in r.stderr and r.stderr.strip().count("\n") == 0


def _policy_folder(tmp_path: Path) -> Path:
    """A copy of the shipped default policy (its files and SHA256SUMS)."""
    src = ROOT / "agents" / "policies" / "default"
    dest = tmp_path / "policy"
    dest.mkdir()
    for f in src.iterdir():
        (dest / f.name).write_bytes(f.read_bytes())
    return dest


def test_a_checksummed_file_that_is_a_dev_zero_symlink_is_refused_at_once(tmp_path):
    folder = _policy_folder(tmp_path)
    verify_checksums(folder)  # the copy is intact
    (folder / "learning_curve.png").unlink()
    (folder / "learning_curve.png").symlink_to("/dev/zero")
    out = _refused(f"from agents.artifacts import *; verify_checksums({str(folder)!r})", "ChecksumError", tmp_path)
    assert "outside its folder" in out


def test_a_sha256sums_that_is_a_dev_zero_symlink_is_refused(tmp_path):
    folder = _policy_folder(tmp_path)
    (folder / "SHA256SUMS").unlink()
    (folder / "SHA256SUMS").symlink_to("/dev/zero")
    out = _refused(f"from agents.artifacts import *; verify_checksums({str(folder)!r})", "ChecksumError", tmp_path)
    assert "SHA256SUMS" in out


def test_a_symlink_out_of_the_folder_is_refused(tmp_path):
    outside = tmp_path / "secret.txt"
    outside.write_text("x")
    folder = tmp_path / "f"
    folder.mkdir()
    (folder / "link").symlink_to(outside)
    assert regular_file(folder / "link") == outside.resolve()  # without a root, a symlink is followed
    with pytest.raises(UnsafeInputError, match="outside its folder"):
        read_bytes(folder / "link", root=folder)


def _inflating_zip(path: Path, member: str, n_bytes: int) -> None:
    """A small zip whose ``member`` inflates to ``n_bytes`` zeros (written in 1 MB chunks: little memory)."""
    chunk = bytes(1 << 20)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z, z.open(member, "w", force_zip64=True) as fh:
        for _ in range(n_bytes // len(chunk)):
            fh.write(chunk)


def test_a_model_zip_whose_data_member_inflates_is_refused_before_reading(tmp_path):
    bomb = tmp_path / "model.zip"
    _inflating_zip(bomb, "data", 260 * (1 << 20))
    assert bomb.stat().st_size < 2_000_000
    out = _refused(f"from agents.artifacts import _zip_data; _zip_data({str(bomb)!r})", "ValueError", tmp_path)
    assert "inflates to" in out
    with pytest.raises(UnsafeFileError, match="inflates to"):
        load_model(bomb, "ppo")


def test_a_member_lying_about_its_size_stops_at_the_cap(tmp_path):
    """A header declaring a small member whose data inflates further: read at most the cap, then refused."""
    path = tmp_path / "liar.zip"
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("data", bytes(4 << 20))
    with zipfile.ZipFile(path) as z:
        with pytest.raises(UnsafeInputError, match="declares"):
            read_zip_member(z, "data", 1 << 20)
    raw = bytearray(path.read_bytes())
    # patch the declared uncompressed size (local header offset 22, central directory +24) down to 1 kB
    size = (4 << 20).to_bytes(4, "little")
    for i in [i for i in range(len(raw) - 4) if raw[i : i + 4] == size]:
        raw[i : i + 4] = (1024).to_bytes(4, "little")
    path.write_bytes(bytes(raw))
    assert check_zip(path, 10 << 20) == {"data": 1024}
    with zipfile.ZipFile(path) as z:
        with pytest.raises(UnsafeInputError, match="corrupt|inflates past"):
            read_zip_member(z, "data", 1 << 20)


def _npz_declaring(path: Path, shape: tuple[int, ...]) -> None:
    """An .npz whose array header declares ``shape`` (float64) over a few bytes of data."""
    header = {"descr": "<f8", "fortran_order": False, "shape": shape}
    with zipfile.ZipFile(path, "w") as z, z.open("obs_mean.npy", "w") as fh:
        np.lib.format.write_array_header_1_0(fh, header)
        fh.write(bytes(64))


def test_an_npz_declaring_a_huge_array_is_refused_from_its_header(tmp_path):
    path = tmp_path / "vecnormalize.npz"
    _npz_declaring(path, (75 * 2**30 // 8,))  # 75 GiB
    out = _refused(f"from agents.artifacts import *; NormalizationStats.load({str(path)!r})", "ValueError", tmp_path)
    assert "declares shape" in out
    with pytest.raises(UnsafeInputError, match="declares shape"):
        load_npz(path)


def test_normalisation_statistics_with_nan_are_refused_at_load(tmp_path):
    good = tmp_path / "ok.npz"
    NormalizationStats.load(ROOT / "agents" / "policies" / "default" / "vecnormalize.npz").save(good)
    d = dict(np.load(good))
    d["obs_var"] = d["obs_var"].copy()
    d["obs_var"][0] = np.nan
    np.savez(tmp_path / "nan.npz", **d)
    with pytest.raises(UnsafeFileError, match="finite"):
        NormalizationStats.load(tmp_path / "nan.npz")


def test_a_symlinked_folder_under_the_shipped_policies_must_carry_checksums(tmp_path, monkeypatch):
    shipped = tmp_path / "policies"
    shipped.mkdir()
    elsewhere = _policy_folder(tmp_path)
    (elsewhere / "SHA256SUMS").unlink()  # no checksums: a shipped folder is refused without them
    (shipped / "mine").symlink_to(elsewhere, target_is_directory=True)
    monkeypatch.setattr(learned_mod, "SHIPPED_POLICIES_DIR", shipped.resolve())
    with pytest.raises(ChecksumError, match="no SHA256SUMS"):
        policy_module.PPOPolicy(shipped / "mine")
