"""The objects of the tray-carrying envs: compound convex shapes, the built-in bar, T and L.

:class:`ObjectShape` is what ``object=`` of :class:`~tcl_gym.envs.tray_carry.TrayCarryEnv`
and :class:`~tcl_gym.envs.panda.tray_carry.PandaTrayCarryEnv` resolves to.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tcl_gym.envs.base import is_finite_number, lookup_name


def _polygon_area(points: NDArray[np.float64]) -> float:
    """Signed (shoelace) area, positive for counter-clockwise vertices."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _check_part(index: int, part: Any) -> tuple[tuple[float, float], ...]:
    """One convex part as counter-clockwise ``(x, y)`` tuples, or ``ValueError``."""
    try:
        pts = np.asarray(part, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"ObjectShape: part {index} is not a list of (x, y) vertices: {part!r}."
        ) from exc
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 3:
        raise ValueError(
            f"ObjectShape: part {index} must be a list of at least 3 (x, y) vertices, "
            f"got an array of shape {pts.shape}."
        )
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"ObjectShape: part {index} has a NaN or inf vertex: {pts.tolist()}.")
    area = _polygon_area(pts)
    scale = float(np.ptp(pts, axis=0).max())
    if abs(area) <= 1e-12 * max(scale, 1e-12) ** 2 or scale == 0.0:
        raise ValueError(
            f"ObjectShape: part {index} has zero area (collinear or repeated vertices): "
            f"{pts.tolist()}."
        )
    if area < 0.0:
        pts = pts[::-1]
    # Convex and simple: every turn is a left turn (collinear allowed) and the edges wind once
    # (a pentagram turns left everywhere but winds twice).
    edges = np.roll(pts, -1, axis=0) - pts
    nxt = np.roll(edges, -1, axis=0)
    cross = edges[:, 0] * nxt[:, 1] - edges[:, 1] * nxt[:, 0]
    turns = np.arctan2(cross, np.sum(edges * nxt, axis=1))
    if np.any(cross < -1e-12 * scale**2) or abs(float(np.sum(turns)) - 2.0 * math.pi) > 1e-6:
        raise ValueError(
            f"ObjectShape: part {index} is not a convex polygon: {pts.tolist()}; split a "
            "concave shape into several convex parts."
        )
    return tuple((float(x), float(y)) for x, y in pts)


@dataclass(frozen=True)
class ObjectShape:
    """A rigid object carried on the tray: one or more convex polygons of one body.

    Coordinates are in the object's frame, in metres, with ``y`` up: the object is placed
    upright with its lowest point on the tray's top surface and its frame's ``x = 0`` over
    the tray's centre. Parts belong to one rigid body (they do not collide with each other);
    let them touch, not overlap, or the overlap counts twice in the mass.

    Attributes:
        parts: Convex polygons, each a sequence of at least 3 ``(x, y)`` vertices in either
            winding (stored counter-clockwise).
        density: Mass per unit area (kg/m^2); the bar's 6.25 gives it 0.05 kg.
        friction: Coulomb friction coefficient; the contact uses its product with the tray's
            ``tray_friction`` (pymunk's rule).
        name: A short label (shown in ``info``).

    Raises:
        ValueError: A part has fewer than 3 vertices, a NaN or inf, zero area or is not
            convex, or density/friction is not a finite number (a ``bool`` is not one) > 0
            / >= 0. The environments also check the object's size (``size``).
    """

    parts: Sequence[Sequence[tuple[float, float]]]
    density: float = 6.25
    friction: float = 0.8
    name: str = "custom"

    def __post_init__(self) -> None:
        if isinstance(self.parts, (str, bytes)) or not isinstance(self.parts, Sequence):
            raise ValueError(
                f"ObjectShape: `parts` must be a list of convex polygons, got {self.parts!r}."
            )
        if len(self.parts) == 0:
            raise ValueError("ObjectShape: `parts` is empty; give at least one convex polygon.")
        parts = tuple(_check_part(i, p) for i, p in enumerate(self.parts))
        if not (is_finite_number(self.density) and self.density > 0.0):
            raise ValueError(
                f"ObjectShape: `density` must be finite and > 0 (kg/m^2), got {self.density!r}."
            )
        if not (is_finite_number(self.friction) and self.friction >= 0.0):
            raise ValueError(
                f"ObjectShape: `friction` must be finite and >= 0, got {self.friction!r}."
            )
        object.__setattr__(self, "parts", parts)
        object.__setattr__(self, "density", float(self.density))
        object.__setattr__(self, "friction", float(self.friction))

    @property
    def size(self) -> tuple[float, float]:
        """Width and height of the bounding box of the parts (m)."""
        pts = np.concatenate([np.asarray(p) for p in self.parts])
        width, height = np.ptp(pts, axis=0)
        return float(width), float(height)

    @property
    def area(self) -> float:
        """Total area of the parts (m^2)."""
        return sum(_polygon_area(np.asarray(p)) for p in self.parts)

    @property
    def mass(self) -> float:
        """Mass (kg): ``density * area``."""
        return self.density * self.area

    @property
    def center_of_mass(self) -> tuple[float, float]:
        """Centre of mass in the object frame (m)."""
        total = 0.0
        cx = cy = 0.0
        for part in self.parts:
            p = np.asarray(part)
            x, y = p[:, 0], p[:, 1]
            w = x * np.roll(y, -1) - np.roll(x, -1) * y
            total += 0.5 * float(np.sum(w))
            cx += float(np.sum((x + np.roll(x, -1)) * w)) / 6.0
            cy += float(np.sum((y + np.roll(y, -1)) * w)) / 6.0
        return cx / total, cy / total

    @property
    def is_mirror_symmetric(self) -> bool:
        """Whether the object equals its mirror image about its frame's ``x = 0``.

        Then TrayCarry is left-right symmetric (:meth:`TrayCarryEnv.mirror` applies); the
        bar and the T are, the L is not.
        """

        def key(points: Any) -> tuple[tuple[float, float], ...]:
            return tuple(sorted((round(x, 9) + 0.0, round(y, 9) + 0.0) for x, y in points))

        parts = sorted(key(p) for p in self.parts)
        mirrored = sorted(key((-x, y) for x, y in p) for p in self.parts)
        return parts == mirrored

    def tipping_angles_deg(self) -> tuple[float, float]:
        """Static tipping angles (deg) of the upright object on a flat, level support.

        The object tips about a corner of its base once the (effective) gravity leans
        further than this from its vertical: ``atan(horizontal lever / height of the centre
        of mass)``. On an accelerating, level tray the effective gravity leans by
        ``atan(a / g)``.

        Returns:
            ``(backward, forward)``: tipping towards ``-x`` (counter-clockwise, what a
            ``+x`` acceleration does) and towards ``+x``.
        """
        pts = np.concatenate([np.asarray(p) for p in self.parts])
        y0 = pts[:, 1].min()
        base = pts[pts[:, 1] <= y0 + 1e-9, 0]
        cx, cy = self.center_of_mass
        height = cy - y0
        return (
            math.degrees(math.atan2(cx - base.min(), height)),
            math.degrees(math.atan2(base.max() - cx, height)),
        )


def _box(x0: float, x1: float, y0: float, y1: float) -> tuple[tuple[float, float], ...]:
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


#: The built-in objects. Tipping angles on a level tray (``tipping_angles_deg``) and the
#: acceleration that tips them without tray tilt, ``g * tan(angle)``:
#: bar 11.3 deg both ways (1.96 m/s^2), T 7.2 deg (1.25 m/s^2), L 13.4 deg backward and
#: 6.5 deg forward (1.12 m/s^2 when braking a rightward move).
OBJECTS: dict[str, ObjectShape] = {
    # The demonstration object (paper: "a bar object"): 4 cm x 20 cm, 0.05 kg.
    "bar": ObjectShape(parts=(_box(-0.02, 0.02, 0.0, 0.2),), density=6.25, name="bar"),
    # The paper's novel object: a stem with a crossbar on top, top-heavy and on a narrower
    # base than the bar, so it tips at lower acceleration. 0.054 kg.
    "T": ObjectShape(
        parts=(_box(-0.015, 0.015, 0.0, 0.15), _box(-0.07, 0.07, 0.15, 0.18)),
        density=6.25,
        name="T",
    ),
    # Asymmetric: an upside-down L (a stem with an arm on top reaching to +x). Its centre of
    # mass sits over the front of its base, so it tolerates accelerating to +x but tips
    # forward easily when braking (or when accelerating to -x). 0.059 kg.
    "L": ObjectShape(
        parts=(_box(-0.02, 0.02, 0.0, 0.17), _box(-0.02, 0.07, 0.17, 0.2)),
        density=6.25,
        name="L",
    ),
}

START_GOALS = ("demo", "random")

#: Smallest width and height of an object (m): 50 times the 0.1 mm of overlap that the
#: contact solver allows (pymunk's ``collision_slop``), so that contacts hold it on the tray.
MIN_OBJECT_SIZE = 0.005


def resolve_object(spec: Any, env_name: str = "TrayCarryEnv") -> ObjectShape:
    """The :class:`ObjectShape` an env's ``object=`` argument names.

    Args:
        spec: A name of :data:`OBJECTS`, an :class:`ObjectShape`, or a dict of its fields
            (``parts`` required; ``density``, ``friction``, ``name`` optional).
        env_name: The env's class name, for the messages.

    Returns:
        The shape.

    Raises:
        ValueError: If ``spec`` is none of these, or its fields are invalid.
    """
    if isinstance(spec, ObjectShape):
        return spec
    if isinstance(spec, str):
        return lookup_name(
            OBJECTS, spec, f"{env_name}: unknown object", "an ObjectShape or a dict with its fields"
        )
    if isinstance(spec, Mapping):
        fields = {"parts", "density", "friction", "name"}
        unknown = set(spec) - fields
        if unknown or "parts" not in spec:
            raise ValueError(
                f"{env_name}: an object dict needs 'parts' and may have {sorted(fields)}; "
                f"got keys {sorted(spec)}."
            )
        return ObjectShape(**dict(spec))
    raise ValueError(
        f"{env_name}: `object` must be one of {sorted(OBJECTS)}, an ObjectShape or a dict "
        f"with its fields; got {spec!r}."
    )


__all__ = ["MIN_OBJECT_SIZE", "OBJECTS", "START_GOALS", "ObjectShape", "resolve_object"]
