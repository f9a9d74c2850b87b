"""Demonstrations on disk, in imitation's format, read without executing anything.

The format is the one ``imitation.data.serialize.save`` writes: a HuggingFace ``datasets``
directory (``save_to_disk``) with one row per trajectory and the columns ``obs``, ``acts``,
``infos`` (one jsonpickle text per step), ``terminal`` and, for trajectories with rewards,
``rews``. Directories written by :func:`save` load with ``imitation.data.serialize.load``,
and directories written by imitation load with :func:`load`.

Safety: jsonpickle text can name any Python callable to build an object, so decoding an
untrusted file with jsonpickle can run code. :func:`load` never calls jsonpickle: it parses
each info as plain JSON and keeps only JSON values (numbers, strings, booleans, lists,
dicts, and jsonpickle's tuple encoding); anything that would need a Python object built is
dropped with a warning. Pickle-based files (imitation's old ``.pkl``/``.npz`` formats) are
refused. Writes are atomic: a new directory is written beside the target and moved in
place, so an interrupted save never leaves a half-written file or loses the old one.
"""

from __future__ import annotations

import json
import os
import shutil
import uuid
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tcl_sb3.demonstrations.types import TrajectoryLike, make_trajectory

_COLUMNS = ("obs", "acts", "infos", "terminal")


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"info value {value!r} of type {type(value).__name__} is not JSON")


def encode_info(info: dict[str, Any]) -> str:
    """An info dict as JSON text (valid jsonpickle text too; numpy values become lists)."""
    return json.dumps(dict(info), default=_json_default, allow_nan=True)


class _Unsafe:
    """Marker for decoded values that would need a Python object to be built."""


def _sanitize(value: Any, dropped: set[str], key: str) -> Any:
    if isinstance(value, dict):
        py_keys = [k for k in value if isinstance(k, str) and k.startswith("py/")]
        if py_keys:
            if set(value) == {"py/tuple"} and isinstance(value["py/tuple"], list):
                return tuple(_sanitize(v, dropped, key) for v in value["py/tuple"])
            dropped.add(key)
            return _Unsafe
        out = {}
        for k, v in value.items():
            clean = _sanitize(v, dropped, f"{key}.{k}" if key else str(k))
            if clean is not _Unsafe:
                out[k] = clean
        return out
    if isinstance(value, list):
        items = [_sanitize(v, dropped, key) for v in value]
        return [v for v in items if v is not _Unsafe]
    return value


def decode_info(text: str, dropped: set[str] | None = None) -> dict[str, Any]:
    """Decode one info's text safely (see the module docstring).

    Args:
        text: JSON or jsonpickle text of one info dict.
        dropped: Collects the keys whose values were dropped as unsafe.

    Returns:
        The info dict with only plain values.
    """
    sink: set[str] = set() if dropped is None else dropped
    try:
        value = json.loads(text)
    except (json.JSONDecodeError, TypeError) as exc:
        raise ValueError(f"An info entry is not JSON text: {text[:80]!r}") from exc
    if not isinstance(value, dict):
        raise ValueError(f"An info entry must be a JSON object, got {text[:80]!r}")
    clean = _sanitize(value, sink, "")
    return clean if isinstance(clean, dict) else {}


def save(path: str | os.PathLike[str], trajectories: Sequence[TrajectoryLike]) -> Path:
    """Write trajectories in imitation's on-disk format, atomically.

    Args:
        path: The directory to write (replaced if it exists).
        trajectories: imitation ``Trajectory``/``TrajectoryWithRew`` objects, or this
            package's look-alikes; all with rewards or all without.

    Returns:
        The written directory.
    """
    import datasets

    if len(trajectories) == 0:
        raise ValueError("No trajectories to save; pass at least one.")
    has_rews = [getattr(t, "rews", None) is not None for t in trajectories]
    if any(has_rews) and not all(has_rews):
        raise ValueError("Some trajectories have rewards and some do not; make them uniform.")
    columns: dict[str, list[Any]] = {
        "obs": [np.asarray(t.obs) for t in trajectories],
        "acts": [np.asarray(t.acts) for t in trajectories],
        "infos": [
            [encode_info(i) for i in (t.infos if t.infos is not None else [{}] * len(t.acts))]
            for t in trajectories
        ],
        "terminal": [bool(t.terminal) for t in trajectories],
    }
    if all(has_rews):
        columns["rews"] = [np.asarray(t.rews, dtype=np.float32) for t in trajectories]  # type: ignore[attr-defined]

    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.parent / f".{target.name}.tmp-{uuid.uuid4().hex[:8]}"
    backup = target.parent / f".{target.name}.old-{uuid.uuid4().hex[:8]}"
    try:
        bars = datasets.is_progress_bar_enabled()
        datasets.disable_progress_bars()
        try:
            datasets.Dataset.from_dict(columns).save_to_disk(str(tmp))
        finally:
            if bars:
                datasets.enable_progress_bars()
        if target.exists():
            os.replace(target, backup)
        os.replace(tmp, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    shutil.rmtree(backup, ignore_errors=True)
    return target


def load(
    path: str | os.PathLike[str],
    *,
    observation_shape: tuple[int, ...] | None = None,
    action_shape: tuple[int, ...] | None = None,
) -> list[TrajectoryLike]:
    """Read demonstrations written by :func:`save` or by ``imitation.data.serialize.save``.

    Args:
        path: The dataset directory.
        observation_shape: If given, every observation must have this shape.
        action_shape: If given, every action must have this shape.

    Returns:
        The trajectories (imitation's classes when imitation is installed), with infos
        decoded safely.
    """
    import datasets

    p = Path(path)
    if not p.exists():
        raise ValueError(f"No demonstrations at {p}: the path does not exist.")
    if p.is_file():
        raise ValueError(
            f"{p} is a file; demonstrations are a directory written by "
            "imitation.data.serialize.save (HuggingFace datasets format). Pickle-based "
            "files (.pkl, old .npz) are refused because loading them can execute code."
        )
    if not (p / "dataset_info.json").exists() or not (p / "state.json").exists():
        raise ValueError(
            f"{p} is not a demonstration directory (no dataset_info.json/state.json); write "
            "one with tcl_sb3.demonstrations.save or imitation.data.serialize.save."
        )
    dataset = datasets.load_from_disk(str(p))
    if not isinstance(dataset, datasets.Dataset):
        raise ValueError(f"{p} holds a {type(dataset).__name__}, not a single Dataset.")
    missing = [c for c in _COLUMNS if c not in dataset.column_names]
    if missing:
        raise ValueError(f"{p} lacks the columns {missing} of imitation's trajectory format.")
    with_rews = "rews" in dataset.column_names

    dropped: set[str] = set()
    trajectories = []
    for row in dataset:
        assert isinstance(row, dict)
        obs = np.asarray(row["obs"], dtype=np.float32)
        acts = np.asarray(row["acts"], dtype=np.float32)
        if observation_shape is not None and obs.shape[1:] != tuple(observation_shape):
            raise ValueError(
                f"Demonstrations in {p} have observations of shape {obs.shape[1:]}, but the "
                f"environment's observations have shape {tuple(observation_shape)}."
            )
        if action_shape is not None and acts.shape[1:] != tuple(action_shape):
            raise ValueError(
                f"Demonstrations in {p} have actions of shape {acts.shape[1:]}, but the "
                f"environment's actions have shape {tuple(action_shape)}."
            )
        if not (np.all(np.isfinite(obs)) and np.all(np.isfinite(acts))):
            raise ValueError(f"Demonstrations in {p} contain NaN or inf observations/actions.")
        infos = [decode_info(text, dropped) for text in row["infos"]]
        rews = np.asarray(row["rews"], dtype=np.float32) if with_rews else None
        trajectories.append(make_trajectory(obs, acts, infos, bool(row["terminal"]), rews))
    if dropped:
        warnings.warn(
            f"Info entries {sorted(dropped)} in {p} encode Python objects; they were not "
            "decoded (decoding could execute code) and are left out.",
            stacklevel=2,
        )
    return trajectories
