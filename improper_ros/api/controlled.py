"""Any environment with base policies as the rollout's ControlledEnv, recording every episode.

A gymnasium-style environment (reset(seed=...) -> (obs, info), step(action) -> (obs, reward,
terminated, truncated, info)) is duck-typed: gymnasium itself is not needed here. Policies are
callables from an observation to an action of that environment.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

Policy = Callable[[Any], Any]


def flat(observation: Any) -> np.ndarray:
    """An observation as the learner's state: a flat float vector."""
    return np.asarray(observation, dtype=float).ravel()


def flattener(space: Any) -> Callable[[Any], np.ndarray]:
    """flat, or for a gymnasium space other than a Box (Discrete, Tuple, Dict, ...) gymnasium's own
    flattening (one-hot for Discrete): a linear critic on a raw cell index would order cells by number."""
    if space is None:
        return flat
    try:
        from gymnasium import spaces
    except ImportError:  # a duck-typed env without gymnasium: its observations are arrays
        return flat
    if not isinstance(space, spaces.Space) or isinstance(space, spaces.Box):
        return flat
    return lambda observation: np.asarray(spaces.flatten(space, observation), dtype=float).ravel()


class PoliciesOnEnv:
    """A gymnasium-style env driven by base policy m at each step: step(m) -> (r, s', terminated, truncated)."""

    episodic = True

    def __init__(self, env: Any, policies: Sequence[Policy], seed: int | None = None) -> None:
        if len(policies) < 1 or not all(callable(policy) for policy in policies):
            raise ValueError("policies must be one or more callables from an observation to an action")
        self.env = env
        self.policies = list(policies)
        self._seed = seed  # the first reset's; later resets continue the env's own generator
        self._observation: Any = None
        self._flat = flattener(getattr(env, "observation_space", None))
        self.state_dim = self._flat(self._reset()[0]).size
        self._fresh = True  # that first reset's start is the first episode's

    def _reset(self) -> tuple[Any, dict]:
        result = self.env.reset(seed=self._seed)
        self._seed = None
        if not (isinstance(result, tuple) and len(result) == 2):
            raise ValueError("env.reset(seed=...) must return (observation, info), as gymnasium's does")
        self._observation = result[0]
        return result

    def reset(self) -> np.ndarray:
        if self._fresh:
            self._fresh = False
            return self._flat(self._observation)
        return self._flat(self._reset()[0])

    def step(self, controller: int) -> tuple[float, np.ndarray, bool, bool]:
        result = self.env.step(self.policies[controller](self._observation))
        if len(result) != 5:
            raise ValueError("env.step must return (observation, reward, terminated, truncated, info)")
        self._observation, reward, terminated, truncated, _ = result
        return float(reward), self._flat(self._observation), bool(terminated), bool(truncated)


@dataclass
class EpisodeLog:
    """Per episode: its return (sum of rewards), length and how it ended."""

    returns: list[float] = field(default_factory=list)
    lengths: list[int] = field(default_factory=list)
    endings: list[str] = field(default_factory=list)  # "terminated", "truncated" or "restarted" (a reset to rho)


class EpisodeRecorder:
    """A ControlledEnv that logs each episode of the env it wraps (a reset mid-episode closes one as restarted)."""

    def __init__(self, env: Any) -> None:
        self.env = env
        self.episodic = env.episodic
        self.state_dim = env.state_dim
        self.tick_seconds = getattr(env, "tick_seconds", None)  # a sampled-time task's (core.time_scale)
        self.discount = getattr(env, "discount", 1.0)  # of an episodic task's value (core.time_scale)
        self.log = EpisodeLog()
        self._return, self._length = 0.0, 0

    def reset(self) -> Any:
        if self._length:
            self._close("restarted")
        return self.env.reset()

    def step(self, controller: int) -> tuple[float, Any, bool, bool]:
        reward, state, terminated, truncated = self.env.step(controller)
        self._return += reward
        self._length += 1
        if terminated or truncated:
            self._close("terminated" if terminated else "truncated")
        return reward, state, terminated, truncated

    def _close(self, ending: str) -> None:
        self.log.returns.append(self._return)
        self.log.lengths.append(self._length)
        self.log.endings.append(ending)
        self._return, self._length = 0.0, 0


def controlled_env(env: Any, policies: Sequence[Policy] | None, seed: int) -> Any:
    """env itself when it has its controllers inside (step(m), state_dim, episodic), else PoliciesOnEnv."""
    if policies is None:
        missing = [name for name in ("reset", "step", "state_dim", "episodic") if not hasattr(env, name)]
        if missing:
            raise ValueError(f"without policies, env must be a ControlledEnv (it lacks {', '.join(missing)}); "
                             "pass the base policies for a gymnasium env")
        return env
    return PoliciesOnEnv(env, policies, seed)
