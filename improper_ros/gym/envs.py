"""The package's environments as gymnasium envs: spaces, reset(seed=...) -> (obs, info), five-tuple step.

Each wraps the simulator the paper's experiments use (envs.queues, envs.chain_mdp, envs.cartpole),
so on the same seed and the same base actions it yields the same trajectory as
envs.controlled (test/test_gym_envs.py checks it). The actions are the base ones (a
schedule, a chain move, a force); improper_ros.gym.ImproperEnv turns base policies into actions.

- TwoQueue / Path4: a schedule index per slot; reward -sum of the queues; continuing (never
  terminated; the registration's time limit truncates). reset(seed=s) restarts the arrival stream
  from s; reset() empties the queues and continues it.
- ChainMDP: back / forward; terminated on reaching s_10 (reward 1 for that step).
- Cartpole: a continuous force (N) in [-max_force, max_force]; terminated on a fall, truncated at
  the simulator's step limit (CartpoleConfig.max_steps).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from improper_ros.envs import chain_mdp
from improper_ros.envs.queues import PATH4_SCHEDULES, TWO_QUEUE_SCHEDULES, QueueNetwork, QueueNetworkConfig


class QueueNetworkEnv(gymnasium.Env):
    """A constrained queueing network; the action is the schedule (independent set) served this slot."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, rates: Sequence[float], schedules: Sequence[tuple[int, ...]], buffer: int = 1000) -> None:
        self.config = QueueNetworkConfig(rates=tuple(rates), schedules=tuple(schedules), buffer=buffer)
        self.net = QueueNetwork(self.config, seed=0)
        self.observation_space = spaces.Box(0, buffer, shape=(self.net.num_queues,), dtype=np.int64)
        self.action_space = spaces.Discrete(len(self.net.schedules))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if seed is not None:
            self.net = QueueNetwork(self.config, seed=seed)
        return np.array(self.net.reset(), dtype=np.int64), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        reward, queues = self.net.step(int(action))
        return np.array(queues, dtype=np.int64), reward, False, False, {}


class TwoQueueEnv(QueueNetworkEnv):
    """Two queues, one server (Sec. 2.2): serve queue 0, queue 1, or idle."""

    def __init__(self, rates: Sequence[float] = (0.4, 0.4), buffer: int = 1000) -> None:
        super().__init__(rates, TWO_QUEUE_SCHEDULES, buffer)


class Path4Env(QueueNetworkEnv):
    """The paper's 4-queue path graph: 8 independent sets."""

    def __init__(self, rates: Sequence[float] = (0.495,) * 4, buffer: int = 1000) -> None:
        super().__init__(rates, PATH4_SCHEDULES, buffer)


class ChainMDPEnv(gymnasium.Env):
    """The appendix's 10-state chain; one-hot observations, actions back (0) and forward (1)."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self) -> None:
        self.mdp = chain_mdp.ChainMDP()
        self.observation_space = spaces.Box(0.0, 1.0, shape=(chain_mdp.NUM_STATES,), dtype=np.float64)
        self.action_space = spaces.Discrete(2)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return self.mdp.reset(), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        reward, state, reached = self.mdp.step(int(action))
        return state, reward, reached, False, {}


class CartpoleGymEnv(gymnasium.Env):
    """The pybullet cartpole under a continuous force; reward -(x^T Q x + R u^2), minus the fall penalty."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, config: Any = None, max_force: float = 100.0) -> None:
        from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv  # pybullet: only for this env

        if not max_force > 0.0:
            raise ValueError(f"max_force must be positive, got {max_force!r}")
        self.sim = CartpoleEnv(config or CartpoleConfig())
        self.max_force = float(max_force)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
        self.action_space = spaces.Box(-self.max_force, self.max_force, shape=(1,), dtype=np.float64)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return self.sim.reset(seed=seed), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        force = float(np.clip(np.asarray(action, dtype=float).reshape(-1)[0], -self.max_force, self.max_force))
        state, reward, fell, truncated = self.sim.step(force)
        return state, reward, fell, truncated, {}

    def close(self) -> None:
        self.sim.close()


def chain_policy(controller: int, rng: np.random.Generator) -> Any:
    """Base controller K_{controller+1} of the chain as a policy: forward with its P(forward | s)."""
    def policy(observation: np.ndarray) -> int:
        return chain_mdp.controller_action(controller, int(np.argmax(observation)), rng.random())
    return policy


def linear_force_policy(gain: Sequence[float]) -> Any:
    """u = -K x as a cartpole policy (the force as a one-element action)."""
    k = np.asarray(gain, dtype=float).reshape(-1)

    def policy(observation: np.ndarray) -> np.ndarray:
        return np.array([-float(k @ observation)])
    return policy
