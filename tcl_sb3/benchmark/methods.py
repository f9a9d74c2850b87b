"""The benchmark's methods: the declarations of :mod:`tcl_sb3.baselines.registry`, by name.

A *registry* maps a method name to the entry point that learns its constraint: a
module-level function, or its ``"module:attribute"`` path, called as::

    constraint = learn_constraint(env_id, demonstrations, seed=seed, total_timesteps=n, **kwargs)

It returns the learned constraint, any :class:`~tcl_sb3.common.constraint.Constraint`: a
batched ``cost(obs, actions)`` (the ``tcl_gym`` convention: the observation after the step
and the action that led to it), a ``threshold`` ``xi``, and ``observation_dim`` /
``action_dim``. Every constraint is transferred by :func:`tcl_sb3.transfer.transfer` with
the same SACLag.

:func:`default_registry` holds the constraint learners of
:data:`~tcl_sb3.baselines.registry.METHODS` (TCL and the five baselines); ``tcl bench
--registry module:attribute`` names another. Jobs carry the entry point as a path, so that
a job runs in any process that can import it (a process pool, a Ray worker). The reference
methods (:data:`~tcl_sb3.benchmark.protocol.REFERENCE_METHODS`) are run by the benchmark
itself, whatever the registry.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from typing import Any

from tcl_sb3.baselines.registry import METHODS
from tcl_sb3.common.entry_points import import_path, resolve_entry_point

#: A registry entry: a module-level function or its ``"module:attribute"`` path.
EntryPoint = Callable[..., Any] | str
Registry = Mapping[str, EntryPoint]

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def default_registry() -> dict[str, EntryPoint]:
    """The constraint learners of :data:`~tcl_sb3.baselines.registry.METHODS`.

    Returns:
        Method name -> entry point path, in the order of the paper's tables.
    """
    return {name: spec.entry_point for name, spec in METHODS.items() if not spec.is_reference}


def load_registry(path: str) -> dict[str, EntryPoint]:
    """A registry named by ``"module:attribute"`` (the CLI's ``--registry``).

    Args:
        path: e.g. ``"mypackage.methods:REGISTRY"``.

    Returns:
        A copy of the registry.

    Raises:
        ValueError: If the path does not name a mapping.
    """
    value = import_path(path, "--registry")
    if not isinstance(value, Mapping):
        raise ValueError(f"{path!r} is a {type(value).__name__}, not a dict of entry points.")
    return dict(value)


def check_method_name(name: str) -> str:
    """A method name, checked to be usable in file names.

    Args:
        name: The name.

    Returns:
        The same name.

    Raises:
        ValueError: On characters other than letters, digits, ``_``, ``.`` and ``-``.
    """
    if not _NAME.match(name):
        raise ValueError(
            f"Method name {name!r} must be letters, digits, '_', '.' or '-' (it names files)."
        )
    return name


def entry_point_path(name: str, entry: EntryPoint) -> str:
    """The ``"module:attribute"`` path of a registry entry, checked to import back.

    Args:
        name: The method name (for messages).
        entry: A module-level function or its path.

    Returns:
        The path.

    Raises:
        ValueError: If the entry is not importable by path (a lambda, a nested function).
    """
    if isinstance(entry, str):
        path = entry
    elif callable(entry):
        path = f"{getattr(entry, '__module__', '')}:{getattr(entry, '__qualname__', '')}"
    else:
        raise ValueError(f"Method {name!r}: entry point must be a function or 'module:function'.")
    try:
        resolved = resolve_entry_point(path)
    except ValueError as exc:
        raise ValueError(
            f"Method {name!r}: its entry point must be importable as 'module:function' so that "
            f"worker processes can run it ({exc})."
        ) from None
    if not isinstance(entry, str) and resolved is not entry:
        raise ValueError(
            f"Method {name!r}: {path} does not import back to the given function; use a "
            "module-level function."
        )
    return path


__all__ = [
    "EntryPoint",
    "Registry",
    "check_method_name",
    "default_registry",
    "entry_point_path",
    "load_registry",
    "resolve_entry_point",
]
