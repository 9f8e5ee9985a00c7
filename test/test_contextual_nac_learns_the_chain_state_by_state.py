"""On the chain MDP a contextual mixture of K1 and K2 can pick, state by state, the controller that steps
forward there (K2 in s_5, K1 in s_6), which no stationary mixture can.

Contextual NAC (policy_features bias_state on the one-hot state, as bench/contextual.py) from
Theta_0 = [1, 0, ..., 0] per controller, pi = (0.5, 0.5) in every state: V(s_1) of that start is the best
stationary mixture's, 0.2993 (gamma = 0.9). Measured (2026-12-18, 8,000 steps, seeds 0-2): V(s_1) of the
last Theta 0.4299, 0.4298, 0.4297, a gain of 0.130 over the mixture (gamma^8 = 0.4305 is the most any
policy gets). The bound asks for half that gain on every seed.
"""

from __future__ import annotations

import numpy as np

from improper_ros.envs import chain_mdp
from improper_ros.experiments.contextual import bench as contextual
from improper_ros.experiments.paper.baselines import CHAIN_DISCOUNT


def test_contextual_nac_beats_the_best_stationary_mixture_on_the_chain() -> None:
    result = contextual.chain(3, 8_000)
    mixture = chain_mdp.exact_value((0.5, 0.5), CHAIN_DISCOUNT)
    assert result["mixture"] == mixture
    gain = np.asarray(result["contextual"]) - mixture
    assert np.all(gain > 0.065), result["contextual"]
