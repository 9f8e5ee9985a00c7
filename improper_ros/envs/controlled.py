"""Environments with their base controllers inside (core.rollout.ControlledEnv): step(m) applies controller m.

The queue networks with their schedulers, the chain MDP with its two controllers and the pybullet
cartpole under linear gains. reset() returns s_0 ~ rho (empty queues, s_1 of the chain, a seeded
cartpole start). The paper's cases build theirs through experiments.paper.envs.make_env.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from improper_ros.envs import chain_mdp
from improper_ros.envs.queues import QueueNetwork, QueueNetworkConfig
from improper_ros.policies.queue_policies import make_queue_policy


class QueueEnv:
    """A queue network and its schedulers (policies.queue_policies specs such as serve:0, lqf, mer)."""

    episodic = False

    def __init__(self, network: QueueNetworkConfig, controllers: Sequence[str], seed: int,
                 tie_break: str = "random") -> None:
        self.net = QueueNetwork(network, seed=seed)
        self.policies = [
            make_queue_policy(spec, self.net.schedules, tie_break=tie_break, seed=seed + 1000 * (i + 1))
            for i, spec in enumerate(controllers)
        ]
        self.state_dim = self.net.num_queues
        self.tie_break = tie_break
        self._state: list[int] = []

    def reset(self) -> list[int]:
        self._state = self.net.reset()
        return self._state

    def step(self, controller: int) -> tuple[float, list[int], bool, bool]:
        reward, self._state = self.net.step(self.policies[controller](self._state))
        return reward, self._state, False, False

    def snapshot(self) -> tuple:
        """The arrival stream's position (generator, current block, cursor, slot, rate phase).

        Restoring it replays the same arrivals, so two rollouts from reset() see common random numbers.
        The schedulers must be deterministic (no random tie-breaks): their own draws are not rewound.
        """
        net = self.net
        if self.tie_break == "random":
            raise ValueError("common random numbers need deterministic schedulers (tie_break != random)")
        # _arrivals is replaced, never mutated, when a block is drawn, so keeping the reference is enough
        return (net._rng.bit_generator.state, net._arrivals, net._cursor, net.slot, net._rates.copy(),
                net._next_phase)

    def restore(self, snapshot: tuple) -> None:
        net = self.net
        rng_state, net._arrivals, net._cursor, net.slot, rates, net._next_phase = snapshot
        net._rng.bit_generator.state = rng_state
        net._rates = rates.copy()


class ChainEnv:
    episodic = True
    discount = chain_mdp.DISCOUNT  # the task's value is discounted (core.time_scale reads it)
    state_dim = chain_mdp.NUM_STATES

    def __init__(self, seed: int) -> None:
        self.mdp = chain_mdp.ChainMDP()
        self._uniforms = np.random.default_rng(seed + 31)

    def reset(self) -> np.ndarray:
        return self.mdp.reset()

    def step(self, controller: int) -> tuple[float, np.ndarray, bool, bool]:
        action = chain_mdp.controller_action(controller, self.mdp.position, self._uniforms.random())
        return (*self.mdp.step(action), False)


def episode_seed(seed: int, episode: int) -> int:
    """The seed of episode `episode`'s start in a run seeded `seed` (CartpoleEnv.reset(seed=...))."""
    return seed * 100_003 + episode


class CartpoleControlledEnv:
    """The cartpole under u = -K_m x; episode e starts from CartpoleEnv.reset(seed=start_seed(e)).

    start_seed defaults to episode_seed(seed, e); returning None draws the start from the env's own
    generator (as cartpole_sim does between episodes).
    """

    episodic = True
    state_dim = 4

    def __init__(self, gains: list[np.ndarray], env: Any, seed: int,
                 start_seed: Callable[[int], int | None] | None = None) -> None:
        self.gains = gains
        self.env = env
        self._start_seed = start_seed or (lambda episode: episode_seed(seed, episode))
        self.episode = 0
        self._state = np.zeros(4)

    def reset(self) -> np.ndarray:
        self._state = self.env.reset(seed=self._start_seed(self.episode))
        self.episode += 1
        return self._state

    def step(self, controller: int) -> tuple[float, np.ndarray, bool, bool]:
        self._state, reward, fell, truncated = self.env.step(-float(self.gains[controller] @ self._state))
        return reward, self._state, fell, truncated
