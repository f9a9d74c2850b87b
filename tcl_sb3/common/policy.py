"""The policy interface that rollouts read: SB3's ``predict``."""

from __future__ import annotations

from typing import Any, Protocol


class Policy(Protocol):
    """Anything with SB3's ``predict`` (SB3 models, ``tcl_gym`` scripted policies).

    The protocol asks only that ``state``, ``episode_start`` and ``deterministic`` have
    defaults (``...``), not what they are: an SB3 model's ``deterministic`` defaults to
    ``False``, a scripted policy's to ``True``.
    """

    def predict(
        self,
        observation: Any,
        state: Any = ...,
        episode_start: Any = ...,
        deterministic: bool = ...,
    ) -> tuple[Any, Any]:
        """Actions for a batch of observations."""
        ...


__all__ = ["Policy"]
