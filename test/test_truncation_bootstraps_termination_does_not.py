"""Terminated vs truncated: a time limit's cut keeps gamma V(s') in the TD target, a termination does not.

On a time-limited task run through run_rollout, every critic step of ACIL is checked against the
TD target it must have used: r + gamma phi(s')^T w through a cut (and every ordinary step), r alone
at a termination. SPGE's rollout goes on through a cut and ends at a termination. Through the
mixer, a simulator's done and truncated flags reach the learner paired with their step, in any
arrival order.
"""

from __future__ import annotations

import random

import numpy as np
import pytest

from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.baselines import FixedMixture
from improper_ros.core.episode_ends import EpisodeEndPairing
from improper_ros.core.mixer_core import MixerCore
from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.core.spge import SPGE, SPGEConfig

GAMMA, BETA = 0.9, 0.1


class TimeLimitedWalk:
    """s = position + 1 (never 0, so phi(s) = s moves w); controller 0 steps on, controller 1 falls
    into a pit (terminated); the episode is cut after 4 steps (truncated)."""

    episodic = True
    state_dim = 1

    def reset(self) -> np.ndarray:
        self.t = 0
        return np.array([1.0])

    def step(self, controller: int) -> tuple[float, np.ndarray, bool, bool]:
        self.t += 1
        fell = controller == 1 and self.t >= 2
        return -1.0, np.array([1.0 + self.t]), fell, not fell and self.t >= 4


class CriticWatcher:
    """ACIL with each step's w before and after, and the flags it was given."""

    def __init__(self, learner: ACIL) -> None:
        self.learner = learner
        self.steps: list[tuple] = []

    def __getattr__(self, name):
        return getattr(self.learner, name)

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False, truncated=False):
        before = self.learner.critic_weights()
        self.learner.observe(state, controller, reward, next_state, probs_used, done, truncated)
        self.steps.append((float(state[0]), reward, float(next_state[0]), done, truncated, before,
                           self.learner.critic_weights()))


def test_the_td_target_keeps_gamma_v_at_the_cut_and_drops_it_at_a_termination() -> None:
    # critic phase only (T_c huge), H = 1, w warm: each observe is one step w += beta E phi(s)
    config = ACILConfig(features="identity", critic_step_size=BETA, discount=GAMMA, critic_batch=1,
                        critic_iterations=10**6, critic_init="warm", theta_init=[0.0, 0.0])
    watcher = CriticWatcher(ACIL(config, 2, 1))
    watcher.learner.set_critic_weights(np.array([-2.0]))
    rollout = run_rollout(TimeLimitedWalk(), watcher, UniformStream(3), steps=400)
    assert any(rollout.terminated) and not all(rollout.terminated)  # both endings happened
    kinds = {"cut": 0, "termination": 0, "ongoing": 0}
    for s, r, s_next, done, truncated, before, after in watcher.steps:
        w = before[0]
        if done and not truncated:
            kinds["termination"] += 1
            target = r
        else:
            kinds["cut" if truncated else "ongoing"] += 1
            target = r + GAMMA * s_next * w
            assert s_next * w != 0.0  # gamma V(s') is really part of the target
        assert after[0] == pytest.approx(w + BETA * (target - s * w) * s, rel=1e-12)
    assert min(kinds.values()) >= 10, kinds
    # the cut is the 4th step's s' = 5: the learner saw the state the episode ended in, not a reset one
    assert all(step[2] == 5.0 for step in watcher.steps if step[4])


def test_a_cut_bootstraps_like_an_ordinary_step_and_a_termination_does_not() -> None:
    def step_with(**flags) -> float:
        learner = ACIL(ACILConfig(features="identity", critic_step_size=BETA, discount=GAMMA, critic_batch=1,
                                  critic_iterations=5, critic_init="warm"), 2, 1)
        learner.set_critic_weights(np.array([3.0]))
        learner.observe(np.array([1.0]), 0, 0.5, np.array([2.0]), **flags)
        return float(learner.critic_weights()[0])

    ongoing = 3.0 + BETA * (0.5 + GAMMA * 2.0 * 3.0 - 3.0)
    assert step_with() == pytest.approx(ongoing)
    assert step_with(done=True, truncated=True) == pytest.approx(ongoing)
    assert step_with(truncated=True) == pytest.approx(ongoing)
    assert step_with(done=True) == pytest.approx(3.0 + BETA * (0.5 - 3.0))


def test_spge_rollout_goes_on_through_a_cut_and_ends_at_a_termination() -> None:
    config = SPGEConfig(rollouts=3, rollout_length=3, discount=0.5)
    learner = SPGE(config, 2, seed=0)
    zero = np.zeros(1)
    learner.observe(zero, 0, 1.0, zero, done=True, truncated=True)  # a cut: the rollout continues
    assert learner.state.rollouts_done == 0 and learner.state.rollout_steps == 1
    learner.observe(zero, 0, 1.0, zero)
    learner.observe(zero, 0, 1.0, zero, done=True)  # a fall: the rollout ends, return 1 + 0.5 + 0.25
    assert learner.state.rollouts_done == 1 and learner.state.returns == [1.75]


class FlagRecorder(FixedMixture):
    def __init__(self) -> None:
        super().__init__([0.5, 0.5], 2)
        self.seen: list[tuple[float, bool, bool]] = []

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False, truncated=False):
        self.seen.append((reward, done, truncated))


@pytest.mark.parametrize("seed", range(5))
def test_the_mixer_pairs_done_and_truncated_with_their_step_in_any_arrival_order(seed: int) -> None:
    rng = random.Random(seed)
    learner = FlagRecorder()
    core = MixerCore(["a", "b"], learner, seed=seed, command_timeout=1e9, episodic=True, truncation=True)
    steps = 60
    # step k: reward k; ends every 7th step, every 3rd ending a cut
    ends = [(k % 7 == 6, k % 7 == 6 and k % 3 == 0) for k in range(steps)]
    for name in ("a", "b"):
        core.on_command(name, 0, now=0.0)
    pending: dict[str, list] = {"reward": [], "done": [], "truncated": []}
    for k in range(steps + 1):
        core.on_state(np.array([float(k)]), now=float(k))
        for name in ("a", "b"):
            core.on_command(name, 0, now=float(k))
        if k == steps:
            break
        pending["reward"].append(float(k))
        pending["done"].append(ends[k][0])
        pending["truncated"].append(ends[k][1])
        # deliver a random part of each topic's queue, in order within the topic
        for topic in rng.sample(list(pending), 3):
            for _ in range(rng.randint(0, len(pending[topic]))):
                value = pending[topic].pop(0)
                {"reward": core.on_reward, "done": core.on_done, "truncated": core.on_truncated}[topic](value)
    for topic in rng.sample(list(pending), 3):
        for value in pending[topic]:
            {"reward": core.on_reward, "done": core.on_done, "truncated": core.on_truncated}[topic](value)
    assert [(float(k), *ends[k]) for k in range(steps)] == learner.seen
    assert sum(cut for _, cut in ends) >= 3 and sum(done and not cut for done, cut in ends) >= 3


def test_episode_end_pairing_is_first_in_first_out() -> None:
    pairing = EpisodeEndPairing()
    assert pairing.on_truncated(True) == []
    assert pairing.on_truncated(False) == []
    assert pairing.on_done(True) == [(True, True)]
    assert pairing.on_done(False) == [(False, False)]
    # a truncated flag implies the episode ended, whatever done said
    assert pairing.on_done(False) == [] and pairing.on_truncated(True) == [(True, True)]
