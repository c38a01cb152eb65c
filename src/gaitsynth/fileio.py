"""Files written atomically (temp file in the same folder, then a rename) and .npz
files read with one-line errors."""

from __future__ import annotations

import errno
import io
import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from gaitsynth.errors import FileFormatError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: read once at import: os.umask can only be read by setting it, which is not thread-safe
UMASK = _umask()


def atomic_write_bytes(path: Path, data: bytes) -> Path:
    """Write data to path through a temporary file in the same folder and a rename; the
    file gets the permissions a plain open() would give (mkstemp's are 0600)."""
    path = Path(path)
    if path.is_dir():  # the rename would fail naming the temporary file
        raise IsADirectoryError(errno.EISDIR, "a folder, where a file is to be written", str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            os.fchmod(fh.fileno(), 0o666 & ~UMASK)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    """Write text (UTF-8) to path atomically."""
    return atomic_write_bytes(path, text.encode())


def read_text(
    path: str | Path, what: str, error: type[Exception] = FileFormatError
) -> str:
    """A text file's contents; ``error`` (one line naming ``what`` and the file) when it
    is missing, a folder, unreadable or not text."""
    p = Path(path)
    try:
        return p.read_text()
    except FileNotFoundError:
        raise error(f"{what} {p}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{what} {p}: cannot be read as text ({exc})") from None


def save_npz(path: str | Path, arrays: dict[str, np.ndarray]) -> Path:
    """A compressed .npz, written atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return atomic_write_bytes(Path(path), buf.getvalue())


def read_npz(path: str | Path, what: str) -> dict[str, np.ndarray]:
    """Every array of an .npz file (no pickles); FileFormatError naming ``what`` and the
    file when it is missing, truncated or not an .npz."""
    p = Path(path)
    if not p.exists():
        raise FileFormatError(f"{what} {p}: no such file")
    if p.is_file() and not zipfile.is_zipfile(p):  # NumPy would try it as a pickle
        raise FileFormatError(
            f"{what} {p}: not a readable .npz file (no zip archive: truncated, or another format)"
        )
    try:
        with np.load(p, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
        raise FileFormatError(f"{what} {p}: not a readable .npz file ({exc})") from None
