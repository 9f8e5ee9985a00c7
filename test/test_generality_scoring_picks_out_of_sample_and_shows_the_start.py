"""The suite's scoring rules on results whose answer is known by construction (scoring.py)."""

from __future__ import annotations

import math

import pytest

from improper_ros.experiments.generality.scoring import TARGET, leave_one_out, steps_to, summarise


def _results(values: list[float], departures: list[int] | None = None) -> list[dict]:
    return [{"value": v, **({} if departures is None else {"departures": d})}
            for v, d in zip(values, departures or values, strict=True)]


def test_the_best_fixed_mixture_is_picked_on_the_other_seeds() -> None:
    """A and C are each best on two seeds and worst on the other two: picked on its own seed, the best scores 10 on
    every seed; picked on the other three, the pick is always the one that loses on the held-out seed (0)."""
    lucky_even = _results([10, 0, 10, 0])
    steady = _results([4, 4, 4, 4])
    lucky_odd = _results([0, 10, 0, 10])
    fixed = [{"probabilities": [1.0, 0.0], "results": _results([-5, -5, -5, -5])},
             {"probabilities": [0.0, 1.0], "results": _results([-6, -6, -6, -6])},
             *({"probabilities": [p, 1 - p], "results": r} for p, r in ((0.25, lucky_even), (0.5, steady),
                                                                       (0.75, lucky_odd)))]
    assert leave_one_out([entry["results"] for entry in fixed]) == [4, 2, 4, 2]
    summary = summarise(fixed, {})
    assert summary["best_fixed_in_sample"]["metrics"]["value"] == 10
    assert summary["best_fixed"]["metrics"]["value"] == 0
    assert summary["best_fixed_picks"] == [[0.75, 0.25], [0.25, 0.75], [0.75, 0.25], [0.25, 0.75]]


def test_fewer_departures_beat_a_better_mean() -> None:
    fewer = _results([1, 1, 1], [0, 0, 0])
    better_but_leaving = _results([5, 5, 5], [1, 1, 1])
    assert leave_one_out([better_but_leaving, fewer]) == [1, 1, 1]


def test_scores_are_on_the_scale_from_the_worse_base_to_the_best_fixed_and_the_start_is_shown() -> None:
    """Worse base -20, best fixed -2: a learner ending at -11 scores 0.5; one that starts at the best and ends at the
    worse base made things worse, and its row says so (start 1, final 0)."""
    fixed = [{"probabilities": [1.0, 0.0], "results": _results([-10] * 3)},
             {"probabilities": [0.0, 1.0], "results": _results([-20] * 3)},
             {"probabilities": [0.5, 0.5], "results": _results([-2] * 3)}]
    halfway = [{"steps": [0, 10, 20], "results": _results([-20, -2, -11])} for _ in range(3)]
    worse = [{"steps": [0, 10, 20], "results": _results([-2, -2, -20])} for _ in range(3)]
    holds = [{"steps": [0, 10, 20], "results": _results([-20, -2, -2])} for _ in range(3)]
    summary = summarise(fixed, {"halfway": halfway, "worse": worse, "holds": holds})
    assert summary["worst_base"] == 1
    assert summary["best_base"]["score"] == pytest.approx(10 / 18)
    assert summary["uniform"]["score"] == pytest.approx(1.0)
    rows = summary["learners"]
    assert (rows["halfway"]["start"], rows["halfway"]["final"]) == (pytest.approx(0.0), pytest.approx(0.5))
    assert (rows["worse"]["start"], rows["worse"]["final"]) == (pytest.approx(1.0), pytest.approx(0.0))
    assert rows["halfway"]["steps_to_target"] is None and rows["worse"]["steps_to_target"] is None
    assert rows["holds"]["steps_to_target"] == 10


def test_steps_to_a_target_count_only_a_hold_to_the_end() -> None:
    assert steps_to([0, 1, 2, 3], [0.0, 0.96, 0.5, 0.97], lambda x: x >= TARGET) == 3
    assert steps_to([0, 1, 2, 3], [0.0, 0.96, 0.97, 0.5], lambda x: x >= TARGET) is None
    assert steps_to([0, 1], [0.99, 0.99], lambda x: x >= TARGET) == 0


def test_one_seed_cannot_be_scored_out_of_sample() -> None:
    with pytest.raises(ValueError, match="two seeds"):
        leave_one_out([_results([1.0])])
    assert math.isnan(summarise([{"probabilities": [1.0, 0.0], "results": _results([1, 1])},
                                 {"probabilities": [0.0, 1.0], "results": _results([1, 1])}],
                                {})["best_fixed"]["score"])
