"""The cartpole table run as the trial engine's pieces (the learning, each row's episodes in chunks, the
learned row after the learning) is run_table's table, number for number, at both operating points.

Small: 30 evaluation starts (chunks of 25 and 5), 2,000 learning steps, the table's 500-step episodes, in
which K1's episodes end at different steps at both points (so a chunk started at the wrong trial shows).
"""

from __future__ import annotations

import pytest

from improper_ros.experiments.paper import cartpole_table_pieces as pieces
from improper_ros.experiments.paper.cartpole_table import run_table
from improper_ros.experiments.trials.cache import normalise

TRIALS, LEARNING_STEPS, MAX_STEPS, SEED = 30, 2_000, 500, 3


@pytest.mark.parametrize("point", ["paper", "harsh"])
def test_the_pieces_joined_are_the_table(point: str) -> None:
    settings = (point, TRIALS, LEARNING_STEPS, MAX_STEPS, SEED)
    whole = run_table(pieces.config_at(*settings), progress=False)
    learned = normalise(pieces.learning(*settings))  # as the engine hands it on: through JSON
    assert pieces.chunks(TRIALS) == [(0, 25), (25, 5)]
    rows = {row: [pieces.episodes(*settings, row, first, count) for first, count in pieces.chunks(TRIALS)]
            for row in pieces.SINGLE_GAIN_ROWS}
    rows["learned"] = [pieces.episodes(*settings, "learned", 0, TRIALS, learned["probabilities"])]
    joined = pieces.table(learned, rows)
    assert normalise(joined) == normalise(whole)
    assert len({n for part in rows["K1"] for n in part["lengths"]}) > 1
