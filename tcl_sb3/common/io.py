"""Atomic file writes: a temporary file in the destination's folder, then ``os.replace``.

An interrupted write leaves either the complete new file or the old one, never a torn file.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np


def _write_atomic(
    path: str | os.PathLike[str], write: Callable[[IO[Any]], object], *, binary: bool
) -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then ``os.replace`` it.

    The file is flushed and fsynced before the rename, made world-readable (``mkstemp``'s
    0600 would hide results from the rest of a team), and removed if anything fails.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w") as file:
            write(file)
            file.flush()
            os.fsync(file.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_json_atomic(path: str | os.PathLike[str], data: Any) -> Path:
    """Write JSON to ``path`` through a temporary file in the same folder and ``os.replace``.

    Args:
        path: The destination (``str`` or path).
        data: JSON-ready data.

    Returns:
        The path.
    """
    return _write_atomic(
        path, lambda file: json.dump(data, file, indent=1, allow_nan=False), binary=False
    )


def write_npz_atomic(path: str | os.PathLike[str], arrays: dict[str, np.ndarray]) -> Path:
    """Write an ``.npz`` archive of plain arrays atomically (``np.savez``, then ``os.replace``).

    Args:
        path: The destination (``str`` or path; the name is used as given).
        arrays: Name -> array.

    Returns:
        The path.
    """
    return _write_atomic(path, lambda file: np.savez(file, **arrays), binary=True)  # type: ignore[arg-type]


__all__ = ["write_json_atomic", "write_npz_atomic"]
