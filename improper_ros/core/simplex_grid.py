"""The fixed mixtures a search or a race scores: every probability vector whose entries are multiples of a step."""

from __future__ import annotations

import itertools
import math

MAX_POINTS = 100_000  # a grid larger than this is a mistake in the step, not a search


def simplex_grid(num_controllers: int, step: float) -> list[tuple[float, ...]]:
    """Every probability vector over `num_controllers` whose entries are multiples of `step` (1/step an integer)."""
    n = round(1.0 / step) if step > 0 else 0
    if num_controllers < 1 or n < 1 or not math.isclose(n * step, 1.0, rel_tol=1e-9):
        raise ValueError(f"the step must divide 1 (1/step an integer), got {step}")
    if math.comb(n + num_controllers - 1, num_controllers - 1) > MAX_POINTS:
        raise ValueError(f"a step of {step} over {num_controllers} controllers makes more than {MAX_POINTS} mixtures")
    return [tuple(c / n for c in (*combo, n - sum(combo)))
            for combo in itertools.product(range(n + 1), repeat=num_controllers - 1) if sum(combo) <= n]
