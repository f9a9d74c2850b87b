"""Entry points by path, ``"package.module:attribute"``: what a worker process can import.

A method's learning function, a benchmark registry and a method's learner class are named
this way, as Gymnasium names an env's class, so that the code is imported where it runs
(and only when it runs). After the colon, dotted parts are read as attributes, or as keys
of a mapping (``"tcl_sb3.baselines.registry:METHODS.tcl.learn"``).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def import_path(path: str, what: str = "entry point") -> Any:
    """The object that ``"package.module:attribute"`` names.

    Args:
        path: The path.
        what: What the path is for, in messages (``"--registry"``, ``"entry point"``).

    Returns:
        The object.

    Raises:
        ValueError: If the path is malformed, its module does not import, or the module has
            no such attribute.
    """
    module_name, sep, attr = path.partition(":")
    if not sep or not module_name or not attr or "<" in attr:
        raise ValueError(f"{what} {path!r} must look like 'package.module:name'.")
    try:
        value: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"{what} {path!r}: cannot import {module_name!r} ({exc}).") from exc
    for part in attr.split("."):
        if isinstance(value, Mapping) and part in value:
            value = value[part]
        elif hasattr(value, part):
            value = getattr(value, part)
        else:
            raise ValueError(f"{what} {path!r}: {module_name!r} has no attribute {attr!r}.")
    return value


def resolve_entry_point(path: str, what: str = "entry point") -> Callable[..., Any]:
    """The callable that ``"package.module:attribute"`` names.

    Args:
        path: The path.
        what: What the path is for, in messages.

    Returns:
        The callable.

    Raises:
        ValueError: If it does not import or is not callable.
    """
    value = import_path(path, what)
    if not callable(value):
        raise ValueError(f"{what} {path!r} is not callable.")
    fn: Callable[..., Any] = value
    return fn


__all__ = ["import_path", "resolve_entry_point"]
