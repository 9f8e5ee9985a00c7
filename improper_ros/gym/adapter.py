"""ImproperEnv: any gymnasium env seen through its base policies, so the action is the choice of one.

The action space is Discrete(M): action m applies policy m to the latest observation, and the
wrapped env's observation, reward, terminated and truncated come back unchanged. Any gymnasium
learner (PPO, DQN, ...) then learns over the same base controllers as ACIL does, which makes
the two comparable on the same footing.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, SupportsFloat

import gymnasium
from gymnasium import spaces


class ImproperEnv(gymnasium.Env):
    """Discrete(M) over base policies (callables observation -> action of `env`) on a gymnasium env."""

    def __init__(self, env: gymnasium.Env, policies: Sequence[Callable[[Any], Any]]) -> None:
        if len(policies) < 1 or not all(callable(policy) for policy in policies):
            raise ValueError("policies must be one or more callables from an observation to an action")
        self.env = env
        self.policies = list(policies)
        self.observation_space = env.observation_space
        self.action_space = spaces.Discrete(len(self.policies))
        self.metadata = getattr(env, "metadata", {})
        self.render_mode = getattr(env, "render_mode", None)
        self._observation: Any = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        self._observation, info = self.env.reset(seed=seed, options=options)
        return self._observation, info

    def step(self, action: int) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        if not self.action_space.contains(action):
            raise ValueError(f"action must be a controller index in 0..{self.action_space.n - 1}, got {action!r}")
        if self._observation is None:
            raise RuntimeError("call reset() before step()")
        base_action = self.policies[int(action)](self._observation)
        self._observation, reward, terminated, truncated, info = self.env.step(base_action)
        return self._observation, reward, terminated, truncated, {**info, "base_action": base_action}

    def render(self) -> Any:
        return self.env.render()

    def close(self) -> None:
        self.env.close()
