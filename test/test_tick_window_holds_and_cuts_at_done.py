"""The tick window's two rules at its edges (core/tick_window.py), each pinned so that the other choice fails.

- An empty window (no reward message during the tick) holds the latest raw reward under `mean` and
  `latest`, and gets 0 under `sum`. Holding the previous window's aggregate instead gives 2 where 3 is
  asserted (mean of [1, 3]); holding anything under `sum` gives 3 or 4 where 0 is asserted, and a stream
  with gaps then sums to more than its messages.
- A window is cut at its first true `done`: rewards after it are the next episode's. Averaging them into
  the terminal transition gives 1.5 where -2 is asserted (mean of [-2, 5]), 3 under `sum`, 5 under
  `latest`; they are the next episode's hold, so dropping them instead leaves the next empty tick
  unlearned where it is asserted to hold 5.
"""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.tick_window import REWARD_AGGREGATIONS, TickWindowAssembler


def feed(assembler: TickWindowAssembler, windows: list[list[float | str]]) -> list[tuple[int, float, bool]]:
    """One tick per window, controller 0 forwarded at each; "done" is a true done message in the window.
    Returns (tick, reward, done) of every transition completed (the last window is closed too)."""
    out = []
    for tick, window in enumerate([*windows, []]):
        out += [(t.tick, t.reward, t.done) for t in assembler.on_state(np.array([float(tick)]), tick)]
        assembler.on_selection(0, np.array([1.0]))
        for item in window:
            if item == "done":
                assembler.on_done(True)
            else:
                assembler.on_reward(float(item))
    return out


@pytest.mark.parametrize(("aggregation", "held"), [("mean", 3.0), ("latest", 3.0), ("sum", 0.0)])
def test_an_empty_window_holds_the_latest_sample_or_no_increment(aggregation: str, held: float) -> None:
    assembler = TickWindowAssembler(aggregation)
    rewards = [r for _, r, _ in feed(assembler, [[1.0, 3.0], [], []])]
    aggregate = {"mean": 2.0, "latest": 3.0, "sum": 4.0}[aggregation]
    assert rewards == [aggregate, held, held]
    assert assembler.ticks_without_reward == 2


def test_under_sum_the_ticks_add_up_to_the_messages_whatever_the_gaps() -> None:
    rng = np.random.default_rng(3)
    windows = [list(rng.uniform(-1, 0, size=rng.integers(0, 3))) for _ in range(200)]
    windows[0] = [-0.5]  # a reward before the first empty tick: every tick has something to hold
    rewards = [r for _, r, _ in feed(TickWindowAssembler("sum"), windows)]
    assert sum(not w for w in windows) > 40  # the gaps are exercised
    assert sum(rewards) == pytest.approx(sum(sum(w) for w in windows), abs=1e-12)


@pytest.mark.parametrize(("aggregation", "terminal", "next_held"),
                         [("mean", -2.0, 5.0), ("latest", -2.0, 5.0), ("sum", -2.0, 0.0)])
def test_rewards_after_done_are_the_next_episodes(aggregation: str, terminal: float, next_held: float) -> None:
    assembler = TickWindowAssembler(aggregation, uses_done=True)
    seen = feed(assembler, [[-1.0], [-2.0, "done", 5.0], []])
    assert seen == [(0, -1.0, False), (1, terminal, True), (2, next_held, False)]
    assert assembler.rewards_after_done == 1 and assembler.dropped == 0


@pytest.mark.parametrize("aggregation", REWARD_AGGREGATIONS)
def test_without_a_reward_after_done_the_next_episodes_first_empty_tick_is_dropped(aggregation: str) -> None:
    assembler = TickWindowAssembler(aggregation, uses_done=True)
    seen = feed(assembler, [[-1.0], [-2.0, "done"], [], [-3.0]])
    assert [(t, r) for t, r, _ in seen] == [(0, -1.0), (1, -2.0), (3, -3.0)]
    assert assembler.dropped == 1 and assembler.rewards_after_done == 0


def test_a_window_ending_without_its_own_reward_holds_its_episodes_latest() -> None:
    """done in a window with no reward before it: the terminal tick holds its own episode's -4, not the
    next episode's 7 that followed the done."""
    seen = feed(TickWindowAssembler("mean", uses_done=True), [[-4.0], ["done", 7.0]])
    assert seen == [(0, -4.0, False), (1, -4.0, True)]


def test_two_endings_in_one_window_keep_only_the_rewards_before_the_first() -> None:
    assembler = TickWindowAssembler("mean", uses_done=True)
    seen = feed(assembler, [[-1.0, -3.0, "done", -9.0, "done", 6.0], []])
    assert seen == [(0, -2.0, True), (1, 6.0, False)]
    assert assembler.rewards_after_done == 2
