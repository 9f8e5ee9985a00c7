"""Timer-mode pairing: a tick's reward is what the reward topic said during that tick.

With `tick: timer` the mixer ticks at its own rate and the reward topic runs
at another (a simulator's physics rate, a slow tracking monitor). First-in
first-out pairing (pairing.TransitionAssembler, lock-step's rule) then slips:
at three rewards per tick the k-th reward, published during tick k/3, would
be taken as tick k's. Here tick t owns the window [tick t, tick t+1): every
reward message received in it, and nothing else. When tick t+1 opens, tick
t's transition (s_t, m_t, r_t, s_{t+1}) is complete:

- r_t aggregates the window's rewards (`reward_aggregation`): `mean`
  (default; a sampled reward signal such as -|cross-track error|, whatever
  its rate), `sum` (rewards as increments, e.g. one per physics step) or
  `latest` (the last one received).
- A window with no reward message (a reward topic slower than the ticks, or
  a late one) is held, as the state is, by what the aggregation means:
  under `mean` and `latest` (a sampled signal) it gets the latest raw reward
  message of the episode, a zero-order hold of the signal (not the previous
  window's mean: that is older information than its own last sample); under
  `sum` (increments) it gets 0: no increment arrived in it, and holding one
  would count it twice (the sum over ticks stays the sum of the messages).
  Every tick closed without a reward message counts in `ticks_without_reward`.
  With no reward received yet in this episode (before the first, after a
  `done` or a reset) there is nothing to hold: the tick's transition is
  dropped and counted in `dropped` (with hold_ticks > 1 that cuts the
  decision, decision_chain.py).
- done_t is true when any `done` message in the window was true; truncated_t when such an
  ending was a cut (a time limit), so the learner still bootstraps from s_{t+1}.
- The window is cut at its first true `done`: r_t aggregates only the rewards
  that arrived before it. A reward arriving after the `done` in the same
  window is the next episode's (the simulator has reset), so it goes into no
  transition: the next episode's first tick starts at the next tick, after
  it. It is counted in `rewards_after_done` and is the new episode's latest
  reward (what an empty next window holds). This reads the order of two
  topics: the package's simulators publish a step's reward before its `done`
  from one node, and the mixer's loop serves ready subscriptions in the order
  they were made (reward first); a `done` that overtook its own step's reward
  would leave that reward to the next episode's hold.

A tick whose command was forwarded but must not be learned from (an override
input or a lock won it, `on_unlearned_forward`) still owns its window, so its
rewards cannot slide onto a learned tick; its transition is consumed unlearned
(`discarded`). A tick nothing was forwarded on has no transition either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from improper_ros.core.pairing import Transition

REWARD_AGGREGATIONS = ("mean", "sum", "latest")
_UNLEARNED = -1  # selection marker of a forwarded tick that must not be learned from


def check_aggregation(aggregation: str) -> str:
    if aggregation not in REWARD_AGGREGATIONS:
        raise ValueError(f"reward_aggregation {aggregation!r} is not one of {', '.join(REWARD_AGGREGATIONS)}")
    return aggregation


@dataclass
class _OpenTick:
    state: np.ndarray
    tick: int
    controller: int | None = None  # None: nothing forwarded; _UNLEARNED: forwarded, not learned from
    probs_used: np.ndarray | None = None
    total: float = 0.0  # of the rewards before the window's first episode end
    count: int = 0
    last: float = 0.0
    done: bool = False
    truncated: bool = False
    held_at_done: float | None = None  # what the window holds if no reward came before its `done`


class TickWindowAssembler:
    """Builds (s_t, m_t, r_t, s_{t+1}) from timer ticks and the rewards received between them."""

    # MixerCore's bound on per-tick bookkeeping, as pairing.TransitionAssembler's (one tick is open here)
    max_pending = 64

    def __init__(self, aggregation: str = "mean", uses_done: bool = False) -> None:
        self.aggregation = check_aggregation(aggregation)
        self.uses_done = uses_done
        self._open: _OpenTick | None = None
        self._held_reward: float | None = None  # the latest raw reward of this episode
        self.ticks_without_reward = 0  # closed ticks that received no reward message
        self.rewards_after_done = 0  # rewards of the next episode that arrived in a terminal tick's window
        self.discarded = 0  # transitions of unlearned ticks
        self.dropped = 0  # rewards before the first tick; ticks with no reward to hold

    def on_state(self, state: np.ndarray, tick: int) -> list[Transition]:
        """Tick `tick` opens with the (held) state; closes the previous tick's window."""
        closing, self._open = self._open, _OpenTick(state, tick)
        if closing is None:
            return []
        reward = self._close(closing)
        if closing.controller is None:
            return []
        if closing.controller == _UNLEARNED:
            self.discarded += 1
            return []
        if reward is None:
            self.dropped += 1
            return []
        return [Transition(closing.state, closing.controller, closing.probs_used, reward, state, closing.tick,
                           closing.done, closing.done and closing.truncated)]

    def on_selection(self, controller: int, probs_used: np.ndarray) -> None:
        """The controller chosen (and forwarded) at the open tick."""
        if self._open is None:
            raise RuntimeError("a selection needs a state first")
        if self._open.controller != _UNLEARNED:
            self._open.controller, self._open.probs_used = controller, probs_used

    def on_unlearned_forward(self) -> None:
        """Something the mixture did not sample was forwarded during the open tick: not learned from."""
        if self._open is not None:
            self._open.controller, self._open.probs_used = _UNLEARNED, None

    def on_reward(self, reward: float) -> list[Transition]:
        """A reward, for the open tick's window; transitions complete only when the next tick opens."""
        window = self._open
        if window is None:
            self.dropped += 1
            return []
        self._held_reward = reward
        if window.done:
            self.rewards_after_done += 1
            return []
        window.total += reward
        window.count += 1
        window.last = reward
        return []

    def on_done(self, done: bool, truncated: bool = False) -> list[Transition]:
        window = self._open
        if self.uses_done and window is not None and done:
            # an ending in the window is a cut only if every ending in it was one
            if not window.done:
                window.truncated, window.held_at_done = bool(truncated), self._held_reward
            else:
                window.truncated = window.truncated and bool(truncated)
            window.done = True
            self._held_reward = None  # the next episode's first tick must not take this one's reward
        return []

    def reset(self) -> None:
        """Forget the open tick and the held reward (an episode reset, a new learner or controller set)."""
        self._open = None
        self._held_reward = None

    def _close(self, window: _OpenTick) -> float | None:
        if window.count:
            if self.aggregation == "mean":
                return window.total / window.count
            return window.total if self.aggregation == "sum" else window.last
        self.ticks_without_reward += 1
        held = window.held_at_done if window.done else self._held_reward
        if held is None or self.aggregation != "sum":
            return held
        return 0.0
