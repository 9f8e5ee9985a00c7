"""A learning transition pairs s_t, m_t, r_t, s_{t+1} of the same step, and the
forwarded command is controller m_t's answer to s_t, whatever order the
messages of different topics arrive in.

The lock-step loop (sim -> controllers -> mixer -> sim) is simulated message
by message: every topic is a FIFO channel (DDS keeps order within a topic),
and a seeded scheduler picks which channel delivers next, so states, rewards
and commands interleave in every possible way, including commands arriving
before the state they answer, answers lagging several states behind, and
rewards after the next state.

One start-up assumption (pairing.py): every controller's first answer
reaches the mixer before the second state does; the sim only steps after
each controller has spoken once, as queue_sim waits for its subscribers.
"""

from __future__ import annotations

import random
from collections import deque

import numpy as np
import pytest

from improper_ros.core.baselines import FixedMixture
from improper_ros.core.mixer_core import MixerCore
from improper_ros.envs.queues import QueueNetwork, QueueNetworkConfig
from improper_ros.policies.queue_policies import make_queue_policy


class RecordingLearner(FixedMixture):
    def __init__(self, probabilities, num_controllers):
        super().__init__(probabilities, num_controllers)
        self.seen: list[tuple] = []

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False):
        self.seen.append((tuple(state), controller, reward, tuple(next_state)))


def run_lockstep(seed: int, steps: int = 300) -> tuple[RecordingLearner, list[tuple], MixerCore]:
    rng = random.Random(seed)
    env = QueueNetwork(QueueNetworkConfig(rates=(0.4, 0.4)), seed=seed)
    names = ["serve0", "lqf"]
    policies = [make_queue_policy(s, env.schedules, tie_break="first") for s in ("serve:0", "lqf")]
    learner = RecordingLearner([0.5, 0.5], 2)
    core = MixerCore(names, learner, seed=seed, command_timeout=1e9, lockstep=True)

    to_mixer = {"state": deque(), "reward": deque(), "serve0": deque(), "lqf": deque()}
    to_controllers = [deque(), deque()]
    to_sim: deque = deque()
    truth: list[tuple] = []  # (s_t, action_t, r_t, s_{t+1})
    state = env.reset()
    stamp = 1

    def publish_state(s, stamp):
        to_mixer["state"].append((s, stamp))
        for channel in to_controllers:
            channel.append(s)

    publish_state(state, stamp)
    executed = 0
    clock = 0.0
    while executed < steps:
        channels = [("mixer", k) for k, q in to_mixer.items() if q]
        channels += [("controller", i) for i, q in enumerate(to_controllers) if q]
        warmed_up = executed > 0 or all(core.buffers[i].last_tick is not None for i in range(2))
        channels += [("sim", 0)] if to_sim and warmed_up else []
        assert channels, "the loop deadlocked"
        kind, key = rng.choice(channels)
        clock += 1e-3
        if kind == "controller":
            s = to_controllers[key].popleft()
            to_mixer[names[key]].append(policies[key](s))
            continue
        if kind == "sim":
            action = to_sim.popleft()
            reward, next_state = env.step(action)
            truth.append((tuple(state), action, reward, tuple(next_state)))
            to_mixer["reward"].append(reward)
            state = next_state
            stamp += 1
            executed += 1
            publish_state(state, stamp)
            continue
        message = to_mixer[key].popleft()
        if key == "state":
            decision = core.on_state(np.asarray(message[0], float), clock, stamp=message[1])
        elif key == "reward":
            core.on_reward(message)
            decision = None
        else:
            decision = core.on_command(key, message, clock)
        if decision is not None:
            to_sim.append(decision.command)
    # drain what is still in flight to the mixer, still in per-topic order
    for key in ("serve0", "lqf", "state", "reward"):
        while to_mixer[key]:
            message = to_mixer[key].popleft()
            if key == "state":
                core.on_state(np.asarray(message[0], float), clock, stamp=message[1])
            elif key == "reward":
                core.on_reward(message)
            else:
                core.on_command(key, message, clock)
    return learner, truth, core


@pytest.mark.parametrize("seed", range(40))
def test_every_learned_transition_is_one_true_step(seed: int) -> None:
    learner, truth, core = run_lockstep(seed)
    assert len(learner.seen) == len(truth)
    policies = [make_queue_policy(s, QueueNetwork(QueueNetworkConfig(rates=(0.4, 0.4))).schedules, tie_break="first")
                for s in ("serve:0", "lqf")]
    for k, (state, controller, reward, next_state) in enumerate(learner.seen):
        true_state, action, true_reward, true_next = truth[k]
        assert state == true_state, f"step {k}: state off by one"
        assert next_state == true_next, f"step {k}: next state off by one"
        assert reward == true_reward, f"step {k}: reward of another step"
        # the command the sim executed is the chosen controller's answer to s_t
        assert action == policies[controller](list(map(int, state))), f"step {k}: forwarded another state's answer"
    assert core.assembler.dropped == 0


def test_rewards_before_any_selection_are_dropped_not_paired() -> None:
    """After a restart, a reward of the old mixer's last command must not shift the pairing."""
    learner = RecordingLearner([0.5, 0.5], 2)
    core = MixerCore(["a", "b"], learner, seed=0, command_timeout=1e9)
    core.on_reward(-99.0)  # belongs to a command this mixer never forwarded
    core.on_command("a", 0, 0.0)
    core.on_command("b", 1, 0.0)
    decision = core.on_state(np.array([1.0, 2.0]), 0.0, stamp=1)
    assert decision is not None
    core.on_reward(-3.0)
    core.on_state(np.array([2.0, 1.0]), 0.1, stamp=2)
    assert learner.seen == [((1.0, 2.0), decision.controller, -3.0, (2.0, 1.0))]
    assert core.assembler.dropped == 1


def test_resent_state_opens_no_new_tick_and_repeats_the_decision() -> None:
    learner = RecordingLearner([0.5, 0.5], 2)
    core = MixerCore(["a", "b"], learner, seed=0, command_timeout=1e9)
    core.on_command("a", 0, 0.0)
    core.on_command("b", 1, 0.0)
    first = core.on_state(np.array([1.0, 1.0]), 0.0, stamp=7)
    again = core.on_state(np.array([1.0, 1.0]), 1.0, stamp=7)
    assert again is first
    assert core.tick == 0


@pytest.mark.parametrize("done_first", [False, True])
def test_episode_end_flag_pairs_with_its_step_in_either_order(done_first: bool) -> None:
    learner = RecordingLearner([0.5, 0.5], 2)
    learner.dones = []
    learner.observe = lambda s, m, r, s2, p=None, done=False: learner.dones.append((tuple(s), r, tuple(s2), done))
    core = MixerCore(["a", "b"], learner, seed=0, command_timeout=1e9, episodic=True)
    core.on_command("a", 0, 0.0)
    core.on_command("b", 1, 0.0)
    for tick, (reward, done) in enumerate([(-1.0, False), (-2.0, True), (-3.0, False)]):
        core.on_state(np.array([float(tick)]), 0.0, stamp=tick + 1)
        core.on_command("a", 0, 0.0)
        core.on_command("b", 1, 0.0)
        if done_first:
            core.on_done(done)
            core.on_reward(reward)
        else:
            core.on_reward(reward)
            core.on_done(done)
    core.on_state(np.array([9.0]), 0.0, stamp=99)
    assert learner.dones == [((0.0,), -1.0, (1.0,), False), ((1.0,), -2.0, (2.0,), True), ((2.0,), -3.0, (9.0,), False)]
