"""Lock-step pairs rewards first-in first-out, one per step: a reward message the node refuses (NaN,
outside reward_limits) must still take its step's place, or every later step learns its neighbour's
reward. Here each step's reward encodes the step; one in five is refused. Every learned transition
carries its own step's reward, and the refused steps are not learned. Without on_rejected_reward
(the refusal leaving no trace), the same stream slips from the first refusal on: the test sees that too.
"""

from __future__ import annotations

import numpy as np

from improper_ros.core.mixer_core import MixerCore


class Recorder:
    """A learner that records what it is taught (the core's Learner protocol, as far as the core uses it)."""

    def __init__(self) -> None:
        self.taught: list[tuple[int, float]] = []
        self.theta = np.zeros(2)

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        return np.array([0.5, 0.5])

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False, **_) -> None:
        self.taught.append((int(round(state[0])), reward))

    def __getattr__(self, name: str):
        raise AttributeError(name)


def run(steps: int, refuse_every: int, keep_pairing: bool) -> tuple[list[tuple[int, float]], set[int]]:
    core = MixerCore(["a", "b"], None, seed=1, command_timeout=1e9, now=0.0)
    learner = Recorder()
    core.state_dim = 1
    core.set_learner(learner)
    refused = set()
    for step in range(steps):
        core.on_state(np.array([float(step)]), float(step))
        for name in ("a", "b"):
            core.on_command(name, float(step), float(step))
        if step % refuse_every == refuse_every - 1:
            refused.add(step)
            if keep_pairing:
                core.on_rejected_reward()
        else:
            core.on_reward(-float(step))
    return learner.taught, refused


def test_a_refused_reward_consumes_its_step_and_nothing_slips() -> None:
    taught, refused = run(200, 5, keep_pairing=True)
    assert len(taught) >= 150
    assert all(reward == -float(step) for step, reward in taught)  # each step's own reward
    assert not {step for step, _ in taught} & refused


def test_without_it_the_pairing_slips_from_the_first_refusal() -> None:
    taught, refused = run(200, 5, keep_pairing=False)
    slipped = [step for step, reward in taught if reward != -float(step)]
    assert slipped and min(slipped) == min(refused)
