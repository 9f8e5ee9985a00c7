"""Closed courses for the diff-drive robot: densely sampled centre lines with heading and curvature.

A course is built from segments (a straight of length l, or an arc of radius r turning by an angle,
left positive) and sampled every `spacing` metres; it starts at the origin heading +x and must
close on itself (checked). Two are named:

- rounded_rectangle: a 16 m x 8 m rectangle with 2.5 m corner radii (curvature 0.4 /m);
- chicane: the same rectangle with 4 m corner radii (0.25 /m) and, on its first straight, an S
  of four 1 m-radius arcs (1.0 /m), so its curvatures differ by 4x.

Projection is local: it searches a window around the previous index, as a robot's tracker does,
so a course that passes near itself (the chicane's S) never snaps to the wrong branch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

Segment = tuple[str, float, float]  # ("straight", length, 0) or ("arc", radius, signed angle)


def _rectangle(width: float, height: float, radius: float, bottom: Sequence[Segment] = ()) -> list[Segment]:
    corner = ("arc", radius, math.pi / 2)
    straight_x = width - 2 * radius
    bottom_length = sum(_forward(s) for s in bottom)
    first = (straight_x - bottom_length) / 2
    if first < 0:
        raise ValueError("the bottom feature is longer than the straight it sits on")
    return [
        ("straight", first, 0.0), *bottom, ("straight", first, 0.0), corner,
        ("straight", height - 2 * radius, 0.0), corner,
        ("straight", straight_x, 0.0), corner,
        ("straight", height - 2 * radius, 0.0), corner,
    ]


def _forward(segment: Segment) -> float:
    """Distance a heading-0 segment of an S (which returns to heading 0) moves along x; for the S's
    arcs this is exact only as a sum over the S, which is how _rectangle uses it."""
    kind, a, b = segment
    return a if kind == "straight" else abs(a * math.sin(b))


_CHICANE_RADIUS = 1.0
_CHICANE_ANGLE = math.radians(50.0)
_S = [
    ("arc", _CHICANE_RADIUS, _CHICANE_ANGLE), ("arc", _CHICANE_RADIUS, -_CHICANE_ANGLE),
    ("straight", 1.0, 0.0),
    ("arc", _CHICANE_RADIUS, -_CHICANE_ANGLE), ("arc", _CHICANE_RADIUS, _CHICANE_ANGLE),
]

COURSE_SEGMENTS: dict[str, list[Segment]] = {
    "rounded_rectangle": _rectangle(16.0, 8.0, 2.5),
    "chicane": _rectangle(16.0, 8.0, 4.0, bottom=_S),
}
COURSES = tuple(COURSE_SEGMENTS)


@dataclass(frozen=True)
class Course:
    name: str
    points: np.ndarray  # N x 2, metres
    headings: np.ndarray  # N, radians, of the centre line's tangent
    curvatures: np.ndarray  # N, 1/m, left turns positive
    spacing: float

    @property
    def length(self) -> float:
        return len(self.points) * self.spacing

    def project(self, xy: np.ndarray, hint: int | None = None, window: float = 2.0) -> tuple[int, float]:
        """(index of the nearest centre-line point, signed cross-track error: left of the line positive).

        With a hint, only points within `window` metres of arc length around it are searched.
        """
        n = len(self.points)
        if hint is None:
            candidates = np.arange(n)
        else:
            half = int(window / self.spacing)
            candidates = (np.arange(hint - half, hint + half + 1)) % n
        d = self.points[candidates] - xy
        index = int(candidates[np.argmin(np.einsum("ij,ij->i", d, d))])
        tangent = np.array([math.cos(self.headings[index]), math.sin(self.headings[index])])
        offset = xy - self.points[index]
        return index, float(tangent[0] * offset[1] - tangent[1] * offset[0])

    def curvature_ahead(self, index: int, distance: float) -> float:
        return float(self.curvatures[(index + int(round(distance / self.spacing))) % len(self.points)])

    def point_ahead(self, index: int, distance: float) -> np.ndarray:
        return self.points[(index + int(round(distance / self.spacing))) % len(self.points)]


def build_course(name: str, spacing: float = 0.05) -> Course:
    """The named course sampled every `spacing` metres; ValueError for an unknown name."""
    if name not in COURSE_SEGMENTS:
        raise ValueError(f"unknown course {name!r}; expected one of {', '.join(COURSES)}")
    if not 0.0 < spacing <= 0.5:
        raise ValueError(f"spacing must be in (0, 0.5] m, got {spacing}")
    xs, ys, hs, ks = [], [], [], []
    x = y = heading = 0.0
    carry = 0.0  # arc length already travelled past the last sample
    for kind, a, b in COURSE_SEGMENTS[name]:
        length = a if kind == "straight" else a * abs(b)
        curvature = 0.0 if kind == "straight" else math.copysign(1.0 / a, b)
        s = carry
        while s < length:
            if kind == "straight":
                px, py, ph = x + s * math.cos(heading), y + s * math.sin(heading), heading
            else:
                ph = heading + curvature * s
                px = x + (math.sin(ph) - math.sin(heading)) / curvature
                py = y - (math.cos(ph) - math.cos(heading)) / curvature
            xs.append(px)
            ys.append(py)
            hs.append(ph)
            ks.append(curvature)
            s += spacing
        carry = s - length
        if kind == "straight":
            x, y = x + length * math.cos(heading), y + length * math.sin(heading)
        else:
            end = heading + curvature * length
            x += (math.sin(end) - math.sin(heading)) / curvature
            y -= (math.cos(end) - math.cos(heading)) / curvature
            heading = end
    if math.hypot(x, y) > 1e-6 or abs(math.remainder(heading, 2 * math.pi)) > 1e-9:
        raise ValueError(f"course {name!r} does not close: ends at ({x:.3g}, {y:.3g}), heading {heading:.3g}")
    headings = np.unwrap(np.asarray(hs))
    return Course(name, np.column_stack([xs, ys]), np.mod(headings + math.pi, 2 * math.pi) - math.pi,
                  np.asarray(ks), spacing)


def course_from_points(points: np.ndarray, name: str = "path") -> Course:
    """A closed course through given points (a received nav_msgs/Path), resampled every ~0.05 m.

    Headings and curvatures come from central differences; ValueError for fewer than 3 distinct
    points or non-finite values.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or not np.all(np.isfinite(points)):
        raise ValueError("a course needs an N x 2 array of finite points")
    keep = np.r_[True, np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9]
    points = points[keep]
    if len(points) > 1 and np.linalg.norm(points[-1] - points[0]) < 1e-9:
        points = points[:-1]
    if len(points) < 3:
        raise ValueError("a course needs at least 3 distinct points")
    closed = np.vstack([points, points[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    spacing = float(s[-1] / max(int(round(s[-1] / 0.05)), 3))
    grid = np.arange(0.0, s[-1] - 1e-9, spacing)
    xy = np.column_stack([np.interp(grid, s, closed[:, 0]), np.interp(grid, s, closed[:, 1])])
    ahead, behind = np.roll(xy, -1, axis=0), np.roll(xy, 1, axis=0)
    headings = np.arctan2(ahead[:, 1] - behind[:, 1], ahead[:, 0] - behind[:, 0])
    turn = np.mod(np.roll(headings, -1) - np.roll(headings, 1) + math.pi, 2 * math.pi) - math.pi
    return Course(name, xy, headings, turn / (2 * spacing), spacing)
