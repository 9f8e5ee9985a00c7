"""learn_mixture and run_rollout say what a contextual mixture is: M state-averaged probabilities, named.

A contextual ACIL holds Theta (M x d) flat in theta: on the chain (10 one-hot states, f = [1, s],
d = 11) that is 22 weights for M = 2. Before, the rollout reported softmax over those 22 weights
as `probabilities` and learn_mixture as `final_probabilities`: shape (22,), a distribution over no
controllers at all. Now every recorded mixture has M entries: for a stationary learner pi_theta
(`mixture` "stationary"), for a contextual one the mean of pi_Theta(. | s_t) over the steps since
the previous checkpoint (`mixture` "state-averaged"), and the per-state probabilities come from
`result.learner.probabilities(state)`.
"""

from __future__ import annotations

import numpy as np

from improper_ros import learn_mixture
from improper_ros.core.acil_variants import build_acil
from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.envs import chain_mdp
from improper_ros.envs.controlled import ChainEnv

CONTEXTUAL = {"policy_features": "bias_state", "features": "identity", "robust_addons": ["nlms", "td_standardise"]}


class Spy:
    """Wraps a learner and keeps pi(. | s) of every state the driver asks about."""

    def __init__(self, learner) -> None:
        self.learner = learner
        self.seen: list[np.ndarray] = []

    def __getattr__(self, name):
        return getattr(self.learner, name)

    def probabilities(self, state=None):
        probs = self.learner.probabilities(state)
        self.seen.append(np.array(probs))
        return probs


def test_a_contextual_run_records_the_state_averaged_mixture() -> None:
    learner = build_acil("nac", 2, chain_mdp.NUM_STATES, CONTEXTUAL)
    assert learner.theta.shape == (22,)
    spy = Spy(learner)
    rollout = run_rollout(ChainEnv(0), spy, UniformStream(7), steps=250, record_every=100)
    assert rollout.probabilities.shape == (4, 2)  # steps 0, 100, 200, 250 (before: (4, 22))
    assert rollout.mixture == "state-averaged"
    seen = np.array(spy.seen[2:])  # the first two calls: is_contextual's probe and the checkpoint at step 0
    np.testing.assert_allclose(rollout.probabilities[1], seen[:100].mean(axis=0))
    np.testing.assert_allclose(rollout.probabilities[3], seen[200:250].mean(axis=0))
    np.testing.assert_allclose(rollout.probabilities.sum(axis=1), 1.0)


def test_learn_mixture_names_what_it_reports() -> None:
    result = learn_mixture(ChainEnv(0), None, build_acil("nac", 2, chain_mdp.NUM_STATES, CONTEXTUAL), steps=300)
    assert result.final_probabilities.shape == (2,) and result.probabilities.shape[1] == 2
    assert result.mixture == "state-averaged"
    per_state = result.learner.probabilities(chain_mdp.one_hot(4))
    assert per_state.shape == (2,)
    stationary = learn_mixture(ChainEnv(0), None, build_acil("nac", 2, chain_mdp.NUM_STATES, {}), steps=300)
    assert stationary.mixture == "stationary" and stationary.final_probabilities.shape == (2,)
