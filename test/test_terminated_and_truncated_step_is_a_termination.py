"""A step that is both terminated and truncated is learned as a termination, by every learner.

gymnasium's TimeLimit sets both flags when the last allowed step also terminates (the pole fell
on step 500). The state it left is terminal, so nothing may be bootstrapped from it: the driver
(core.rollout.run_rollout, under learn_mixture too) hands the learner done=True, truncated=False;
ACIL's TD error of that step has no gamma V_w(s') term; SPGE closes its rollout there instead of
counting on into the next episode; the episode log says terminated. Before the fix the driver
passed truncated=True whenever truncated, and all three learned the step as a cut.
"""

from __future__ import annotations

import numpy as np

from improper_ros import learn_mixture
from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.core.spge import SPGE, SPGEConfig

LAST_STEP = 3  # the episode's 3rd step terminates and hits the time limit at once


class EndsTerminatedAndTruncated:
    """A ControlledEnv whose episodes end on step LAST_STEP with both flags; state = [1, step]."""

    state_dim = 2
    episodic = True

    def __init__(self) -> None:
        self.t = 0

    def reset(self) -> np.ndarray:
        self.t = 0
        return np.array([1.0, 0.0])

    def step(self, controller: int) -> tuple[float, np.ndarray, bool, bool]:
        self.t += 1
        end = self.t == LAST_STEP
        return 1.0, np.array([1.0, float(self.t)]), end, end


class Recorder:
    """A stationary learner that records the flags it is handed."""

    theta = np.zeros(2)

    def __init__(self) -> None:
        self.flags: list[tuple[bool, bool]] = []

    def probabilities(self, state=None) -> np.ndarray:
        return np.array([0.5, 0.5])

    def restart_probability(self) -> float:
        return 0.0

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False, truncated=False) -> None:
        self.flags.append((done, truncated))


def test_the_driver_hands_the_step_over_as_a_termination() -> None:
    learner = Recorder()
    rollout = run_rollout(EndsTerminatedAndTruncated(), learner, UniformStream(0), steps=2 * LAST_STEP)
    assert learner.flags == [(False, False), (False, False), (True, False)] * 2
    assert rollout.terminated == [True, True]


def test_acil_bootstraps_nothing_from_it() -> None:
    """AC with T_c = 1, H = B = 3: episode 1 is the critic batch, episode 2 the actor batch; theta by hand.

    phi(s) = s = [1, t]; rewards 1; gamma 0.9; w_0 = 0, so the critic's E_w are all 1 and
    w = beta/H sum phi(s) = 0.3 * [3, 3] / 3 = [0.3, 0.3]. The actor's E_w are then
    1 + 0.9 [1, 1] @ w - [1, 0] @ w = 1.24, 1 + 0.9 [1, 2] @ w - [1, 1] @ w = 1.21 and, on the terminal
    step, 1 - [1, 2] @ w = 0.1 (a cut would give 1 + 0.9 [1, 3] @ w - [1, 2] @ w = 1.18), and
    theta_1 = theta_0 + alpha/B sum E psi(m) with psi(m) = e_m - (1/2, 1/2).
    """
    config = ACILConfig(algorithm="ac", actor_step_size=1.0, critic_step_size=0.3, discount=0.9,
                        actor_batch=LAST_STEP, critic_batch=LAST_STEP, critic_iterations=1, features="identity",
                        critic_init="warm", restart="none", output_iterate="last")
    learner = ACIL(config, num_controllers=2, state_dim=2)
    rollout = run_rollout(EndsTerminatedAndTruncated(), learner, UniformStream(0), steps=2 * LAST_STEP)
    np.testing.assert_allclose(learner.critic_weights(), [0.3, 0.3])
    psi = np.eye(2)[rollout.selected[LAST_STEP:]] - 0.5
    expected = np.ones(2) + np.array([1.24, 1.21, 0.1]) @ psi / LAST_STEP
    np.testing.assert_allclose(learner.theta, expected)


def test_spge_closes_its_rollout_at_the_step() -> None:
    """A rollout of lt + 1 = 10 rewards: on a termination at step 3 it closes with 3 of them."""
    learner = SPGE(SPGEConfig(runs=1, rollouts=5, rollout_length=9, discount=1.0), num_controllers=2)
    run_rollout(EndsTerminatedAndTruncated(), learner, UniformStream(0), steps=2 * LAST_STEP)
    assert learner.state.rollouts_done == 2
    assert learner.state.returns == [3.0, 3.0]


class GymStyle:
    """gymnasium's API: TimeLimit's last step sets terminated and truncated together."""

    observation_space = None

    def __init__(self) -> None:
        self.inner = EndsTerminatedAndTruncated()

    def reset(self, seed=None):
        return self.inner.reset(), {}

    def step(self, action):
        reward, state, terminated, truncated = self.inner.step(int(action))
        return state, reward, terminated, truncated, {}


def test_learn_mixture_logs_and_learns_it_as_terminated() -> None:
    learner = SPGE(SPGEConfig(runs=1, rollouts=5, rollout_length=9, discount=1.0), num_controllers=2)
    result = learn_mixture(GymStyle(), [lambda s: 0, lambda s: 1], learner, steps=2 * LAST_STEP)
    assert result.terminated.tolist() == [True, True]
    assert learner.state.returns == [3.0, 3.0]
