"""The policy interface that rollouts read: SB3's ``predict``."""

from __future__ import annotations

from typing import Any, Protocol


class Policy(Protocol):
    """Anything with SB3's ``predict`` (SB3 models, ``tcl_gym`` scripted policies)."""

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """Actions for a batch of observations."""
        ...


__all__ = ["Policy"]
