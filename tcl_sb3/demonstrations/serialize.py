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
refused. The dataset's ``state.json`` / ``dataset_info.json`` and every info are read
within the JSON caps of :mod:`tcl_sb3.common.safe_load`, the column types are checked
(``terminal`` must be a boolean column, ``obs`` / ``acts`` / ``rews`` numeric lists,
``infos`` text), and an empty, truncated or corrupt dataset raises ``ValueError`` naming
its directory.

Saving never destroys anything that is not a demonstrations dataset, and never leaves
the target without a complete dataset:

* :func:`save` writes a marker file, :data:`MARKER`, into every dataset it writes. It
  replaces an existing directory only if that directory is a demonstrations dataset and
  holds nothing else (the marker, or imitation's columns in ``dataset_info.json``; only
  ``state.json``, ``dataset_info.json``, ``data-*.arrow`` files and the marker) or is
  empty; any other directory is refused unless ``overwrite=True``, and a file is always
  refused.
* The new dataset is written (and fsynced) in a temporary directory beside the target,
  then swapped in. On Linux the swap is one ``renameat2(RENAME_EXCHANGE)`` call: at every
  moment the path holds either the complete old dataset or the complete new one. Where
  the OS or file system cannot exchange two directories, the old dataset is renamed to
  ``.<name>.tcl-backup`` beside the target and the new one renamed in; a failure between
  the two renames moves the old one back, and if the process dies there, :func:`load`
  reads the backup (with a warning) and the next :func:`save` to the path restores it
  first. Either way no saved dataset is lost.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import re
import shutil
import sys
import uuid
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tcl_sb3.common.safe_load import loads_json, read_json_file
from tcl_sb3.demonstrations.types import TrajectoryLike, make_trajectory

_COLUMNS = ("obs", "acts", "infos", "terminal")

#: The file :func:`save` writes into each dataset directory: what marks it as one that
#: ``save`` may replace. JSON: format, version, number of trajectories and of steps.
MARKER = "tcl_demonstrations.json"
_MARKER_FORMAT = "tcl_sb3.demonstrations"
_MARKER_VERSION = 1

#: The files a HuggingFace ``datasets`` directory of one Dataset holds.
_DATASET_FILE = re.compile(r"^(state\.json|dataset_info\.json|data-\d+-of-\d+\.arrow)$")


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

    Raises:
        ValueError: If the text is not JSON, is over the JSON caps of
            :mod:`tcl_sb3.common.safe_load`, or is not an object.
    """
    sink: set[str] = set() if dropped is None else dropped
    if not isinstance(text, str):
        raise ValueError(f"An info entry is not JSON text: {text!r:.80}")
    value = loads_json(text, what=f"An info entry ({text[:40]!r}...)", allow_nan=True)
    if not isinstance(value, dict):
        raise ValueError(f"An info entry must be a JSON object, got {text[:80]!r}")
    clean = _sanitize(value, sink, "")
    return clean if isinstance(clean, dict) else {}


# ---------------------------------------------------------------------------- save
def _backup_path(target: Path) -> Path:
    """Where the fallback swap keeps the old dataset for a moment (see the module docstring)."""
    return target.parent / f".{target.name}.tcl-backup"


def _rename_exchange(a: Path, b: Path) -> bool:
    """Swap two existing paths atomically (Linux ``renameat2(RENAME_EXCHANGE)``).

    Returns:
        ``True`` once swapped; ``False`` where the OS, the C library or the file system
        cannot exchange them (nothing was changed).

    Raises:
        OSError: On another failure (nothing was changed).
    """
    if sys.platform != "linux":
        return False
    renameat2 = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)
    if renameat2 is None:  # a C library without it (glibc < 2.28)
        return False
    at_fdcwd, rename_exchange = -100, 2  # <fcntl.h>, <linux/fs.h>
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p]
    renameat2.argtypes += [ctypes.c_uint]
    renameat2.restype = ctypes.c_int
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EXDEV):
        return False
    raise OSError(code, os.strerror(code), str(b))


def _fsync_tree(directory: Path) -> None:
    """Flush every file of ``directory`` and the directory itself to disk."""
    for entry in directory.iterdir():
        if entry.is_file():
            with entry.open("rb") as file:
                os.fsync(file.fileno())
    _fsync_directory(directory)


def _fsync_directory(directory: Path) -> None:
    """Flush a directory's entries (a rename into it) to disk where the platform can."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # a platform that cannot open directories (Windows)
        return
    try:
        os.fsync(fd)
    except OSError:  # file systems that cannot sync a directory: the rename still holds
        pass
    finally:
        os.close(fd)


def _is_replaceable_dataset(directory: Path) -> bool:
    """Whether ``directory`` is a demonstrations dataset holding nothing else.

    It must hold only a ``datasets`` directory's files (``state.json``,
    ``dataset_info.json``, ``data-*.arrow``) and :data:`MARKER`, with the marker or
    imitation's columns in ``dataset_info.json``.
    """
    names = {entry.name for entry in directory.iterdir()}
    if not names <= {MARKER} | {n for n in names if _DATASET_FILE.match(n)}:
        return False
    if not {"state.json", "dataset_info.json"} <= names:
        return False
    if MARKER in names:
        return True
    try:
        info = read_json_file(directory / "dataset_info.json")
    except (ValueError, OSError):
        return False
    features = info.get("features") if isinstance(info, dict) else None
    return isinstance(features, dict) and set(_COLUMNS) <= set(features)


def check_save_target(path: str | os.PathLike[str], *, overwrite: bool = False) -> None:
    """Raise the ``ValueError`` :func:`save` would raise for ``path``, without writing.

    For callers that do expensive work before saving (recording episodes) and want to fail
    first. ``path`` is acceptable if it does not exist, is an empty directory or a
    demonstrations dataset holding nothing else, or (with ``overwrite``) is any directory.

    Args:
        path: The directory :func:`save` would write.
        overwrite: As for :func:`save`.

    Raises:
        ValueError: If ``path`` is a file, or a directory that is not a demonstrations
            dataset (without ``overwrite``).
    """
    target = Path(os.path.realpath(path))
    if not target.exists() and _backup_path(target).is_dir():
        target = _backup_path(target)  # what save restores first
    if target.exists() and not target.is_dir():
        raise ValueError(
            f"Cannot save demonstrations to {str(target)!r}: it is a file, and demonstrations "
            "are a directory. Choose another path, or remove the file first."
        )
    if not target.is_dir() or overwrite:
        return
    if not any(target.iterdir()) or _is_replaceable_dataset(target):
        return
    foreign = sorted(
        entry.name
        for entry in target.iterdir()
        if not (entry.name == MARKER or _DATASET_FILE.match(entry.name))
    )
    shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
    raise ValueError(
        f"Cannot save demonstrations to {str(target)!r}: it is a directory that is not a "
        f"demonstrations dataset (it holds {shown or 'an incomplete dataset'}), and save would "
        "delete it. Choose another path, or pass overwrite=True to replace the directory "
        "and everything in it."
    )


def _restore_backup(target: Path) -> None:
    """Undo a fallback swap that was interrupted: the backup goes back to the target."""
    backup = _backup_path(target)
    if backup.is_dir() and not target.exists():
        os.rename(backup, target)


def _swap_in(new: Path, target: Path) -> None:
    """Put the complete dataset ``new`` at ``target``, without a moment with neither.

    On return ``new`` no longer exists or holds the old dataset (the caller removes it).
    """
    if not target.exists():
        os.rename(new, target)
        return
    if not any(target.iterdir()):  # an empty directory: nothing to keep
        os.rmdir(target)
        os.rename(new, target)
        return
    if _rename_exchange(new, target):
        return
    # Fallback: rename the old dataset away and the new one in; a failure in between moves
    # the old one back, a crash in between leaves it at the backup (load reads it)
    backup = _backup_path(target)
    if backup.exists():  # a stale backup: the target exists (restored), so it is older
        shutil.rmtree(backup)
    os.rename(target, backup)
    try:
        os.rename(new, target)
    except BaseException:
        os.rename(backup, target)
        raise
    shutil.rmtree(backup, ignore_errors=True)


def save(
    path: str | os.PathLike[str],
    trajectories: Sequence[TrajectoryLike],
    *,
    overwrite: bool = False,
) -> Path:
    """Write trajectories in imitation's on-disk format, atomically.

    Args:
        path: The directory to write. If it exists it must be a demonstrations dataset
            (one :func:`save` or imitation wrote, holding nothing else) or empty, unless
            ``overwrite``; it is replaced in one atomic swap (see the module docstring).
        trajectories: imitation ``Trajectory``/``TrajectoryWithRew`` objects, or this
            package's look-alikes; all with rewards or all without.
        overwrite: Replace ``path`` even if it is a directory holding other files (they
            are deleted). A file at ``path`` is refused either way.

    Returns:
        The written directory.

    Raises:
        ValueError: On no trajectories, rewards on some only, a file at ``path``, or a
            directory at ``path`` that is not a demonstrations dataset (without
            ``overwrite``). Nothing is written then.
    """
    import datasets

    if len(trajectories) == 0:
        raise ValueError("No trajectories to save; pass at least one.")
    has_rews = [getattr(t, "rews", None) is not None for t in trajectories]
    if any(has_rews) and not all(has_rews):
        raise ValueError("Some trajectories have rewards and some do not; make them uniform.")
    given = Path(path)
    target = Path(os.path.realpath(given))  # a symlink's directory is replaced, not the link
    _restore_backup(target)
    check_save_target(target, overwrite=overwrite)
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
    marker = {
        "format": _MARKER_FORMAT,
        "version": _MARKER_VERSION,
        "n_trajectories": len(trajectories),
        "n_steps": int(sum(len(t.acts) for t in trajectories)),
    }

    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.parent / f".{target.name}.tmp-{uuid.uuid4().hex[:8]}"
    try:
        bars = datasets.is_progress_bar_enabled()
        datasets.disable_progress_bars()
        try:
            datasets.Dataset.from_dict(columns).save_to_disk(str(tmp))
        finally:
            if bars:
                datasets.enable_progress_bars()
        (tmp / MARKER).write_text(json.dumps(marker, indent=1))
        _fsync_tree(tmp)
        _swap_in(tmp, target)
        _fsync_directory(target.parent)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)  # the new one if the swap failed, else the old
    return given


# ---------------------------------------------------------------------------- load
def _is_list_of(feature: Any, leaf: Any, depth: int) -> bool:
    """Whether ``feature`` is ``depth`` nested list features around a ``leaf(value)`` test."""
    import datasets

    for _ in range(depth):
        if not isinstance(feature, datasets.List | datasets.LargeList | datasets.Sequence):
            return False
        feature = feature.feature
    return isinstance(feature, datasets.Value) and bool(leaf(feature.dtype))


def _numeric(dtype: str) -> bool:
    return dtype.startswith(("float", "int", "uint"))


def _check_features(directory: Path, features: Any, with_rews: bool) -> None:
    """Check the column types of imitation's format (``ValueError`` naming the column)."""
    expected = {
        "obs": ("a list of numeric lists", lambda f: _is_list_of(f, _numeric, 2)),
        "acts": ("a list of numeric lists", lambda f: _is_list_of(f, _numeric, 2)),
        "infos": ("a list of strings", lambda f: _is_list_of(f, lambda d: d == "string", 1)),
        "terminal": ("a boolean", lambda f: _is_list_of(f, lambda d: d == "bool", 0)),
    }
    if with_rews:
        expected["rews"] = ("a list of numbers", lambda f: _is_list_of(f, _numeric, 1))
    for column, (kind, check) in expected.items():
        if not check(features[column]):
            raise ValueError(
                f"Demonstrations in {directory}: column {column!r} holds {features[column]}, "
                f"imitation's format has {kind} per trajectory. Write the dataset with "
                "tcl_sb3.demonstrations.save or imitation.data.serialize.save."
            )


def _dataset_directory(p: Path) -> Path:
    """The directory :func:`load` reads for ``p`` (its backup after an interrupted save)."""
    if p.exists() or not _backup_path(p).is_dir():
        return p
    warnings.warn(
        f"No demonstrations at {p}, but an interrupted save left the previous dataset at "
        f"{_backup_path(p)}; reading that (the next save to {p} puts it back first).",
        stacklevel=3,
    )
    return _backup_path(p)


def _rows(directory: Path, dataset: Any) -> Iterator[tuple[int, dict[str, Any]]]:
    """The dataset's rows, a read failure (a truncated file) as a ``ValueError``."""
    import pyarrow as pa

    try:
        yield from enumerate(dataset)
    except (OSError, pa.ArrowException) as error:
        raise ValueError(
            f"Demonstrations in {directory} are unreadable (truncated or corrupt: "
            f"{type(error).__name__}: {error}); write them again."
        ) from None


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

    Raises:
        ValueError: If ``path`` is not a demonstrations directory, holds no trajectory, is
            truncated or corrupt, has columns of other types, or holds trajectories that
            are malformed or of other shapes; the message names the directory.
    """
    import datasets
    import pyarrow as pa

    p = _dataset_directory(Path(path))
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
    # datasets parses these with json.load: within the caps first (no RecursionError)
    state = read_json_file(p / "state.json")
    read_json_file(p / "dataset_info.json")
    if not isinstance(state, dict) or not state.get("_data_files"):
        raise ValueError(
            f"Demonstrations in {p} hold no trajectories (state.json lists no data file); "
            "record at least one episode."
        )
    try:
        dataset = datasets.load_from_disk(str(p))
    except (OSError, pa.ArrowException, KeyError, IndexError, TypeError, ValueError) as error:
        raise ValueError(
            f"Demonstrations in {p} are unreadable (truncated or corrupt: "
            f"{type(error).__name__}: {error}); write them again."
        ) from None
    if not isinstance(dataset, datasets.Dataset):
        raise ValueError(f"{p} holds a {type(dataset).__name__}, not a single Dataset.")
    missing = [c for c in _COLUMNS if c not in dataset.column_names]
    if missing:
        raise ValueError(f"{p} lacks the columns {missing} of imitation's trajectory format.")
    with_rews = "rews" in dataset.column_names
    _check_features(p, dataset.features, with_rews)
    if len(dataset) == 0:
        raise ValueError(f"Demonstrations in {p} hold no trajectories; record at least one.")

    dropped: set[str] = set()
    trajectories = []
    for index, row in _rows(p, dataset):
        assert isinstance(row, dict)
        try:
            obs = np.asarray(row["obs"], dtype=np.float32)
            acts = np.asarray(row["acts"], dtype=np.float32)
            rews = np.asarray(row["rews"], dtype=np.float32) if with_rews else None
        except ValueError as error:  # ragged lists
            raise ValueError(
                f"Demonstrations in {p}: trajectory {index} is malformed ({error})."
            ) from None
        if obs.ndim != 2 or acts.ndim != 2:
            raise ValueError(
                f"Demonstrations in {p}: trajectory {index} has observations of shape "
                f"{obs.shape} and actions of shape {acts.shape}; both must be (steps, size)."
            )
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
        try:
            infos = [decode_info(text, dropped) for text in row["infos"]]
            trajectories.append(make_trajectory(obs, acts, infos, row["terminal"], rews))
        except ValueError as error:
            raise ValueError(
                f"Demonstrations in {p}: trajectory {index} is malformed ({error})."
            ) from None
    if dropped:
        warnings.warn(
            f"Info entries {sorted(dropped)} in {p} encode Python objects; they were not "
            "decoded (decoding could execute code) and are left out.",
            stacklevel=2,
        )
    return trajectories
