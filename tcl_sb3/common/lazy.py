"""Lazy top-level names of a package: each is imported from its module on first use."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_attributes(package: str, names: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` (PEP 562) that imports each of ``names`` when first read.

    Args:
        package: The package's name, for the error on an unknown attribute.
        names: Public name -> the module that defines it.

    Returns:
        The ``__getattr__`` to assign in the package's ``__init__``.
    """

    def __getattr__(name: str) -> Any:
        if name in names:
            return getattr(importlib.import_module(names[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__


__all__ = ["lazy_attributes"]
