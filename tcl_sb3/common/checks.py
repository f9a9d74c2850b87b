"""Hyperparameter checks shared by the algorithms: a ``ValueError`` that names the argument.

Every check runs before the argument is compared or converted, so ``lagrange_lr="3e-4"``,
``cost_window_steps=None`` or ``net_arch=64`` is reported by name instead of as a
``TypeError`` from ``<`` or ``float()`` deep in a constructor. ``bool`` is not accepted as a
number (``True`` for a learning rate is a mistake, not 1.0).
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from typing import Any

# One definition of "a number" for the envs and the algorithms (tcl_gym does not import tcl_sb3)
from tcl_gym.envs.base import is_finite_number, is_integer

#: The largest seed: numpy's global generator, which SB3 seeds, takes 32 bits.
MAX_SEED = 2**32 - 1


def check_finite(**values: Any) -> None:
    """Raise ``ValueError`` unless every value is a finite number."""
    for name, value in values.items():
        if not is_finite_number(value):
            raise ValueError(f"`{name}` must be a finite number, got {value!r}.")


def check_positive(**values: Any) -> None:
    """Raise ``ValueError`` unless every value is a finite number > 0."""
    for name, value in values.items():
        if not (is_finite_number(value) and value > 0.0):
            raise ValueError(f"`{name}` must be a finite number > 0, got {value!r}.")


def check_positive_or_inf(**values: Any) -> None:
    """Raise ``ValueError`` unless every value is > 0; ``inf`` (no bound) is allowed."""
    for name, value in values.items():
        real = isinstance(value, numbers.Real) and not isinstance(value, bool)
        if not (real and float(value) > 0.0):  # NaN > 0 is False
            raise ValueError(f"`{name}` must be a number > 0 (inf: no bound), got {value!r}.")


def check_non_negative(**values: Any) -> None:
    """Raise ``ValueError`` unless every value is a finite number >= 0."""
    for name, value in values.items():
        if not (is_finite_number(value) and value >= 0.0):
            raise ValueError(f"`{name}` must be a finite number >= 0, got {value!r}.")


def check_choice(name: str, value: Any, choices: Sequence[Any]) -> None:
    """Raise ``ValueError`` unless ``value`` is one of ``choices`` (the message lists them)."""
    if value not in choices:
        raise ValueError(f"Unknown `{name}` {value!r}; valid ones are {choices}.")


def check_positive_ints(**values: Any) -> None:
    """Raise ``ValueError`` unless every value is an integer >= 1."""
    for name, value in values.items():
        if not (is_integer(value) and value >= 1):
            raise ValueError(f"`{name}` must be an integer >= 1, got {value!r}.")


def check_optional_positive(**values: Any) -> None:
    """Raise ``ValueError`` unless every value is ``None`` or a finite number > 0."""
    for name, value in values.items():
        if value is not None and not (is_finite_number(value) and value > 0.0):
            raise ValueError(f"`{name}` must be a finite number > 0 or None, got {value!r}.")


def check_optional_positive_ints(**values: Any) -> None:
    """Raise ``ValueError`` unless every value is ``None`` or an integer >= 1."""
    for name, value in values.items():
        if value is not None and not (is_integer(value) and value >= 1):
            raise ValueError(f"`{name}` must be an integer >= 1 or None, got {value!r}.")


def check_fraction(name: str, value: Any, *, include_one: bool = False) -> float:
    """Return ``value`` as a float in ``[0, 1)`` (``[0, 1]`` with ``include_one``).

    Args:
        name: The argument's name, for the error message.
        value: The value to check.
        include_one: Whether 1 itself is allowed.

    Returns:
        ``float(value)``.

    Raises:
        ValueError: If ``value`` is not a number in the interval.
    """
    interval = "[0, 1]" if include_one else "[0, 1)"
    if not (
        is_finite_number(value) and value >= 0.0 and (value <= 1.0 if include_one else value < 1.0)
    ):
        raise ValueError(f"`{name}` must be a number in {interval}, got {value!r}.")
    return float(value)


def check_int_sequence(name: str, value: Any, *, minimum: int) -> list[int]:
    """Return ``value`` as a list of integers ``>= minimum`` or raise ``ValueError``.

    Args:
        name: The argument's name (``"constraint_net_arch"``, ``"constraint_obs_indices"``).
        value: A sequence of integers, e.g. ``(64, 64)`` or a 1-D integer array.
        minimum: The smallest allowed entry (1 for layer sizes, 0 for indices).

    Returns:
        The entries as ``int``.

    Raises:
        ValueError: If ``value`` is not a sequence (a string is not one) or an entry is not an
            integer ``>= minimum``.
    """
    items: tuple[Any, ...] | None = None
    if not isinstance(value, (str, bytes, Mapping)):
        try:
            items = tuple(value)  # a list, tuple or 1-D numpy array
        except TypeError:
            items = None
    if items is None or not all(is_integer(item) and item >= minimum for item in items):
        raise ValueError(
            f"`{name}` must be a sequence of integers >= {minimum} (e.g. a list or tuple), "
            f"got {value!r}."
        )
    return [int(item) for item in items]


def check_seed(name: str, value: Any) -> int:
    """Return ``value`` as a seed, an integer in ``[0, MAX_SEED]``, or raise ``ValueError``.

    Args:
        name: The argument's name, for the message (``"seed"``, ``"--seeds"``).
        value: The seed.

    Returns:
        The seed as ``int``.
    """
    if not is_integer(value) or not 0 <= value <= MAX_SEED:
        raise ValueError(f"{name} must be in [0, 2**32 - 1], got {value!r}.")
    return int(value)


__all__ = [
    "MAX_SEED",
    "check_finite",
    "check_fraction",
    "check_int_sequence",
    "check_non_negative",
    "check_optional_positive",
    "check_optional_positive_ints",
    "check_positive",
    "check_positive_ints",
    "check_positive_or_inf",
    "check_seed",
    "is_finite_number",
    "is_integer",
]
