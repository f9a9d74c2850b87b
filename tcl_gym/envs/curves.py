"""Curves ``y = f(x)`` for walls and surfaces: named families and user-supplied shapes.

WallFollow's walls and Wipe's surfaces are both graphs of a function of ``x``. A scenario is
given as one of:

* a family name (``"demo"``, ``"sinusoidal"``): the environment draws a member at each
  ``reset`` from its own seeded generator;
* a callable ``f(x) -> y`` (vectorised over a numpy array or not): sampled on the
  environment's x range;
* a polyline, an array-like of shape ``(N, 2)`` with strictly increasing ``x``;
* a :class:`Curve`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Union

import numpy as np
from numpy.typing import NDArray

from tcl_gym.envs.base import lookup_name

#: What users may pass as a wall or surface.
CurveSpec = Union[str, "Curve", Callable[..., Any], NDArray[np.floating[Any]], list[Any]]

#: A family draws one curve from a generator.
CurveFamily = Callable[[np.random.Generator], "Curve"]


@dataclass(frozen=True)
class Curve:
    """A polyline graph ``y = f(x)``, sorted by strictly increasing ``x``.

    Attributes:
        points: Vertices, shape ``(N, 2)`` with ``N >= 2``, ``float64``.
        name: A short description (shown in ``info`` and figures).
    """

    points: NDArray[np.float64]
    name: str = "custom"

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise ValueError(
                f"A curve polyline must have shape (N, 2) with N >= 2, got {pts.shape}; "
                "pass [[x0, y0], [x1, y1], ...]."
            )
        if not np.all(np.isfinite(pts)):
            raise ValueError("A curve polyline contains NaN or inf; all vertices must be finite.")
        if np.any(np.diff(pts[:, 0]) <= 0):
            raise ValueError(
                "A curve polyline must have strictly increasing x (a graph y = f(x)); "
                "sort the vertices by x and remove duplicates."
            )
        object.__setattr__(self, "points", pts)

    @classmethod
    def from_function(
        cls, f: Callable[..., Any], x_range: tuple[float, float], n: int = 201, name: str = "custom"
    ) -> Curve:
        """Sample ``y = f(x)`` at ``n`` evenly spaced ``x`` in ``x_range``.

        Args:
            f: The function; called on a numpy array, or element-wise if that fails.
            x_range: ``(x_min, x_max)``.
            n: Number of vertices.
            name: A short description.

        Returns:
            The sampled curve.
        """
        xs = np.linspace(x_range[0], x_range[1], n)
        try:
            ys = np.asarray(f(xs), dtype=np.float64)
            if ys.shape != xs.shape:
                raise ValueError
        except Exception:
            try:
                ys = np.array([float(f(float(x))) for x in xs])
            except Exception as exc:
                raise ValueError(
                    f"The curve function {f!r} failed on x in {x_range}: {exc}; it must map "
                    "a float x to a float y."
                ) from exc
        if not np.all(np.isfinite(ys)):
            raise ValueError(
                f"The curve function {f!r} returned NaN or inf on x in {x_range}; it must be "
                "finite there."
            )
        return cls(np.stack([xs, ys], axis=1), name=name)

    def y(self, x: Any) -> NDArray[np.float64]:
        """Height of the curve at ``x`` (linear interpolation, constant beyond the ends)."""
        return np.interp(x, self.points[:, 0], self.points[:, 1])

    def slope(self, x: Any) -> NDArray[np.float64]:
        """Slope ``dy/dx`` of the segment under ``x``."""
        xs, ys = self.points[:, 0], self.points[:, 1]
        i = np.clip(np.searchsorted(xs, x) - 1, 0, len(xs) - 2)
        return (ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i])


def check_span(
    curve: Curve,
    x_range: tuple[float, float],
    *,
    owner: str,
    what: str,
    why: str,
    hint: str = "",
) -> None:
    """Raise ``ValueError`` unless ``curve`` spans ``x_range``.

    Beyond its ends a polyline is no wall or ground at all (a body slides off it), so an
    environment needs its curve under every ``x`` its agent can reach.

    Args:
        curve: The wall or surface.
        x_range: ``(x_min, x_max)``, the range it must cover.
        owner: The environment's class name, for the message.
        what: Its name in the message (``"wall"``, ``"surface"``).
        why: What ``x_range`` is, for the message (``"the workspace [-x_limit, x_limit]"``).
        hint: Appended to the message (how to fix it).
    """
    lo, hi = float(curve.points[0, 0]), float(curve.points[-1, 0])
    if lo > x_range[0] or hi < x_range[1]:
        raise ValueError(
            f"{owner}: the {what} {curve.name!r} covers x in [{lo:g}, {hi:g}] but must cover "
            f"{why} = [{x_range[0]:g}, {x_range[1]:g}]{hint}."
        )


def resolve_curve(
    spec: CurveSpec,
    *,
    what: str,
    families: Mapping[str, CurveFamily],
    x_range: tuple[float, float],
    n: int = 201,
) -> Curve | CurveFamily:
    """Turn a user's curve argument into a :class:`Curve` or a named family.

    Args:
        spec: The argument (see the module docstring).
        what: Its name in error messages (``"wall"``, ``"surface"``).
        families: The named families the environment offers.
        x_range: Where callables are sampled.
        n: Vertices when sampling a callable.

    Returns:
        A fixed curve, or a family to draw from at each reset.
    """
    if isinstance(spec, str):
        return lookup_name(
            families,
            spec,
            f"Unknown {what}",
            "a callable y = f(x), an (N, 2) polyline or a tcl_gym.Curve",
        )
    if isinstance(spec, Curve):
        return spec
    if callable(spec):
        return Curve.from_function(spec, x_range, n=n, name=getattr(spec, "__name__", "custom"))
    try:
        pts = np.asarray(spec, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"Cannot use {spec!r} as a {what}: pass a name in {sorted(families)}, a callable "
            "y = f(x), an (N, 2) polyline or a tcl_gym.Curve."
        ) from exc
    return Curve(pts)


@dataclass(frozen=True)
class SinusoidFamily:
    """A family ``y = f(x, params)`` with parameters drawn uniformly in ``[low, high]``.

    A module-level class rather than a closure, so that environments holding one pickle.

    Attributes:
        f: ``f(x, params)`` vectorised over ``x``; a module-level function (it is pickled
            by reference).
        low: Lower bounds of the parameters.
        high: Upper bounds of the parameters.
        x_range: Sampled x range.
        label: Format string for the curve name, filled with the parameters.
        n: Number of vertices.
    """

    f: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]
    low: tuple[float, ...]
    high: tuple[float, ...]
    x_range: tuple[float, float]
    label: str
    n: int = 201

    def __call__(self, rng: np.random.Generator) -> Curve:
        """Draw one curve from ``rng``."""
        params = rng.uniform(np.asarray(self.low), np.asarray(self.high))
        xs = np.linspace(self.x_range[0], self.x_range[1], self.n)
        return Curve(np.stack([xs, self.f(xs, params)], axis=1), name=self.label.format(*params))


@dataclass(frozen=True)
class FixedCurve:
    """The family of one curve: every draw returns ``curve`` (picklable, unlike a lambda)."""

    curve: Curve

    def __call__(self, rng: np.random.Generator) -> Curve:
        """Return the curve; ``rng`` is not used."""
        return self.curve


def sinusoid_family(
    f: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]],
    low: Any,
    high: Any,
    x_range: tuple[float, float],
    label: str,
    n: int = 201,
) -> SinusoidFamily:
    """A :class:`SinusoidFamily` ``y = f(x, params)``, parameters uniform in ``[low, high]``.

    Args:
        f: ``f(x, params)`` vectorised over ``x``, a module-level function.
        low: Lower bounds of the parameters.
        high: Upper bounds of the parameters.
        x_range: Sampled x range.
        label: Format string for the curve name, filled with the parameters.
        n: Number of vertices.

    Returns:
        The family: call it with a generator to draw one curve.
    """
    return SinusoidFamily(
        f,
        tuple(float(v) for v in np.asarray(low, dtype=np.float64).reshape(-1)),
        tuple(float(v) for v in np.asarray(high, dtype=np.float64).reshape(-1)),
        (float(x_range[0]), float(x_range[1])),
        label,
        int(n),
    )
