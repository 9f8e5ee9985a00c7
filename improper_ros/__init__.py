"""improper_ros: learn online how to mix the controllers a robot already has.

The Python API (numpy and scipy only; the ROS nodes live in improper_ros.nodes, the gymnasium
adapter and environments in improper_ros.gym):

- make_learner(spec, num_controllers, state_dim): ACIL or SPGE from ACILConfig / SPGEConfig,
  an algorithm name or a settings mapping (unknown names refused, with the nearest valid ones)
- learn_mixture(env, policies, learner, steps=... | episodes=..., seed=...) -> MixtureResult
- evaluate_mixture(env, policies, probabilities, episodes, seed) -> Evaluation
"""

from improper_ros.api.learn import Evaluation, MixtureResult, evaluate_mixture, learn_mixture, make_learner
from improper_ros.core.acil import ACILConfig
from improper_ros.core.spge import SPGEConfig

__all__ = ["ACILConfig", "Evaluation", "MixtureResult", "SPGEConfig", "evaluate_mixture", "learn_mixture",
           "make_learner"]
