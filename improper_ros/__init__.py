"""improper_ros: learn online how to mix the controllers a robot already has.

The Python API (numpy and scipy only; the ROS nodes live in improper_ros.nodes, the gymnasium
adapter and environments in improper_ros.gym):

- make_learner(spec, num_controllers, state_dim): ACIL or SPGE from ACILConfig / SPGEConfig,
  an algorithm name or a settings mapping (unknown names refused, with the nearest valid ones)
- learn_mixture(env, policies, learner, steps=... | episodes=..., seed=...) -> MixtureResult
- evaluate_mixture(env, policies, probabilities, episodes, seed) -> Evaluation
- learn_from_bags(bags, out=..., report=..., horizon=...) -> LearnedMixture: a fixed mixture learned
  off-policy from recorded mixer runs, written as a checkpoint the mixer loads (imported on first
  use: it reads bags and plots, so it needs rosbags and matplotlib)
"""

from improper_ros.api.learn import Evaluation, MixtureResult, evaluate_mixture, learn_mixture, make_learner
from improper_ros.core.acil import ACILConfig
from improper_ros.core.spge import SPGEConfig

__all__ = ["ACILConfig", "Evaluation", "LearnRefused", "LearnedMixture", "MixtureResult", "SPGEConfig",
           "evaluate_mixture", "learn_from_bags", "learn_mixture", "make_learner"]

_FROM_BAGS = ("LearnRefused", "LearnedMixture", "learn_from_bags")


def __getattr__(name: str) -> object:
    """The bag learner on first use, so that `import improper_ros` stays numpy and scipy only."""
    if name in _FROM_BAGS:
        from improper_ros.api import learn_from_bags as module

        return getattr(module, name)
    raise AttributeError(f"module 'improper_ros' has no attribute {name!r}")
