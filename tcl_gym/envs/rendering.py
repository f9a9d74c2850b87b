"""A small pygame canvas in world coordinates, shared by the 2D environments.

pygame is imported lazily, so that the environments step without it; ``render()`` needs it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

Color = tuple[int, int, int]

#: The palette of the paper's figures: start green, goal purple, constrained red,
#: violation orange.
BACKGROUND: Color = (250, 250, 250)
GROUND: Color = (30, 30, 30)
AGENT: Color = (120, 120, 120)
GOAL: Color = (150, 60, 200)
START: Color = (60, 170, 80)
OBJECT: Color = (210, 40, 40)
VIOLATION: Color = (255, 140, 0)
BAND: Color = (120, 200, 140)


def _import_pygame() -> Any:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as exc:  # pragma: no cover - pygame is a core dependency
        raise ImportError(
            "Rendering needs pygame: `pip install pygame` (it is a dependency of tcl-rl)."
        ) from exc
    return pygame


class Canvas:
    """An off-screen drawing surface that maps a world rectangle to pixels (y up).

    Args:
        xlim: World x range ``(x_min, x_max)`` shown.
        ylim: World y range ``(y_min, y_max)`` shown.
        width: Image width in pixels; the height follows from the aspect ratio.
    """

    def __init__(
        self, xlim: tuple[float, float], ylim: tuple[float, float], width: int = 480
    ) -> None:
        self._pg = _import_pygame()
        self.xlim = xlim
        self.ylim = ylim
        self.scale = width / (xlim[1] - xlim[0])
        self.width = width
        self.height = max(1, round((ylim[1] - ylim[0]) * self.scale))
        self.surface = self._pg.Surface((self.width, self.height))
        self.surface.fill(BACKGROUND)

    def to_pixels(self, points: Any) -> list[tuple[float, float]]:
        """World points ``(N, 2)`` to pixel coordinates."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        px = (pts[:, 0] - self.xlim[0]) * self.scale
        py = (self.ylim[1] - pts[:, 1]) * self.scale
        return list(zip(px.tolist(), py.tolist(), strict=True))

    def polygon(self, points: Any, color: Color, width: int = 0) -> None:
        """A filled (``width=0``) or outlined polygon."""
        self._pg.draw.polygon(self.surface, color, self.to_pixels(points), width)

    def polyline(self, points: Any, color: Color, width: int = 2) -> None:
        """An open polyline."""
        pix = self.to_pixels(points)
        if len(pix) >= 2:
            self._pg.draw.lines(self.surface, color, False, pix, width)

    def circle(self, center: Sequence[float], radius: float, color: Color, width: int = 0) -> None:
        """A circle of world radius ``radius`` (at least one pixel)."""
        (px,) = self.to_pixels(center)
        self._pg.draw.circle(self.surface, color, px, max(1.0, radius * self.scale), width)

    def band(self, lower: Any, upper: Any, color: Color, alpha: int = 90) -> None:
        """A translucent region between two polylines of the same x samples."""
        lower = np.asarray(lower, dtype=np.float64)
        upper = np.asarray(upper, dtype=np.float64)
        overlay = self._pg.Surface((self.width, self.height), self._pg.SRCALPHA)
        points = self.to_pixels(np.concatenate([lower, upper[::-1]]))
        self._pg.draw.polygon(overlay, (*color, alpha), points)
        self.surface.blit(overlay, (0, 0))

    def frame(self, color: Color, width: int = 6) -> None:
        """A border around the whole image (used to flag a violation)."""
        self._pg.draw.rect(self.surface, color, (0, 0, self.width, self.height), width)

    def to_array(self) -> NDArray[np.uint8]:
        """The image as an ``(H, W, 3)`` uint8 array."""
        return np.ascontiguousarray(
            np.transpose(self._pg.surfarray.pixels3d(self.surface), (1, 0, 2))
        ).astype(np.uint8)

    def show(self, window: Any, clock: Any, fps: int) -> tuple[Any, Any]:
        """Blit to a window (human mode), creating it on first use."""
        pg = self._pg
        if window is None:
            pg.display.init()
            window = pg.display.set_mode((self.width, self.height))
            clock = pg.time.Clock()
        window.blit(self.surface, (0, 0))
        pg.event.pump()
        pg.display.flip()
        clock.tick(fps)
        return window, clock
