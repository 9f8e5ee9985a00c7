"""A team's own course from a file of x, y waypoints (metres, in the odom frame), YAML or CSV.

YAML (.yaml, .yml)::

    waypoints:          # [x, y] pairs; the robot starts at the first, heading to the second
      - [0.0, 0.0]
      - [10.0, 0.0]
      ...

CSV (.csv): one `x,y` pair per line; an optional first line `x,y`; blank lines and lines starting
with `#` are skipped.

Closed when the last waypoint repeats the first, open otherwise (envs/courses.py
course_from_points, which also computes headings and curvatures). Waypoints are joined by straight
lines: round a corner with waypoints along it (config/courses/l_track.yaml does).

Everything is checked before the course is used; each problem is one CourseFileError line:

- the file: its path is opened and nothing else (a symlink is refused rather than followed, so the
  file read is the one named); a regular file of at most MAX_BYTES;
- the waypoints: well-formed, finite, at most MAX_WAYPOINTS;
- the course: at least 3 distinct waypoints and MIN_LENGTH metres; its centre line never crosses
  itself (two segments that are not neighbours share no point).
"""

from __future__ import annotations

import csv
import io
import os
import stat
from pathlib import Path

import numpy as np
import yaml

from improper_ros.envs.courses import CLOSING_DISTANCE, Course, build_course, course_from_points

MAX_BYTES = 1 << 20  # 1 MiB: ten thousand waypoints in CSV take about 200 kB
MAX_WAYPOINTS = 10_000
MIN_LENGTH = 4.0  # m: twice the longest lookahead of the shipped followers, rounded up
SUFFIXES = {".yaml": "yaml", ".yml": "yaml", ".csv": "csv"}
ALLOWED = "a YAML (waypoints: [[x, y], ...]) or CSV (x,y per line) file of at least 3 waypoints"


class CourseFileError(ValueError):
    """A course file that cannot be used; str() is one line naming the file and the problem."""

    def __init__(self, path: Path, problem: str) -> None:
        super().__init__(f"course file {str(path)!r}: {problem}")
        self.path, self.problem = path, problem


def read_bounded(path: Path) -> bytes:
    """The bytes of `path` itself: no symlink followed, a regular file, at most MAX_BYTES."""
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | getattr(os, "O_NONBLOCK", 0))
    except OSError as error:
        if path.is_symlink():
            raise CourseFileError(path, "is a symlink; give the file itself") from None
        raise CourseFileError(path, f"cannot be opened ({error.strerror})") from None
    if not stat.S_ISREG(os.fstat(descriptor).st_mode):
        os.close(descriptor)
        raise CourseFileError(path, "is not a regular file")
    with os.fdopen(descriptor, "rb") as file:
        data = file.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise CourseFileError(path, f"is larger than {MAX_BYTES} bytes")
    return data


def _pairs_from_yaml(path: Path, text: str) -> list[object]:
    try:
        document = yaml.safe_load(text)
    except (yaml.YAMLError, RecursionError) as error:
        raise CourseFileError(path, f"is not YAML ({' '.join(str(error).split())[:160]})") from None
    if not isinstance(document, dict) or "waypoints" not in document:
        raise CourseFileError(path, "holds no 'waypoints:' list")
    extra = sorted(str(key) for key in document if key != "waypoints")
    if extra:
        raise CourseFileError(path, f"has unknown keys {', '.join(extra)} (only 'waypoints')")
    waypoints = document["waypoints"]
    if not isinstance(waypoints, list):
        raise CourseFileError(path, "'waypoints' is not a list of [x, y] pairs")
    return waypoints


def _pairs_from_csv(path: Path, text: str) -> list[object]:
    rows = [row for row in csv.reader(io.StringIO(text)) if row and not row[0].lstrip().startswith("#")]
    if rows and [cell.strip().lower() for cell in rows[0]] == ["x", "y"]:
        rows = rows[1:]
    return rows


def _number(value: object) -> float:
    if isinstance(value, bool):
        raise ValueError
    return float(value.strip()) if isinstance(value, str) else float(value)  # type: ignore[arg-type]


def parse_waypoints(path: Path, data: bytes) -> np.ndarray:
    """N x 2 finite waypoints from the file's bytes; CourseFileError naming the first bad entry."""
    kind = SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise CourseFileError(path, f"has suffix {path.suffix or '(none)'!r}; expected .yaml, .yml or .csv")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise CourseFileError(path, "is not UTF-8 text") from None
    pairs = _pairs_from_yaml(path, text) if kind == "yaml" else _pairs_from_csv(path, text)
    if len(pairs) > MAX_WAYPOINTS:
        raise CourseFileError(path, f"has {len(pairs)} waypoints, more than {MAX_WAYPOINTS}")
    points = np.empty((len(pairs), 2))
    for index, pair in enumerate(pairs):
        try:
            if not isinstance(pair, list | tuple) or len(pair) != 2:
                raise ValueError
            points[index] = [_number(pair[0]), _number(pair[1])]
        except (TypeError, ValueError):
            raise CourseFileError(path, f"waypoint {index + 1} is {str(pair)[:60]!r}, not an x, y pair of "
                                        "numbers") from None
        if not np.all(np.isfinite(points[index])):
            raise CourseFileError(path, f"waypoint {index + 1} is not finite ({pair})")
    return points


def first_crossing(points: np.ndarray, closed: bool) -> tuple[int, int] | None:
    """Indices (i, j) of two segments that are not neighbours and share a point, or None.

    Segment i joins waypoint i to i + 1 (and, closed, the last to the first)."""
    line = np.vstack([points, points[:1]]) if closed else points
    starts, ends = line[:-1], line[1:]
    count = len(starts)
    for i in range(count - 2):
        j = np.arange(i + 2, count)
        if closed and i == 0:
            j = j[:-1]  # the last segment ends where the first starts
        meets = _intersect(starts[i], ends[i], starts[j], ends[j]) if len(j) else np.zeros(0, dtype=bool)
        if np.any(meets):
            return i, int(j[np.argmax(meets)])
    return None


def _intersect(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Whether segment a-b meets each segment c[k]-d[k] (touching counts)."""
    def orientation(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        value = (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])
        return np.sign(np.where(np.abs(value) < 1e-12, 0.0, value))

    def on_segment(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:  # q on p-r, given collinear
        low, high = np.minimum(p, r) - 1e-12, np.maximum(p, r) + 1e-12
        return np.all((low <= q) & (q <= high), axis=-1)

    a, b = np.broadcast_to(a, c.shape), np.broadcast_to(b, c.shape)
    o1, o2, o3, o4 = orientation(a, b, c), orientation(a, b, d), orientation(c, d, a), orientation(c, d, b)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    touching = ((o1 == 0) & on_segment(a, c, b)) | ((o2 == 0) & on_segment(a, d, b)) \
        | ((o3 == 0) & on_segment(c, a, d)) | ((o4 == 0) & on_segment(c, b, d))
    return proper | touching


def load_course_file(path: Path) -> Course:
    """The course in `path`, checked whole (see the module docstring); CourseFileError otherwise."""
    path = Path(path)
    points = parse_waypoints(path, read_bounded(path))
    distinct = points[np.r_[True, np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9]] if len(points) else points
    closed = len(distinct) > 1 and bool(np.linalg.norm(distinct[-1] - distinct[0]) < CLOSING_DISTANCE)
    corners = distinct[:-1] if closed else distinct
    if len(corners) < 3:
        raise CourseFileError(path, f"has {len(corners)} distinct waypoints; a course needs at least 3")
    line = np.vstack([corners, corners[:1]]) if closed else corners
    length = float(np.sum(np.linalg.norm(np.diff(line, axis=0), axis=1)))
    if length < MIN_LENGTH:
        raise CourseFileError(path, f"is {length:.2f} m long; a course needs at least {MIN_LENGTH:g} m")
    crossing = first_crossing(corners, closed)
    if crossing is not None:
        i, j = crossing
        raise CourseFileError(path, f"crosses itself: the segment from waypoint {i + 1} meets the one from waypoint "
                                    f"{j + 1}")
    return course_from_points(np.vstack([corners, corners[:1]]) if closed else corners, name=path.stem)


def course_file_problem(value: str) -> str | None:
    """A parameter check: None when `value` is empty (no file) or a usable course file, else the problem."""
    if not value:
        return None
    try:
        load_course_file(Path(value))
    except CourseFileError as error:
        return error.problem
    return None


def load_course(name: str, course_file: Path | str | None = None) -> Course:
    """The course a robot runs: the one in `course_file` when given, else the built-in `name`."""
    return load_course_file(Path(course_file)) if course_file else build_course(name)
