"""Courses for the diff-drive robot: densely sampled centre lines with heading and curvature.

A built-in course is built from segments (a straight of length l, or an arc of radius r turning by
an angle, left positive) and sampled every `spacing` metres; it starts at the origin heading +x and
must close on itself (checked). Two are named:

- rounded_rectangle: a 16 m x 8 m rectangle with 2.5 m corner radii (curvature 0.4 /m);
- chicane: the same rectangle with 4 m corner radii (0.25 /m) and, on its first straight, an S
  of four 1 m-radius arcs (1.0 /m), so its curvatures differ by 4x.

A team's own course comes from waypoints (`course_from_points`; a file: course_file.py), closed
or open: closed when the last waypoint repeats the first. Open, the course has two ends: the
robot starts at the first waypoint and an episode ends at the last (envs/diffdrive.py).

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
    closed: bool = True  # open: the last point is the end, nothing wraps round

    @property
    def length(self) -> float:
        return (len(self.points) - (0 if self.closed else 1)) * self.spacing

    def _ahead(self, index: int, distance: float) -> int:
        ahead = index + int(round(distance / self.spacing))
        return ahead % len(self.points) if self.closed else min(max(ahead, 0), len(self.points) - 1)

    def project(self, xy: np.ndarray, hint: int | None = None, window: float = 2.0) -> tuple[int, float]:
        """(index of the nearest centre-line point, signed cross-track error: left of the line positive).

        With a hint, only points within `window` metres of arc length around it are searched.
        """
        n = len(self.points)
        if hint is None:
            candidates = np.arange(n)
        else:
            half = int(window / self.spacing)
            candidates = np.arange(hint - half, hint + half + 1)
            candidates = candidates % n if self.closed else candidates[(candidates >= 0) & (candidates < n)]
        d = self.points[candidates] - xy
        index = int(candidates[np.argmin(np.einsum("ij,ij->i", d, d))])
        tangent = np.array([math.cos(self.headings[index]), math.sin(self.headings[index])])
        offset = xy - self.points[index]
        return index, float(tangent[0] * offset[1] - tangent[1] * offset[0])

    def curvature_ahead(self, index: int, distance: float) -> float:
        return float(self.curvatures[self._ahead(index, distance)])

    def point_ahead(self, index: int, distance: float) -> np.ndarray:
        return self.points[self._ahead(index, distance)]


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


CLOSING_DISTANCE = 1e-3  # m: a last waypoint this close to the first closes the course
RESAMPLE_SPACING = 0.05  # m, as the built-in courses


def course_from_points(points: np.ndarray, name: str = "path") -> Course:
    """A course through waypoints (a course file, a received nav_msgs/Path), resampled every ~0.05 m.

    Closed when the last waypoint repeats the first (within CLOSING_DISTANCE), open otherwise.
    Waypoints are joined by straight lines; headings are the resampled line's (central differences,
    one-sided at an open course's ends). Curvature: each waypoint's tangent points from the waypoint
    before it to the one after, and a segment's curvature is the turn from its first waypoint's
    tangent to its last one's over its length; so waypoints sampled along an arc give the arc's
    curvature all along, not a spike at each waypoint, and a bare corner's turn is spread over the
    segments beside it. ValueError for fewer than 3 distinct points or non-finite values.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or not np.all(np.isfinite(points)):
        raise ValueError("a course needs an N x 2 array of finite points")
    keep = np.r_[True, np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9]
    points = points[keep]
    closed = len(points) > 1 and bool(np.linalg.norm(points[-1] - points[0]) < CLOSING_DISTANCE)
    if closed:
        points = points[:-1]
    if len(points) < 3:
        raise ValueError("a course needs at least 3 distinct points")
    line = np.vstack([points, points[:1]]) if closed else points
    seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    spacing = float(s[-1] / max(int(round(s[-1] / RESAMPLE_SPACING)), 3))
    if closed:
        grid = np.arange(0.0, s[-1] - 1e-9, spacing)
    else:
        grid = np.linspace(0.0, s[-1], int(round(s[-1] / spacing)) + 1)
    xy = np.column_stack([np.interp(grid, s, line[:, 0]), np.interp(grid, s, line[:, 1])])
    headings = _tangent_angles(xy, closed)
    tangents = _tangent_angles(points, closed)
    ends = np.roll(tangents, -1) if closed else tangents[1:]
    turns = np.mod(ends - tangents[: len(ends)] + math.pi, 2 * math.pi) - math.pi
    segment = np.clip(np.searchsorted(s, grid, side="right") - 1, 0, len(seg) - 1)
    return Course(name, xy, headings, (turns / seg)[segment], spacing, closed)


def _tangent_angles(points: np.ndarray, closed: bool) -> np.ndarray:
    """Direction from each point's predecessor to its successor (one-sided at an open line's ends)."""
    if closed:
        ahead, behind = np.roll(points, -1, axis=0), np.roll(points, 1, axis=0)
    else:
        ahead, behind = np.vstack([points[1:], points[-1:]]), np.vstack([points[:1], points[:-1]])
    return np.arctan2(ahead[:, 1] - behind[:, 1], ahead[:, 0] - behind[:, 0])
