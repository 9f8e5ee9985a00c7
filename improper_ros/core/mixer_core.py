"""The mixer's decision logic, free of ROS: what to forward, and what to learn.

The node feeds it states, controller commands and rewards with a clock
reading (seconds); it answers with Decisions (forward this controller's
command) and feeds complete transitions to the learner.

Safety rules, per DESIGN.md: a controller whose newest command is older than
command_timeout is stale (in lock-step, older than command_timeout before the
previous state arrived: controllers only speak after a state, so a pause of
the whole loop must not make every one of them stale; and one that missed
its deadline while chosen is stale until it speaks again); only fresh controllers are sampled, from pi
renormalised over them, and the learner is told those probabilities; with
none fresh the fallback controller's command is used if it is fresh, else
nothing is published. A stale command is never forwarded.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from improper_ros.core.learner import Learner
from improper_ros.core.mixture import restricted_probabilities, sample
from improper_ros.core.pairing import CommandBuffer, TransitionAssembler


@dataclass
class Decision:
    tick: int
    controller: int  # index into controllers
    probs_used: np.ndarray
    command: Any
    fallback: bool = False


@dataclass
class MixerCounters:
    ticks: int = 0
    forwarded: int = 0
    fallbacks: int = 0
    silent_ticks: int = 0  # nothing fresh to forward
    transitions: int = 0


class MixerCore:
    """Lock-step (`on_state` opens a tick) or timer (`on_timer` opens a tick) mixing."""

    def __init__(
        self,
        controllers: list[str],
        learner: Learner | None,
        seed: int = 0,
        command_timeout: float = 0.5,
        fallback_controller: str = "",
        learning_enabled: bool = True,
        now: float = 0.0,
        state_dim: int = 0,
        lockstep: bool = True,
        episodic: bool = False,
    ) -> None:
        if not controllers:
            raise ValueError("at least one controller is needed")
        if len(set(controllers)) != len(controllers):
            raise ValueError(f"controller names must be unique: {controllers}")
        if fallback_controller and fallback_controller not in controllers:
            raise ValueError(f"fallback_controller {fallback_controller!r} is not one of {controllers}")
        self.controllers = list(controllers)
        self.state_dim = state_dim
        self.learner = learner
        self.rng = np.random.default_rng(seed)
        self.command_timeout = command_timeout
        self.fallback_controller = fallback_controller
        self.learning_enabled = learning_enabled
        self.buffers = [CommandBuffer() for _ in controllers]
        self.assembler = TransitionAssembler(uses_done=episodic)
        self.counters = MixerCounters()
        self.started = now
        self.lockstep = lockstep
        self._last_arrival: float | None = None
        self._previous_arrival: float | None = None
        self.tick = -1
        self._state: np.ndarray | None = None
        self._stamp: object = None
        self._waiting: tuple[int, int, np.ndarray, float] | None = None  # tick, controller, probs, deadline
        self.last_decision: Decision | None = None

    # --- freshness ----------------------------------------------------------
    def is_fresh(self, index: int, now: float) -> bool:
        received = self.buffers[index].last_received
        if self.lockstep:
            if received is None:
                return True  # never heard: a candidate until it misses a deadline
            reference = self._previous_arrival if self._previous_arrival is not None else now
            return received >= min(reference, now) - self.command_timeout
        if received is None:
            # never heard yet: give it command_timeout after start to speak up
            return now - self.started <= self.command_timeout
        return now - received <= self.command_timeout

    def fresh_mask(self, now: float) -> np.ndarray:
        mask = np.array([self.is_fresh(i, now) for i in range(len(self.controllers))])
        for i, fresh in enumerate(mask):
            if not fresh and self.buffers[i].last_tick is not None:
                self.buffers[i].forget()
        return mask

    # --- inputs -------------------------------------------------------------
    def on_command(self, name: str, command: Any, now: float) -> Decision | None:
        """A command from controller `name`; may complete a tick waiting for it."""
        index = self.controllers.index(name)  # ValueError for unknown names: caller reports
        self.buffers[index].add(command, max(self.tick, 0), now)
        if self._waiting is not None and self._waiting[1] == index:
            tick, _, probs, _ = self._waiting
            answer = self.buffers[index].answer_for(tick)
            if answer is not None:
                return self._forward(tick, index, probs, answer)
        return None

    def on_reward(self, reward: float) -> int:
        """A reward; returns how many transitions it completed (and taught)."""
        return self._learn(self.assembler.on_reward(reward))

    def on_done(self, done: bool) -> int:
        """An episode-end flag (episodic simulators); returns how many transitions it completed."""
        return self._learn(self.assembler.on_done(done))

    def on_state(self, state: np.ndarray, now: float, stamp: object = None) -> Decision | None:
        """Lock-step tick: a new state arrived; sample a controller for it.

        A state with the same stamp as the previous one is a re-send (the
        simulator heard no command): it opens no tick; the decision already
        made for it is forwarded again, or, if none could be made, made now.
        """
        if stamp is not None and stamp == self._stamp:
            if self.last_decision is not None and self.last_decision.tick == self.tick:
                return self.last_decision
            if self._waiting is not None:
                return None
        else:
            self._stamp = stamp
            self._open_tick(state)
            self._previous_arrival, self._last_arrival = self._last_arrival, now
        mask = self.fresh_mask(now)
        if not mask.any():
            return self._fall_back(now)
        probs = restricted_probabilities(self.learner.probabilities(), mask)
        index = sample(probs, self.rng.random())
        answer = self.buffers[index].answer_for(self.tick)
        if answer is not None:
            return self._forward(self.tick, index, probs, answer)
        self._waiting = (self.tick, index, probs, now + self.command_timeout)
        return None

    def on_timer(self, state: np.ndarray, now: float) -> Decision | None:
        """Timer tick: zero-order hold of the latest state; forward the latest fresh command."""
        self._open_tick(state)
        mask = self.fresh_mask(now)
        mask &= np.array([b.latest() is not None for b in self.buffers])
        if not mask.any():
            return self._fall_back(now)
        probs = restricted_probabilities(self.learner.probabilities(), mask)
        index = sample(probs, self.rng.random())
        return self._forward(self.tick, index, probs, self.buffers[index].latest()[0])

    def poll(self, now: float) -> Decision | None:
        """Lock-step: if the chosen controller missed its deadline, choose among those that answered."""
        if self._waiting is None:
            return None
        tick, index, _, deadline = self._waiting
        if now < deadline:
            return None
        # it missed its deadline: stale until it speaks again
        self.buffers[index].forget()
        self.buffers[index].last_received = -np.inf
        answered = np.array(
            [
                self.is_fresh(i, now) and self.buffers[i].answer_for(tick) is not None
                for i in range(len(self.controllers))
            ]
        )
        self._waiting = None
        if not answered.any():
            return self._fall_back(now)
        probs = restricted_probabilities(self.learner.probabilities(), answered)
        chosen = sample(probs, self.rng.random())
        return self._forward(tick, chosen, probs, self.buffers[chosen].answer_for(tick))

    # --- internals ----------------------------------------------------------
    def _open_tick(self, state: np.ndarray) -> None:
        if self.learner is None:
            raise RuntimeError("set_learner() before the first tick")
        self.tick += 1
        self.counters.ticks += 1
        self._waiting = None
        self._state = state
        self._learn(self.assembler.on_state(state, self.tick))

    def _fall_back(self, now: float) -> Decision | None:
        if self.fallback_controller:
            index = self.controllers.index(self.fallback_controller)
            latest = self.buffers[index].latest()
            if latest is not None and self.is_fresh(index, now):
                self.counters.fallbacks += 1
                # not a sample of pi: nothing to learn from this tick
                return Decision(self.tick, index, np.eye(len(self.controllers))[index], latest[0], fallback=True)
        self.counters.silent_ticks += 1
        return None

    def _forward(self, tick: int, index: int, probs: np.ndarray, command: Any) -> Decision:
        self._waiting = None
        self.counters.forwarded += 1
        if tick == self.tick:
            self.assembler.on_selection(index, probs)
        decision = Decision(tick, index, probs, command)
        self.last_decision = decision
        return decision

    def _learn(self, transitions: list) -> int:
        if not self.learning_enabled:
            return 0
        for t in transitions:
            self.learner.observe(t.state, t.controller, t.reward, t.next_state, t.probs_used, done=t.done)
        self.counters.transitions += len(transitions)
        return len(transitions)

    def set_learner(self, learner: Learner) -> None:
        self.learner = learner

    def rng_state(self) -> dict:
        return self.rng.bit_generator.state

    def restore_rng(self, state: dict) -> None:
        self.rng.bit_generator.state = state
