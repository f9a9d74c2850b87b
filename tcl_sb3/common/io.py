"""Atomic file writes: a temporary file in the destination's folder, then ``os.replace``.

An interrupted write leaves either the complete new file or the old one, never a torn file.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np


def write_json_atomic(path: Path, data: Any) -> Path:
    """Write JSON to ``path`` through a temporary file in the same folder and ``os.replace``.

    Args:
        path: The destination.
        data: JSON-ready data.

    Returns:
        The path.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(data, fh, indent=1, allow_nan=False)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)  # mkstemp's 0600 would hide results from the rest of a team
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_npz_atomic(path: Path, arrays: dict[str, np.ndarray]) -> Path:
    """Write an ``.npz`` archive of plain arrays atomically (``np.savez``, then ``os.replace``).

    Args:
        path: The destination (the name is used as given).
        arrays: Name -> array.

    Returns:
        The path.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as file:
            np.savez(file, **arrays)  # type: ignore[arg-type]
            file.flush()
            os.fsync(file.fileno())
        os.chmod(tmp, 0o644)  # as write_json_atomic: mkstemp's 0600 would hide the file
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


__all__ = ["write_json_atomic", "write_npz_atomic"]
