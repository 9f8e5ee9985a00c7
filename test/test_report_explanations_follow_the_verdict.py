"""The paper report's explanations (EXP3 against ACIL, SPGE on the path graph) are printed only where the
run's numbers support them: the same renderer, fed a run that goes the other way, says so instead."""

from __future__ import annotations

from improper_ros.experiments.paper.report import exp3_lines, path_graph_lines

NAMES = ["max_weight", "mer", "serve:0+2", "serve:1+3", "serve:0+3"]
AT_MER, AT_MW = [0.0, 1.0, 0.0, 0.0, 0.0], [0.9, 0.1, 0.0, 0.0, 0.0]


def _exp3_case(exp3: float) -> dict:
    return {"nac_equal_rates": {"baselines": {"learners": {"exp3": exp3, "nac": 4.9, "ac": 4.9},
                                              "best_fixed": [[0.5, 0.5], 4.89]}}}


def test_the_exp3_explanation_follows_the_verdict() -> None:
    (worse,) = exp3_lines(_exp3_case(999.6))
    assert "EXP3 is worse" in worse and "cannot reach the stabilising mixture" in worse
    (better,) = exp3_lines(_exp3_case(3.0))
    assert "EXP3 is NOT worse" in better and "cannot reach" not in better and "contradicts" in better


def _path4(hits: list) -> dict:
    finals = [AT_MER if h is not None else AT_MW for h in hits]
    return {"spge_path4": {"case": {"controllers": NAMES}, "steps": 1000, "phases": [{"default": {"hits": hits}}],
                           "default": {"finals": finals}}}


def _analysis(paired: float, low: float) -> dict:
    return {"pairs": 100, "rollout_length": 500, "discount": 0.998, "p_low": 0.1,
            "mer": {"mean": 413.0, "stderr": 22.0, "paired_std": paired, "unpaired_std": 1957.0},
            "low_mer": {"mean": low, "stderr": 8.0}}


def test_the_path_graph_explanations_follow_the_numbers() -> None:
    all_reached = path_graph_lines(_path4([10, 20]), None, _analysis(219.0, 28.0))
    assert "2 of 2 trials" in all_reached[0]
    assert "which is why the default variant pairs" in all_reached[1]
    assert "nearly flat" in all_reached[1] and "every trial above reached MER" in all_reached[1]
    assert "a trial that drifts there" not in all_reached[1]

    one_stuck = path_graph_lines(_path4([10, None]), None, _analysis(219.0, 28.0))
    assert "1 of 2 trials" in one_stuck[0] and "a trial that drifts there gets little gradient" in one_stuck[1]

    other_way = path_graph_lines(_path4([10, None]), None, _analysis(3000.0, 60.0))
    assert "which is why" not in other_way[1] and "pairing does not reduce the spread" in other_way[1]
    assert "nearly flat" not in other_way[1] and "not flat near MaxWeight" in other_way[1]
