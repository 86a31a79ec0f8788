"""Atomic file writes: a temporary file in the target folder, then a rename."""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator


@contextmanager
def atomic_path(path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it over ``path`` on success.

    The temporary file is removed if the block raises, so a failed write never
    leaves a half-written file behind.
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=str(target.parent))
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o644)
        os.replace(tmp_path, target)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def check_output_file(path) -> Path:
    """``path`` as a Path that names a creatable file in an existing folder.

    Raises:
        ValueError: with a one-line reason (empty name, a folder, a missing or
            read-only folder, or an existing path that is not a regular file).
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"path must be a str or path-like, got {type(path).__name__}")
    text = os.fspath(path)
    if isinstance(text, bytes) or not text.strip():
        raise ValueError(f"bad file name {text!r}")
    p = Path(text)
    if p.is_dir() or text.endswith(("/", os.sep)):
        raise ValueError(f"{p} is a folder, not a file")
    parent = p.parent
    if not parent.exists():
        raise ValueError(f"folder {parent} does not exist")
    if not parent.is_dir():
        raise ValueError(f"{parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write in folder {parent}")
    if p.exists() and not p.is_file():
        raise ValueError(f"{p} exists and is not a regular file")
    return p


def write_bytes(path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_text(path, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))
