"""The queue demo's lock-step loop in-process, through MixerCore, with a dwell of hold_ticks.

queue_run.run_queue samples a controller per tick straight from the learner;
this one goes through MixerCore as the mixer node does (dwell, the k-step
decision chain, the learner's discount gamma^k as MixerNode._settings gives
it), so a ROS run of the queue demo with the same seed and parameters replays
it tick for tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from improper_ros.core.decision_chain import decision_discount
from improper_ros.core.learners import make_learner
from improper_ros.core.mixer_core import MixerCore
from improper_ros.envs.queues import QueueNetwork, QueueNetworkConfig
from improper_ros.evaluate.convergence import enter_and_hold
from improper_ros.policies.queue_policies import make_queue_policy

# p*(serve0) at rates (0.4, 0.4), and the convergence band around it
TARGET, BAND = 0.5, 0.05

DEMO_START = [math.log(4.0), 0.0]  # config/queue_demo.yaml's theta_init: pi(serve0) = 0.8


@dataclass
class DwellRun:
    selected: np.ndarray  # controller forwarded per tick
    pi: np.ndarray  # pi(serve0) after each tick
    drawn_from: np.ndarray  # pi(serve0) the tick's controller was drawn from (mixer/probabilities)
    switches: int
    decisions_cut: int


def run_queue_with_dwell(seed: int, hold_ticks: int, ticks: int, rates: tuple[float, float] = (0.4, 0.4),
                         discount: float = 0.9, settings: dict[str, Any] | None = None) -> DwellRun:
    """{serve:0, serve:1} mixed by NAC (package defaults) from pi(serve0) = 0.8, seed as the demo's;
    `settings`: learner settings on top (the mixer parameters of the ROS run it twins)."""
    env = QueueNetwork(QueueNetworkConfig(rates=rates), seed=seed)
    policies = [make_queue_policy(spec, env.schedules) for spec in ("serve:0", "serve:1")]
    settings = {"discount": decision_discount(discount, hold_ticks), "theta_init": DEMO_START, **(settings or {})}
    learner = make_learner("nac", 2, env.num_queues, settings)
    core = MixerCore(["serve0", "serve1"], learner, seed=seed, command_timeout=1e9, hold_ticks=hold_ticks,
                     discount=discount)
    selected, pi, drawn_from = np.empty(ticks, dtype=int), np.empty(ticks), np.empty(ticks)
    state = env.reset()
    for t in range(ticks):
        for name, policy in zip(core.controllers, policies, strict=True):
            core.on_command(name, policy(state), t * 1e-3)
        decision = core.on_state(np.asarray(state, dtype=float), t * 1e-3, stamp=t + 1)
        selected[t], drawn_from[t] = decision.controller, decision.probs_used[0]
        reward, state = env.step(decision.command)
        core.on_reward(reward)
        pi[t] = learner.probabilities()[0]
    return DwellRun(selected, pi, drawn_from, core.counters.switches, core.chain.cut)


def in_band(pi: np.ndarray, target: float = TARGET, band: float = BAND) -> np.ndarray:
    """Per tick: pi(serve0) within band of target."""
    return np.abs(pi - target) < band


def settled_at(pi: np.ndarray, target: float = TARGET, band: float = BAND) -> int | None:
    """The tick from which pi(serve0) stays within band of target to the end (evaluate.convergence)."""
    mixtures = np.stack([pi, 1.0 - pi], axis=1)
    return enter_and_hold(np.arange(pi.size), mixtures, [target, 1.0 - target], tolerance=band).hit


def first_entry(pi: np.ndarray, target: float = TARGET, band: float = BAND) -> int | None:
    inside = np.flatnonzero(in_band(pi, target, band))
    return int(inside[0]) if inside.size else None
