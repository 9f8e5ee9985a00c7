"""Queue schedulers: each maps queue lengths to the index of a schedule to serve.

- serve:<q>[+<q>...]  always the same independent set (e.g. serve:0, serve:0+2)
- lqf                 longest queue first, then greedily the longest compatible ones
- max_weight          the set with the largest total backlog (Tassiulas-Ephremides)
- mer                 maximum egress rate: the set with most non-empty queues;
                      ties broken by `tie_break` (random | max_weight | first)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

QueuePolicy = Callable[[Sequence[int]], int]
POLICY_KINDS = ("serve:<queues>", "lqf", "max_weight", "mer")
TIE_BREAKS = ("random", "max_weight", "first")


def _schedule_index(schedules: Sequence[tuple[int, ...]], members: tuple[int, ...]) -> int:
    try:
        return [tuple(sorted(s)) for s in schedules].index(tuple(sorted(members)))
    except ValueError:
        raise ValueError(f"{'+'.join(map(str, members))} is not an independent set of this network") from None


def _argmax(scores: Sequence[float], rng: np.random.Generator | None) -> int:
    best = max(scores)
    ties = [i for i, s in enumerate(scores) if s == best]
    if rng is None or len(ties) == 1:
        return ties[0]
    return ties[int(rng.integers(len(ties)))]


def make_queue_policy(
    spec: str,
    schedules: Sequence[tuple[int, ...]],
    tie_break: str = "random",
    seed: int = 0,
) -> QueuePolicy:
    """Build the scheduler named by spec for a network with these schedules."""
    if tie_break not in TIE_BREAKS:
        raise ValueError(f"unknown tie_break {tie_break!r}; expected one of {', '.join(TIE_BREAKS)}")
    rng = np.random.default_rng(seed) if tie_break == "random" else None
    if spec.startswith("serve:"):
        try:
            members = tuple(int(q) for q in spec.removeprefix("serve:").split("+"))
        except ValueError:
            raise ValueError(f"bad controller {spec!r}: expected serve:<q> or serve:<q>+<q>") from None
        index = _schedule_index(schedules, members)
        return lambda queues: index
    if spec == "max_weight":
        def max_weight(queues: Sequence[int]) -> int:
            return _argmax([sum(queues[q] for q in s) for s in schedules], rng)
        return max_weight
    if spec == "mer":
        def mer(queues: Sequence[int]) -> int:
            egress = [sum(1 for q in s if queues[q] > 0) for s in schedules]
            if tie_break == "max_weight":
                # lexicographic: most non-empty queues, then largest backlog
                scale = 1 + sum(queues)
                egress = [e * scale + sum(queues[q] for q in s) for e, s in zip(egress, schedules, strict=True)]
            return _argmax(egress, rng)
        return mer
    if spec == "lqf":
        sets = [frozenset(s) for s in schedules]

        def lqf(queues: Sequence[int]) -> int:
            order = sorted(range(len(queues)), key=lambda q: -queues[q])
            if rng is not None:
                order = sorted(order, key=lambda q: (-queues[q], rng.random()))
            chosen: set[int] = set()
            for q in order:
                if queues[q] > 0 and any(chosen | {q} <= s for s in sets):
                    chosen.add(q)
            return _argmax([len(s & chosen) - len(s - chosen) for s in sets], None)
        return lqf
    raise ValueError(f"unknown queue controller {spec!r}; expected one of {', '.join(POLICY_KINDS)}")
