"""Atomic saves and checked replay-buffer loads for the cost-aware off-policy learners."""

from __future__ import annotations

import io
import pathlib
from collections.abc import Iterable
from typing import Any

from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from tcl_sb3.common.io import write_sb3_atomic
from tcl_sb3.sac_lag.buffers import CostReplayBuffer


class AtomicSaveMixin(OffPolicyAlgorithm):
    """SB3's ``save`` / ``save_replay_buffer`` written atomically, and a replay buffer check.

    Mixed in before an SB3 off-policy algorithm (``class SACBase(AtomicSaveMixin, SAC)``);
    the file formats are SB3's.
    """

    def save(
        self,
        path: str | pathlib.Path | io.BufferedIOBase,
        exclude: Iterable[str] | None = None,
        include: Iterable[str] | None = None,
    ) -> None:
        """Save the model as SB3's ``save`` does, atomically.

        The ``.zip`` is written to a temporary file beside the destination and renamed over
        it when complete, so an interrupted save keeps the previous file. The format is
        SB3's: its ``data`` entry holds cloudpickled objects, so load models only from
        sources you trust (the learned constraint's ``.npz`` never executes code).

        Args:
            path: File path (``.zip`` is appended to a name without a suffix) or an open
                binary file.
            exclude: Attributes not to save (SB3's ``exclude``).
            include: Attributes to save that are excluded by default.
        """
        save = super().save
        if isinstance(path, io.BufferedIOBase):
            save(path, exclude, include)
            return
        write_sb3_atomic(path, "zip", lambda file: save(file, exclude, include))

    def save_replay_buffer(self, path: str | pathlib.Path | io.BufferedIOBase) -> None:
        """Save the replay buffer (a pickle, as SB3 writes it), atomically like :meth:`save`.

        Args:
            path: File path (``.pkl`` is appended to a name without a suffix) or an open
                binary file.
        """
        save = super().save_replay_buffer
        if isinstance(path, io.BufferedIOBase):
            save(path)
            return
        write_sb3_atomic(path, "pkl", save)

    def load_replay_buffer(self, path: Any, truncate_last_traj: bool = True) -> None:
        """Load a replay buffer saved by ``save_replay_buffer``; it must store costs.

        Args:
            path: File (or file object) written by ``save_replay_buffer``.
            truncate_last_traj: See SB3's ``load_replay_buffer`` (``HerReplayBuffer`` only).

        Raises:
            ValueError: If the file holds a replay buffer without costs (e.g. from SAC).
        """
        super().load_replay_buffer(path, truncate_last_traj)
        buffer: ReplayBuffer | None = self.replay_buffer
        if not isinstance(buffer, CostReplayBuffer):
            raise ValueError(
                f"The replay buffer in {path!r} is a {type(buffer).__name__} without costs; "
                f"{type(self).__name__} needs a CostReplayBuffer (saved by its "
                "save_replay_buffer)."
            )


__all__ = ["AtomicSaveMixin"]
