"""Discrete-time constrained queueing networks (Sec. 2.2 and the appendix).

Each slot the scheduler picks one independent set of the conflict graph and
every non-empty queue in it drains one packet; then Bernoulli arrivals come:
Q_i(t+1) = min((Q_i(t) - D_i(t))^+ + A_i(t+1), buffer). The reward of the
slot is -sum_i Q_i(t+1), so the discounted return is the paper's backlog cost.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

Schedule = tuple[int, ...]

# Independent sets of the two-queue single-server system; the command is the index.
TWO_QUEUE_SCHEDULES: tuple[Schedule, ...] = ((0,), (1,), ())
# The paper's 4-queue path graph: queues i and i+1 conflict.
PATH4_SCHEDULES: tuple[Schedule, ...] = (
    (0,), (1,), (2,), (3,), (0, 2), (1, 3), (0, 3), (),
)
NETWORKS = {"two_queue": TWO_QUEUE_SCHEDULES, "path4": PATH4_SCHEDULES}


def path_graph_schedules(num_queues: int) -> tuple[Schedule, ...]:
    """All independent sets of a path graph on num_queues nodes (empty set last)."""
    sets = []
    for mask in range(1, 2**num_queues):
        members = tuple(i for i in range(num_queues) if mask >> i & 1)
        if all(b - a > 1 for a, b in zip(members, members[1:], strict=False)):
            sets.append(members)
    sets.sort(key=lambda s: (len(s), s))
    return (*sets, ())


@dataclass(frozen=True)
class RatePhase:
    """Arrival rates in force from slot `start` on."""

    start: int
    rates: tuple[float, ...]


@dataclass
class QueueNetworkConfig:
    rates: Sequence[float]
    schedules: Sequence[Schedule] = TWO_QUEUE_SCHEDULES
    buffer: int = 1000
    # Later rate phases (slot, rates): the paper's time-varying arrivals.
    rate_changes: Sequence[RatePhase] = field(default_factory=tuple)


class QueueNetwork:
    """N queues under a conflict graph; step(schedule index) -> (reward, queue lengths)."""

    _BLOCK = 4096  # arrivals drawn in blocks: one numpy call per 4096 slots

    def __init__(self, config: QueueNetworkConfig, seed: int = 0) -> None:
        self.num_queues = len(config.rates)
        for schedule in config.schedules:
            if any(not 0 <= q < self.num_queues for q in schedule):
                raise ValueError(f"schedule {schedule} names a queue outside 0..{self.num_queues - 1}")
        phases = [RatePhase(0, tuple(config.rates)), *sorted(config.rate_changes, key=lambda p: p.start)]
        for phase in phases:
            if len(phase.rates) != self.num_queues or not all(0.0 <= r <= 1.0 for r in phase.rates):
                raise ValueError(f"rates {phase.rates} must be {self.num_queues} values in [0, 1]")
        if config.buffer < 1:
            raise ValueError("buffer must be at least 1")
        self.schedules = tuple(tuple(s) for s in config.schedules)
        self.buffer = int(config.buffer)
        self._phases = phases
        self._rng = np.random.default_rng(seed)
        self.queues = [0] * self.num_queues
        self.slot = 0
        self._rates = np.array(phases[0].rates)
        self._next_phase = 1
        self._arrivals = self._draw_block()
        self._cursor = 0

    @property
    def rates(self) -> tuple[float, ...]:
        return tuple(float(r) for r in self._rates)

    def _draw_block(self) -> list[list[bool]]:
        return (self._rng.random((self._BLOCK, self.num_queues)) < self._rates).tolist()

    def reset(self) -> list[int]:
        self.queues = [0] * self.num_queues
        return list(self.queues)

    def step(self, action: int) -> tuple[float, list[int]]:
        """Serve schedule `action`, then add this slot's arrivals."""
        if not 0 <= action < len(self.schedules):
            raise ValueError(f"schedule index {action} outside 0..{len(self.schedules) - 1}")
        if self._next_phase < len(self._phases) and self.slot >= self._phases[self._next_phase].start:
            self._rates = np.array(self._phases[self._next_phase].rates)
            self._next_phase += 1
            self._arrivals, self._cursor = self._draw_block(), 0
        if self._cursor == self._BLOCK:
            self._arrivals, self._cursor = self._draw_block(), 0
        arrivals = self._arrivals[self._cursor]
        self._cursor += 1
        queues = self.queues
        for q in self.schedules[action]:
            if queues[q] > 0:
                queues[q] -= 1
        cap = self.buffer
        total = 0
        for i, arrived in enumerate(arrivals):
            if arrived and queues[i] < cap:
                queues[i] += 1
            total += queues[i]
        self.slot += 1
        return -float(total), list(queues)
