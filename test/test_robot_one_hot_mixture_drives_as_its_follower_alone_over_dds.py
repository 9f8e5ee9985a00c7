"""A one-hot mixture through the mixer drives the robot as its follower alone does, over DDS.

For every follower of config/robot_demo.yaml on both built-in courses, bench/robot_transparency.py's
runner starts the real graph twice: the follower alone, its command remapped onto cmd_vel; and the three
followers with the mixer (timer, 20 Hz sim time, algorithm fixed, the follower's one-hot
fixed_probabilities, forwarding on_arrival) onto cmd_vel. A listener in the test measures the mean
|cross-track error| from odom and the received course. The bound is the issue's: within 10 % of the
follower alone's or 0.005 m, whichever allows more.

Shortened from the bench's 30 s warm-up and 100 s window to WARMUP and WINDOW sim seconds after the robot
first moves, so the runs fit a test; the same stretch of course for both runs, so the comparison is like for
like. A follower that leaves the track alone (short_lookahead on the chicane) is not repeatable: where it is
reset decides the rest of the window. Runs of it alone measured 0.243 m (4 departures), 0.379 m (2), 0.2885
(4), 0.2823 (3) and 0.2742 (5): a factor 1.56 from the lowest to the highest. Two runs alone can land close
together (0.2823 and 0.2742 in one CI run, whose run through the mixer measured 0.3845 m, 1 departure), so
the issue's 10 % cannot tell the mixer from the follower's own chaos there. For such a follower the test
asks that the run through the mixer leaves the track too and that its mean |cte| is within DEPARTING_SPREAD
of the range of two runs alone: 3.2, the spread of every run alone measured so far, from 0.122 m (6
departures, twice in one quiet CI run, whose run through the mixer measured 0.309 m with 2) to 0.379 m.
(It was 1.6, the spread of the first five runs alone, until that CI run.) Measured on a 2-core machine under a load
average of about 19 (the simulator reached 0.4 to 1.1 sim s per wall s), `bench/robot_transparency.py
--warmup 10 --window 30` (this test's window), alone against through the mixer: rounded rectangle
short_lookahead 0.0002 / 0.0002 m (sample-and-hold per tick: 0.0995 m, 2 departures), long_lookahead
0.0804 / 0.0792, careful 0.0785 / 0.0780; chicane long_lookahead 0.0474 / 0.0471, careful 0.0393 /
0.0391, short_lookahead 0.2885 (4 departures) / 0.3256 (4). Two runs of long_lookahead alone on the
chicane: 0.0479 and 0.0477 m.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest
from requirements import require

require("rclpy")

pytestmark = pytest.mark.ros

WARMUP, WINDOW = 10.0, 30.0
DEPARTING_SPREAD = 3.2  # a follower that leaves the track alone: its runs alone spread by a factor 3.1
BENCH = Path(__file__).resolve().parents[1] / "bench" / "robot_transparency.py"


def _bench():
    spec = importlib.util.spec_from_file_location("robot_transparency_bench", BENCH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


bench = _bench()


@pytest.mark.parametrize("course", ["rounded_rectangle", "chicane"])
@pytest.mark.parametrize("follower", bench.FOLLOWERS)
def test_the_mixer_is_transparent_for_a_one_hot_mixture(course: str, follower: str, ros_domain_id: int,
                                                        tmp_path: Path) -> None:
    alone = [bench.run_graph(course, follower, None, ros_domain_id, tmp_path / "alone", WARMUP, WINDOW)]
    through = bench.run_graph(course, follower, "on_arrival", ros_domain_id, tmp_path / "mixer", WARMUP, WINDOW)
    if alone[0].departures:  # not repeatable alone: a second run gives the follower's own spread
        alone.append(bench.run_graph(course, follower, None, ros_domain_id, tmp_path / "alone2", WARMUP, WINDOW))
    for run in (*alone, through):
        assert run.odom_messages > 0.9 * 60 * WINDOW, "the listener heard the whole window"
    low, high = min(r.mean_abs_cte for r in alone), max(r.mean_abs_cte for r in alone)
    runs = ", ".join(f"{r.mean_abs_cte:.4f} m ({r.departures} departures)" for r in alone)
    said = f"{follower} on {course}: alone {runs}, through the mixer {through.mean_abs_cte:.4f} m"
    if alone[0].departures:
        assert through.departures > 0, said
        assert low / DEPARTING_SPREAD <= through.mean_abs_cte <= high * DEPARTING_SPREAD, said
    else:
        assert low - bench.allowed(low) <= through.mean_abs_cte <= high + bench.allowed(high), said
