"""ControlledGymEnv: an environment with its base controllers inside (core.rollout.ControlledEnv) as a gymnasium env.

ImproperEnv turns base policies on a gymnasium env into a Discrete(M) action; some environments
have their controllers inside instead (the robot twin, whose followers run at their own rate, or
a queue network with its schedulers): step(m) already applies controller m. This is the same
Discrete(M) view of those, so a gymnasium learner (PPO, DQN, ...) chooses among the controllers a
mixture learner mixes. The observation is the environment's state as a float vector. reset()
takes no seed: the wrapped environment was seeded when it was built; a continuing one (episodic
False) goes on from where it is, so a time limit around it (gymnasium's TimeLimit) is a cut to
bootstrap through, not a restart.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from improper_ros.core.rollout import ControlledEnv


class ControlledGymEnv(gymnasium.Env):
    """Discrete(num_controllers) over the controllers inside `env`; observations Box(state_dim)."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, env: ControlledEnv, num_controllers: int) -> None:
        if num_controllers < 1:
            raise ValueError(f"need at least one controller, got {num_controllers}")
        self.env = env
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(env.state_dim,), dtype=np.float64)
        self.action_space = spaces.Discrete(num_controllers)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return np.asarray(self.env.reset(), dtype=np.float64).ravel(), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        if not self.action_space.contains(action):
            raise ValueError(f"action must be a controller index in 0..{self.action_space.n - 1}, got {action!r}")
        reward, state, terminated, truncated = self.env.step(int(action))
        return np.asarray(state, dtype=np.float64).ravel(), float(reward), bool(terminated), bool(truncated), {}
