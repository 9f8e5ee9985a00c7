"""With override inputs pre-empting the mixture and a dwell of hold_ticks, every transition the learner
gets is still true: made of steps the mixture commanded, in order, with their own rewards.

The lock-step loop of test_transitions_pair_same_step_under_reordering.py, plus a
teleop input. While teleop holds the mixture off (the gate says so), its messages
are forwarded to the simulator between states, as the node forwards an override
(event-driven), and the core hears `on_override_forward`; each is one more
simulator step, with a reward the learner must never see. When teleop lets go,
`poll` decides the state left unanswered. Every topic is a FIFO channel and a
seeded scheduler picks which one delivers next.

With hold_ticks k the learner must receive decisions of exactly k consecutive
mixture steps of one controller: reward sum_j gamma^j r_j, the first state and
the state after the k-th step.
"""

from __future__ import annotations

import random
from collections import deque

import numpy as np
import pytest

from improper_ros.core.arbitration import Hold
from improper_ros.core.baselines import FixedMixture
from improper_ros.core.mixer_core import MixerCore
from improper_ros.envs.queues import QueueNetwork, QueueNetworkConfig
from improper_ros.policies.queue_policies import make_queue_policy

GAMMA = 0.9
TELEOP_COMMAND = 2  # "serve nothing": no controller answers with it


class RecordingLearner(FixedMixture):
    def __init__(self) -> None:
        super().__init__([0.5, 0.5], 2)
        self.seen: list[tuple] = []

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False):
        self.seen.append((tuple(state), controller, reward, tuple(next_state)))


def run(seed: int, hold_ticks: int, steps: int = 400) -> tuple[RecordingLearner, list[tuple], MixerCore]:
    rng = random.Random(seed)
    env = QueueNetwork(QueueNetworkConfig(rates=(0.4, 0.4)), seed=seed)
    names = ["serve0", "lqf"]
    policies = [make_queue_policy(s, env.schedules, tie_break="first") for s in ("serve:0", "lqf")]
    teleop: dict[str, Hold | None] = {"hold": None}
    learner = RecordingLearner()
    core = MixerCore(names, learner, seed=seed, command_timeout=1e9, lockstep=True,
                     gate=lambda now: teleop["hold"], hold_ticks=hold_ticks, discount=GAMMA)

    to_mixer = {"state": deque(), "reward": deque(), "serve0": deque(), "lqf": deque()}
    to_controllers = [deque(), deque()]
    to_sim: deque = deque()  # (source, command): source is the controller index, or "teleop"
    truth: list[tuple] = []  # (s_t, source, r_t, s_{t+1})
    state = env.reset()
    stamp = 1

    def publish_state(s, stamp):
        to_mixer["state"].append((s, stamp))
        for channel in to_controllers:
            channel.append(s)

    def forward(decision):
        if decision is not None:
            to_sim.append((decision.controller, decision.command))

    publish_state(state, stamp)
    switch_at = rng.randint(10, 40)
    clock = 0.0
    while len(truth) < steps:
        channels = [("mixer", k) for k, q in to_mixer.items() if q]
        channels += [("controller", i) for i, q in enumerate(to_controllers) if q]
        warmed_up = truth or all(core.buffers[i].last_tick is not None for i in range(2))
        channels += [("sim", 0)] if to_sim and warmed_up else []
        channels += [("poll", 0)]
        if teleop["hold"] is not None and len(to_sim) <= 1:
            channels += [("teleop", 0)]  # a joystick is slow next to the loop: rarely two commands queued
        kind, key = rng.choice(channels)
        clock += 1e-3
        if kind == "teleop":
            to_sim.append(("teleop", TELEOP_COMMAND))  # the node forwards it at once ...
            core.on_override_forward(clock)  # ... and tells the core
        elif kind == "poll":
            forward(core.poll(clock))
        elif kind == "controller":
            s = to_controllers[key].popleft()
            to_mixer[names[key]].append(policies[key](s))
        elif kind == "sim":
            source, action = to_sim.popleft()
            reward, next_state = env.step(action)
            truth.append((tuple(state), source, reward, tuple(next_state)))
            if len(truth) == switch_at:  # teleop takes over for 3-15 steps, then lets go for 10-40
                teleop["hold"] = None if teleop["hold"] else Hold("overridden", "teleop")
                switch_at += rng.randint(3, 15) if teleop["hold"] else rng.randint(10, 40)
            to_mixer["reward"].append(reward)
            state = next_state
            stamp += 1
            publish_state(state, stamp)
        else:
            message = to_mixer[key].popleft()
            if key == "state":
                forward(core.on_state(np.asarray(message[0], float), clock, stamp=message[1]))
            elif key == "reward":
                core.on_reward(message)
            else:
                forward(core.on_command(key, message, clock))
    return learner, truth, core


def expected_decisions(truth: list[tuple], hold_ticks: int) -> list[tuple]:
    """Every run of hold_ticks consecutive mixture steps of one controller, as (s, m, R, s')."""
    out = []
    for start in range(len(truth) - hold_ticks + 1):
        window = truth[start:start + hold_ticks]
        sources = {step[1] for step in window}
        if len(sources) == 1 and "teleop" not in sources:
            reward = sum(GAMMA**j * step[2] for j, step in enumerate(window))
            out.append((window[0][0], window[0][1], reward, window[-1][3], start))
    return out


@pytest.mark.parametrize("hold_ticks", [1, 3])
@pytest.mark.parametrize("seed", range(25))
def test_learned_transitions_are_true_mixture_steps(seed: int, hold_ticks: int) -> None:
    learner, truth, core = run(seed, hold_ticks)
    assert any(step[1] == "teleop" for step in truth), "the schedule must contain override periods"
    assert core.counters.override_steps > 0 and core.assembler.discarded > 0
    candidates = expected_decisions(truth, hold_ticks)
    position = 0
    for k, (state, controller, reward, next_state) in enumerate(learner.seen):
        # the learned ones appear in the order they happened, each matching one true decision
        while position < len(candidates) and not (
            candidates[position][0] == state
            and candidates[position][1] == controller
            and candidates[position][2] == pytest.approx(reward, abs=1e-9)
            and candidates[position][3] == next_state
        ):
            position += 1
        assert position < len(candidates), f"learned transition {k} is no true {hold_ticks}-step mixture decision"
        next_start = candidates[position][4] + hold_ticks  # decisions do not overlap
        while position < len(candidates) and candidates[position][4] < next_start:
            position += 1
    mixture_steps = sum(step[1] != "teleop" for step in truth)
    # nearly every mixture step is learned from, lost only around the switches to and from teleop
    # (measured over seeds 0-24: at least 95% with hold_ticks 1, 89% with 3)
    assert len(learner.seen) * hold_ticks >= 0.8 * mixture_steps, (len(learner.seen), mixture_steps)
    assert core.assembler.dropped == 0
