"""Dwell time as a decision process: a controller held for k ticks is one decision.

With `hold_ticks` k the mixer samples a controller and keeps it for k ticks.
The learner then works on the k-step decision chain instead of the tick
chain: its state is the state at the decision, its action the controller,
its reward the discounted sum over the k ticks, R = sum_j gamma^j r_j
(j = 0..k-1), and its discount gamma^k per decision (`decision_discount`).
That changes the decision process the paper's algorithm is run on, not the
algorithm: ACIL sees ordinary transitions (s, m, R, s') of a Markov chain
whose step is k ticks. k = 1 is the tick chain itself, unchanged.

A decision cut short (its controller went stale, an override or a lock held
the mixture off, a transition was lost) is not a k-step transition of that
chain, so it is dropped and counted; only an episode end may close a decision
early, as its last transition (nothing is bootstrapped after it).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from improper_ros.core.pairing import Transition


def decision_discount(discount: float, hold_ticks: int) -> float:
    """gamma^k: the discount between two decisions of hold_ticks ticks each."""
    return float(discount) ** int(hold_ticks)


@dataclass
class _Partial:
    first: Transition
    decision: int
    ticks: int
    reward: float
    last: Transition


class DecisionChain:
    """Per-tick transitions in, one transition per completed decision out."""

    def __init__(self, hold_ticks: int = 1, discount: float = 0.9) -> None:
        if hold_ticks < 1:
            raise ValueError(f"hold_ticks must be >= 1, got {hold_ticks}")
        self.hold_ticks = hold_ticks
        self.discount = discount  # gamma per tick, for the reward sum
        self.cut = 0  # decisions dropped unfinished
        self._partial: _Partial | None = None

    def push(self, transition: Transition, decision: int, position: int) -> list[Transition]:
        """Tick transition number `position` (0-based) of decision `decision`; the decisions it completes."""
        if self.hold_ticks == 1:
            return [transition]
        partial = self._partial
        continues = (
            partial is not None
            and partial.decision == decision
            and position == partial.ticks
            and transition.tick == partial.last.tick + 1
        )
        if not continues:
            if partial is not None:
                self.cut += 1
            self._partial = None
            if position != 0:
                return []  # the start of this decision was lost: it cannot be summed
            partial = self._partial = _Partial(transition, decision, 0, 0.0, transition)
        partial.reward += self.discount**position * transition.reward
        partial.ticks += 1
        partial.last = transition
        if partial.ticks < self.hold_ticks and not transition.done:
            return []
        self._partial = None
        return [replace(partial.first, reward=partial.reward, next_state=transition.next_state, done=transition.done,
                        truncated=transition.truncated)]

    def reset(self) -> None:
        if self._partial is not None:
            self.cut += 1
        self._partial = None
