"""Command-line pieces shared by ``tcl`` and ``tcl bench``.

A user error is one line on stderr, ``error: ...``, with exit status 2 (:class:`UsageError`,
:class:`Parser`, :func:`usage_error_exit`), found before any work starts
(:func:`check_output_folder`).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path
from typing import NoReturn


class UsageError(Exception):
    """A user error; ``main`` prints it on one line and exits with status 2."""


class Parser(argparse.ArgumentParser):
    """argparse's parser, with its errors on one line, ``error: ...``, and status 2."""

    def error(self, message: str) -> NoReturn:
        """Print the error on one line and exit with status 2."""
        self.exit(2, f"error: {one_line(message)} (see {self.prog} --help)\n")


def one_line(text: object) -> str:
    """``text`` with its line breaks and runs of spaces collapsed."""
    return " ".join(str(text).split())


def usage_error_exit(exc: BaseException) -> int:
    """Print ``exc`` as ``error: ...`` on stderr; return the exit status 2."""
    sys.stderr.write(f"error: {one_line(exc)}\n")
    return 2


def check_output_folder(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """The output folder ``path``, checked before any work: a folder that can be written.

    Nothing is created: a temporary file is written and removed in ``path`` or, while it
    does not exist, in its nearest existing parent.

    Args:
        path: The folder.
        option: The option that named it, for the message.

    Returns:
        The folder.

    Raises:
        UsageError: If it or a parent is a file, or it cannot be written.
    """
    folder = Path(path).expanduser()
    existing = folder
    try:
        while not existing.exists():
            existing = existing.parent
    except OSError as exc:
        raise UsageError(f"{option} {path}: {exc.strerror or exc} ({existing}).") from None
    if not existing.is_dir():
        where = "" if existing == folder else f" ({existing} is a file)"
        raise UsageError(
            f"{option} {path} is not a folder{where}; pass a folder (it is created if missing)."
        )
    try:
        with tempfile.TemporaryFile(dir=existing, prefix=".tcl-write-check-"):
            pass
    except OSError as exc:
        raise UsageError(
            f"{option} {path} cannot be written ({exc.strerror or exc} in {existing})."
        ) from None
    return folder


__all__ = [
    "Parser",
    "UsageError",
    "check_output_folder",
    "one_line",
    "usage_error_exit",
]
