"""The researcher's entry points: make a learner, learn a mixture, evaluate one.

    learner = make_learner(ACILConfig(...), num_controllers=2, state_dim=4)
    result = learn_mixture(env, [policy_a, policy_b], learner, steps=20_000, seed=0)
    evaluate_mixture(env, [policy_a, policy_b], result.output_probabilities, episodes=20, seed=1)

env is a gymnasium-style environment with base policies (callables observation -> action), or
a ControlledEnv of envs.controlled with its controllers inside (policies=None). Learning
runs through core.rollout.run_rollout, the loop every in-process experiment uses,
and always honours the restarts a learner asks for (ACIL's s' ~ rho, SPGE's fresh rollouts).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from improper_ros.api.controlled import EpisodeLog, EpisodeRecorder, Policy, controlled_env
from improper_ros.api.settings import check_setting_names
from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.acil_variants import build_acil
from improper_ros.core.baselines import FixedMixture, check_probabilities
from improper_ros.core.features import FeatureMap
from improper_ros.core.learner import Learner
from improper_ros.core.learners import LEARNER_ALGORITHMS, refuse_foreign_settings, resolve_auto
from improper_ros.core.learners import make_learner as make_learner_by_name
from improper_ros.core.rollout import STATIONARY_MIXTURE, UniformStream, run_rollout
from improper_ros.core.spge import SPGE, SPGEConfig
from improper_ros.core.time_scale import time_scale_of

LearnerSpec = ACILConfig | SPGEConfig | Mapping[str, Any] | str


def make_learner(
    spec: LearnerSpec,
    num_controllers: int,
    state_dim: int = 1,
    *,
    features: FeatureMap | None = None,
    seed: int = 0,
    task: Any = None,
) -> Learner:
    """A mixture learner over num_controllers base controllers for states of size state_dim.

    spec: an ACILConfig (Alg. 2-3 exactly, its fields as given), an SPGEConfig, an algorithm name
    (nac, ac, spge, exp3, fixed, blocks, auto: the package defaults) or a settings mapping as the
    mixer's parameters ({"algorithm": "nac", "variant": "paper", "actor_step_size": 1e-3, ...}); a
    mapping's unknown names are refused with the nearest valid ones, and another algorithm's
    settings (spge with actor_step_size) naming the algorithms they belong to. features: ACIL's critic
    features, a map from a batch of states (rows) to features (rows), in place of the config's.
    seed: SPGE's and blocks' directions (an ACILConfig or mapping carries its own seed).
    task: the environment the learner is for (its `episodic` and `tick_seconds`: core.time_scale).
    With a task, an unset algorithm is `auto`, the rule that picks nac or blocks by the task's time
    scale (learn_mixture always gives its environment); without one it is nac, and auto is refused.
    """
    if num_controllers < 1 or state_dim < 1:
        raise ValueError(f"need at least one controller and one state dimension, got {num_controllers}, {state_dim}")
    if isinstance(spec, ACILConfig):
        return ACIL(spec, num_controllers, state_dim, phi=features)
    if features is not None and not _is_acil(spec):
        raise ValueError("features are the critic's: only ACIL (nac, ac) takes them")
    if isinstance(spec, SPGEConfig):
        return SPGE(spec, num_controllers, seed=seed)
    settings = {"algorithm": spec} if isinstance(spec, str) else dict(spec)
    check_setting_names(settings)
    algorithm = settings.pop("algorithm", "nac" if task is None else "auto")
    if algorithm not in LEARNER_ALGORITHMS:
        raise ValueError(f"unknown algorithm {algorithm!r}; expected one of {', '.join(LEARNER_ALGORITHMS)}")
    settings.setdefault("seed", seed)
    refuse_foreign_settings(algorithm, settings)
    algorithm, settings = resolve_auto(algorithm, settings, None if task is None else time_scale_of(task))
    if algorithm in ("nac", "ac"):
        return build_acil(algorithm, num_controllers, state_dim, settings, phi=features)
    return make_learner_by_name(algorithm, num_controllers, state_dim, settings)


def _is_acil(spec: LearnerSpec) -> bool:
    if isinstance(spec, str):
        return spec in ("nac", "ac", "auto")
    return isinstance(spec, Mapping) and spec.get("algorithm", "nac") in ("nac", "ac", "auto")


@dataclass
class MixtureResult:
    """What learn_mixture learned, and how it got there.

    `mixture` says what the probabilities are. "stationary": pi_theta = softmax(theta), the one
    mixture used in every state. "state-averaged" (a contextual learner, pi_Theta(m | s) =
    softmax(Theta f(s)), policy_features other than none): the mean of pi_Theta(. | s_t) over the
    states visited since the previous checkpoint; the per-state probabilities are
    `learner.probabilities(state)`, and `learner.theta` is Theta (M x d) flat.
    """

    final_probabilities: np.ndarray  # (M,): the mixture at the end (SPGE: unperturbed); see `mixture`
    output_probabilities: np.ndarray  # the algorithm's answer (ACIL: pi of the output iterate theta_T^; contextual:
    # at the latest state)
    steps: np.ndarray  # the checkpoints of the trajectory (steps done)
    probabilities: np.ndarray  # checkpoints x M: the mixture's trajectory; see `mixture`
    episode_returns: np.ndarray  # sum of rewards of every episode that ended (terminated or truncated)
    episode_lengths: np.ndarray  # their lengths
    terminated: np.ndarray  # per ended episode: True when it terminated, False when it was cut
    restarts: int  # transitions whose s' was a reset the learner asked for
    selected: np.ndarray  # the controller of every step
    mixture: str = STATIONARY_MIXTURE  # "stationary", or "state-averaged" for a contextual learner
    learner: Learner | None = None  # the learner itself: probabilities(state) per state

    @property
    def episodes(self) -> int:
        return len(self.episode_returns)

    @property
    def returns(self) -> np.ndarray:
        """The ended episodes' returns (episode_returns), by the name Evaluation uses."""
        return self.episode_returns


@dataclass
class Evaluation:
    """evaluate_mixture's episodes under a fixed mixture."""

    returns: np.ndarray
    lengths: np.ndarray
    terminated: np.ndarray

    @property
    def mean_return(self) -> float:
        return float(np.mean(self.returns))


def learn_mixture(
    env: Any,
    policies: Sequence[Policy] | None,
    learner: Learner | LearnerSpec,
    steps: int | None = None,
    episodes: int | None = None,
    seed: int = 0,
    record_every: int = 100,
) -> MixtureResult:
    """Learn a mixture over `policies` on `env` for `steps` steps or `episodes` episodes (or both: the first
    reached). learner: a Learner, or anything make_learner takes. seed: the controller draws, the restarts'
    draws and the env's first reset; the run is a function of it."""
    if steps is None and episodes is None:
        raise ValueError("give steps, episodes or both")
    for name, value in (("steps", steps), ("episodes", episodes)):
        if value is not None and int(value) < 1:
            raise ValueError(f"{name} must be at least 1, got {value!r}")
    recorder = EpisodeRecorder(controlled_env(env, policies, seed))
    if not hasattr(learner, "observe"):
        count = len(policies) if policies is not None else _controller_count(env)
        learner = make_learner(learner, count, recorder.state_dim, seed=seed, task=recorder)
    elif policies is not None and len(learner.probabilities()) != len(policies):
        raise ValueError(f"the learner mixes {len(learner.probabilities())} controllers, but {len(policies)} "
                         "policies were given")
    learned_dim = getattr(learner, "state_dim", None)
    if learned_dim is not None and learned_dim != recorder.state_dim:
        raise ValueError(f"the learner was made for states of {learned_dim} values, but the env's observations "
                         f"flatten to {recorder.state_dim}: make_learner(..., state_dim={recorder.state_dim})")
    rollout = run_rollout(recorder, learner, UniformStream(seed), steps=steps, episodes=episodes,
                          restarts=np.random.default_rng(seed + 13), record_every=record_every)
    returns, lengths, terminated = _ended(recorder.log)
    return MixtureResult(
        final_probabilities=rollout.probabilities[-1], output_probabilities=np.asarray(learner.output_probabilities()),
        steps=np.asarray(rollout.steps), probabilities=rollout.probabilities, episode_returns=returns,
        episode_lengths=lengths, terminated=terminated, restarts=rollout.restarts, selected=rollout.selected,
        mixture=rollout.mixture, learner=learner,
    )


def evaluate_mixture(
    env: Any,
    policies: Sequence[Policy] | None,
    probabilities: Sequence[float],
    episodes: int,
    seed: int = 0,
) -> Evaluation:
    """`episodes` whole episodes of the fixed mixture `probabilities` over `policies` (no restarts)."""
    if int(episodes) < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes!r}")
    recorder = EpisodeRecorder(controlled_env(env, policies, seed))
    if not recorder.episodic:
        raise ValueError("a continuing environment has no episodes to evaluate")
    probs = np.asarray(probabilities, dtype=float)
    count = len(policies) if policies is not None else probs.size
    run_rollout(recorder, FixedMixture(check_probabilities(probs, count), count), UniformStream(seed),
                episodes=int(episodes))
    return Evaluation(*_ended(recorder.log))


def _ended(log: EpisodeLog) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ended = [i for i, ending in enumerate(log.endings) if ending != "restarted"]
    return (np.array([log.returns[i] for i in ended], dtype=float), np.array([log.lengths[i] for i in ended], int),
            np.array([log.endings[i] == "terminated" for i in ended], dtype=bool))


def _controller_count(env: Any) -> int:
    for name in ("policies", "gains"):
        if hasattr(env, name):
            return len(getattr(env, name))
    raise ValueError("cannot tell how many controllers env has: pass a Learner instead of a specification")
