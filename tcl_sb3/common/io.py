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


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``.

    Args:
        path: The destination (``str`` or path).
        data: The file's content.

    Returns:
        The path.
    """
    return _write_atomic(path, lambda file: file.write(data), binary=True)


def write_npz_atomic(path: str | os.PathLike[str], arrays: dict[str, np.ndarray]) -> Path:
    """Write an ``.npz`` archive of plain arrays atomically (``np.savez``, then ``os.replace``).

    Args:
        path: The destination (``str`` or path; the name is used as given).
        arrays: Name -> array.

    Returns:
        The path.
    """
    return _write_atomic(path, lambda file: np.savez(file, **arrays), binary=True)  # type: ignore[arg-type]


def sb3_file_path(path: str | os.PathLike[str], suffix: str) -> Path:
    """The file SB3's ``save`` / ``save_replay_buffer`` writes for ``path``.

    SB3 appends ``.{suffix}`` (``zip`` for models, ``pkl`` for replay buffers) to a name
    without a suffix and keeps any other name as given.

    Args:
        path: The path passed to ``save``.
        suffix: ``"zip"`` or ``"pkl"``.

    Returns:
        The destination.

    Raises:
        ValueError: If the destination is a folder.
    """
    target = Path(path)
    if target.suffix == "":
        target = Path(f"{target}.{suffix}")
    if target.is_dir():
        raise ValueError(f"Cannot save to {str(target)!r}: it is a folder; pass a file path.")
    return target


def write_sb3_atomic(
    path: str | os.PathLike[str], suffix: str, write: Callable[[Any], object]
) -> Path:
    """Run an SB3 writer (``save``, ``save_to_pkl``) on a temporary file, then ``os.replace``.

    SB3 writes straight to the destination, so an interrupted save of a model over an
    older one would leave neither; here the old file stays until the new one is complete.

    Args:
        path: The path as SB3's writer takes it (suffix rule of :func:`sb3_file_path`).
        suffix: ``"zip"`` or ``"pkl"``.
        write: Called with the open binary temporary file (an ``io.BufferedWriter``).

    Returns:
        The file written.
    """
    return _write_atomic(sb3_file_path(path, suffix), write, binary=True)


__all__ = [
    "sb3_file_path",
    "write_bytes_atomic",
    "write_json_atomic",
    "write_npz_atomic",
    "write_sb3_atomic",
]
