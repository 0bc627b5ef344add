"""Files written atomically and read at a bounded cost: the one home of both rules.

Writing (every file the project writes goes through :func:`atomic_path` or a helper on it): the
data goes to a temporary file in the destination's folder, is flushed and ``fsync``-ed, then
renamed over the destination (``os.replace``, atomic on POSIX), and the folder is ``fsync``-ed.
A write that fails (a full disk, a size limit, an exception while producing the data) removes
the temporary file and leaves the previous file as it was.

Reading (every file the project opens from a path a user can give): :func:`open_bounded`
resolves symlinks (and refuses a target outside ``root`` when one is given), refuses anything
that is not a regular file before reading a byte (a FIFO would block, ``/dev/zero`` never ends),
and refuses a file larger than the cap. Zip containers (SB3 model zips, ``.npz``) are checked
member by member (:func:`check_zip`: the declared sizes, and the actual bytes while reading,
:func:`read_zip_member`); ``.npz`` arrays are checked from their headers before any array is
allocated (:func:`load_npz`).

Every refusal is an :class:`UnsafeInputError` (a ``ValueError``) with a one-line message naming
the file and the limit.
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
import tempfile
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = [
    "MAX_ARRAY_BYTES",
    "MAX_MEMBER_BYTES",
    "MAX_SMALL_FILE_BYTES",
    "UnsafeInputError",
    "atomic_path",
    "atomic_write",
    "check_writable_folder",
    "check_zip",
    "load_npz",
    "open_bounded",
    "read_bytes",
    "read_json",
    "read_text",
    "read_zip_member",
    "regular_file",
    "save_figure_atomic",
    "write_bytes_atomic",
    "write_json_atomic",
    "write_text_atomic",
]

MAX_SMALL_FILE_BYTES = 10_000_000
"""Default cap of a text, JSON or checksum file, bytes (the project's own are below 1 MB)."""

MAX_MEMBER_BYTES = 200_000_000
"""Largest uncompressed member of a zip (a model's weights, an array), bytes."""

MAX_ARRAY_BYTES = 200_000_000
"""Largest array of an ``.npz`` (shape x item size, from its header), bytes."""

_CHUNK = 1 << 20

_UMASK = os.umask(0o022)
os.umask(_UMASK)  # read once at import (os.umask can only be read by setting it)


class UnsafeInputError(ValueError):
    """A file that is not a regular file, lies outside its folder, or is larger than allowed."""


# ---------------------------------------------------------------- writing


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return  # a folder that cannot be opened for reading: the rename is done, durability is the OS's
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems refuse fsync on a directory; the rename itself is still atomic
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` for a library that writes to a path (``np.savez``, ``model.save``...).

    The temporary name keeps the destination's suffix (``np.savez`` and SB3 add theirs otherwise).
    When the body returns, the file is ``fsync``-ed and renamed to ``path``; when it raises, the
    temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{path.suffix}")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        # mkstemp makes the file private (0600); give it the mode a plain open() would have
        os.chmod(tmp, stat.S_IMODE(path.stat().st_mode) if path.exists() else 0o666 & ~_UMASK)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w", **open_kwargs: Any) -> Iterator[IO[Any]]:
    """``open(path, mode)`` for writing, atomically (see :func:`atomic_path`); ``mode`` is ``"w"`` or ``"wb"``."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write: mode {mode!r}; allowed 'w' or 'wb'")
    with atomic_path(path) as tmp, open(tmp, mode, **open_kwargs) as fh:
        yield fh
        fh.flush()


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    with atomic_write(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def write_text_atomic(path: str | Path, text: str) -> Path:
    with atomic_write(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return Path(path)


def write_json_atomic(path: str | Path, data: Any, indent: int | None = 2) -> Path:
    return write_text_atomic(path, json.dumps(data, indent=indent))


def save_figure_atomic(fig: Any, path: str | Path, **savefig_kwargs: Any) -> Path:
    """``fig.savefig(path, **savefig_kwargs)`` atomically: drawn in memory first, then one atomic write.

    ``fig`` is a Matplotlib figure (anything with ``savefig``; this module does not import Matplotlib).
    The format is the suffix's (``png`` when there is none) unless ``format`` is given.
    """
    import io

    path = Path(path)
    savefig_kwargs.setdefault("format", path.suffix.lstrip(".") or "png")
    buf = io.BytesIO()
    fig.savefig(buf, **savefig_kwargs)
    return write_bytes_atomic(path, buf.getvalue())


def check_writable_folder(folder: str | Path, what: str = "--out") -> Path:
    """Create ``folder`` if needed and prove it takes a file (before any work is done); return it.

    Raises
    ------
    UnsafeInputError
        One line naming ``what``, the folder and why (a file in the way, no permission, a full disk).
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise UnsafeInputError(f"{what} {folder}: is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write-check.", delete=True) as fh:
            fh.write(b"x")
            fh.flush()
    except OSError as exc:
        raise UnsafeInputError(f"{what} {folder}: cannot be written ({exc.strerror or type(exc).__name__})") from None
    return folder


# ---------------------------------------------------------------- reading


def regular_file(path: str | Path, root: str | Path | None = None) -> Path:
    """``path`` with its symlinks resolved, if that is a regular file (inside ``root``, when given).

    Raises
    ------
    FileNotFoundError
        If nothing is there.
    UnsafeInputError
        For a FIFO, a device, a folder, or a symlink leading out of ``root``.
    """
    p = Path(path)
    try:
        real = p.resolve(strict=True)
    except FileNotFoundError:
        raise FileNotFoundError(f"{p} does not exist") from None
    except (OSError, RuntimeError) as exc:  # a symlink loop
        raise UnsafeInputError(f"{p}: cannot be resolved ({exc})") from None
    if root is not None:
        base = Path(root).resolve()
        if not real.is_relative_to(base):
            raise UnsafeInputError(f"{p}: a symlink to {real}, outside its folder {base}; refused")
    mode = real.stat().st_mode
    if not stat.S_ISREG(mode):
        kind = "a FIFO" if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else (
            "a folder" if stat.S_ISDIR(mode) else "not a regular file")
        raise UnsafeInputError(f"{p}: {kind}; only regular files are read")
    return real


@contextlib.contextmanager
def open_bounded(path: str | Path, max_bytes: int, root: str | Path | None = None) -> Iterator[IO[bytes]]:
    """Open a regular file of at most ``max_bytes`` bytes for binary reading (see :func:`regular_file`).

    The file is opened non-blocking and checked again on its descriptor, so a path swapped for a
    FIFO between the check and the open is refused too.
    """
    real = regular_file(path, root)
    fd = os.open(real, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0))
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise UnsafeInputError(f"{path}: not a regular file; only regular files are read")
        if st.st_size > max_bytes:
            raise UnsafeInputError(f"{path}: larger than {max_bytes} bytes ({st.st_size}); allowed at most that")
        os.set_blocking(fd, True)
        fh = os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
    with fh:
        yield fh


def read_bytes(path: str | Path, max_bytes: int = MAX_SMALL_FILE_BYTES, root: str | Path | None = None) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` bytes (a file growing while read is cut and refused)."""
    with open_bounded(path, max_bytes, root) as fh:
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise UnsafeInputError(f"{path}: larger than {max_bytes} bytes (it grew while read); allowed at most that")
    return data


def read_text(path: str | Path, max_bytes: int = MAX_SMALL_FILE_BYTES, root: str | Path | None = None) -> str:
    raw = read_bytes(path, max_bytes, root)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UnsafeInputError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def read_json(path: str | Path, max_bytes: int = MAX_SMALL_FILE_BYTES, root: str | Path | None = None) -> Any:
    text = read_text(path, max_bytes, root)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise UnsafeInputError(f"{path}:{exc.lineno}:{exc.colno}: not JSON ({exc.msg})") from None
    except RecursionError:
        raise UnsafeInputError(f"{path}: JSON nested too deep") from None


# ---------------------------------------------------------------- zip containers


def check_zip(
    path: str | Path,
    max_bytes: int,
    max_member_bytes: int = MAX_MEMBER_BYTES,
    root: str | Path | None = None,
) -> dict[str, int]:
    """Check a zip before a library reads it: a regular file of at most ``max_bytes``, each member's
    declared size at most ``max_member_bytes`` and their sum at most ``4 * max_member_bytes``.

    Python's zip reader stops a member at its declared size (and checks the CRC), so a member that
    inflates past its declaration fails instead of filling memory. Returns ``{member: declared size}``.
    """
    with open_bounded(path, max_bytes, root) as fh:
        try:
            with zipfile.ZipFile(fh) as z:
                infos = z.infolist()
        except (zipfile.BadZipFile, OSError, EOFError) as exc:
            raise UnsafeInputError(f"{path}: not a zip file ({exc})") from None
    sizes: dict[str, int] = {}
    for info in infos:
        if info.file_size > max_member_bytes:
            raise UnsafeInputError(
                f"{path}: member {info.filename!r} inflates to {info.file_size} bytes; allowed at most {max_member_bytes}"
            )
        sizes[info.filename] = info.file_size
    if sum(sizes.values()) > 4 * max_member_bytes:
        total = sum(sizes.values())
        raise UnsafeInputError(f"{path}: members inflate to {total} bytes in all; allowed {4 * max_member_bytes}")
    return sizes


def read_zip_member(z: zipfile.ZipFile, name: str, max_bytes: int) -> bytes:
    """A zip member's bytes, refused once more than ``max_bytes`` come out (whatever its header declares)."""
    try:
        info = z.getinfo(name)
    except KeyError:
        raise UnsafeInputError(f"{z.filename}: no member {name!r}") from None
    if info.file_size > max_bytes:
        raise UnsafeInputError(f"{z.filename}: member {name!r} declares {info.file_size} bytes; allowed {max_bytes}")
    out = bytearray()
    try:
        with z.open(info) as fh:
            while chunk := fh.read(_CHUNK):
                out += chunk
                if len(out) > max_bytes:
                    raise UnsafeInputError(f"{z.filename}: member {name!r} inflates past {max_bytes} bytes; refused")
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise UnsafeInputError(f"{z.filename}: member {name!r} is corrupt ({exc})") from None
    return bytes(out)


def _npy_header(z: zipfile.ZipFile, info: zipfile.ZipInfo) -> tuple[tuple[int, ...], np.dtype]:
    with z.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version in ((2, 0), (3, 0)):
            shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            raise ValueError(f"npy format version {version}")
    return tuple(int(n) for n in shape), np.dtype(dtype)


def load_npz(
    path: str | Path,
    max_bytes: int = MAX_MEMBER_BYTES,
    max_array_bytes: int = MAX_ARRAY_BYTES,
    root: str | Path | None = None,
) -> dict[str, np.ndarray]:
    """Every array of an ``.npz`` (no pickles), each checked from its header before it is allocated.

    An array whose shape x item size exceeds ``max_array_bytes``, or the bytes its member holds,
    is refused; so is an object array (it would need a pickle).
    """
    check_zip(path, max_bytes, max_array_bytes + 4096, root)
    try:
        with zipfile.ZipFile(regular_file(path, root)) as z:
            for info in z.infolist():
                if not info.filename.endswith(".npy"):
                    continue
                shape, dtype = _npy_header(z, info)
                if dtype.hasobject:
                    raise UnsafeInputError(f"{path}: {info.filename} is an object array (a pickle); refused")
                nbytes = int(np.prod(shape, dtype=object)) * dtype.itemsize
                if nbytes > max_array_bytes or nbytes > info.file_size:
                    raise UnsafeInputError(
                        f"{path}: {info.filename} declares shape {shape} of {dtype} ({nbytes} bytes) in a member of "
                        f"{info.file_size} bytes; allowed at most {min(max_array_bytes, info.file_size)}"
                    )
        with np.load(regular_file(path, root), allow_pickle=False) as d:
            return {k: d[k] for k in d.files}
    except UnsafeInputError:
        raise
    except (ValueError, KeyError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise UnsafeInputError(f"{path}: not a readable .npz ({' '.join(str(exc).split())})") from None
