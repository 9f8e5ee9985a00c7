"""The paper's cases as environments (envs.controlled): queue networks with their rate schedules,
the chain, the cartpole with the case's gains."""

from __future__ import annotations

from typing import Any

from improper_ros.core.rollout import ControlledEnv
from improper_ros.envs.controlled import CartpoleControlledEnv, ChainEnv, QueueEnv
from improper_ros.envs.queues import NETWORKS, QueueNetworkConfig, RatePhase
from improper_ros.experiments.paper.cases import PaperCase


def queue_network(case: PaperCase, steps: int) -> QueueNetworkConfig:
    return QueueNetworkConfig(
        rates=case.rates, schedules=NETWORKS[case.network], buffer=case.buffer,
        rate_changes=tuple(RatePhase(start, rates) for start, rates in case.switch_steps(steps)),
    )


def case_queue_env(case: PaperCase, steps: int, seed: int) -> QueueEnv:
    """The queue network of a case with its schedulers, its rates switching as the case says over `steps`."""
    return QueueEnv(queue_network(case, steps), case.controllers, seed, case.tie_break)


def make_env(case: PaperCase, steps: int, seed: int, cartpole: Any | None = None) -> ControlledEnv:
    """The environment of a case; cartpole needs (gains by name, CartpoleEnv) from the caller."""
    if case.env == "queue":
        return case_queue_env(case, steps, seed)
    if case.env == "chain":
        return ChainEnv(seed)
    if case.env == "cartpole":
        if cartpole is None:
            raise ValueError("the cartpole case needs its gains and simulator")
        gains, env = cartpole
        return CartpoleControlledEnv([gains[name] for name in case.controllers], env, seed)
    raise ValueError(f"unknown environment {case.env!r}")
