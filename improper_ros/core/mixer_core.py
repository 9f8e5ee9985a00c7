"""The mixer's decision logic, free of ROS: what to forward, and what to learn.

The node feeds it states, controller commands, rewards and lock messages with
a clock reading (seconds); it answers with Decisions (forward this
controller's command) and feeds complete transitions to the learner.

Safety rules, per DESIGN.md:

- Freshness. A controller is stale when its newest command is older than its
  timeout (`controller_timeouts[name]`, else `command_timeout`). In timer mode
  that is `now - last command`. In lock-step it is measured against the
  previous state's arrival: controllers only speak after a state, so a pause
  of the whole loop must not make every one of them stale; and one that missed
  its deadline while chosen is stale until it speaks again. A stale controller
  rejoins as soon as it publishes again.
- Only fresh controllers are sampled, from pi renormalised over them, and the
  learner is told those probabilities. With none fresh the fallback
  controller's command is used if it is fresh, else nothing is published. A
  stale command is never forwarded (`stale_forwarded` counts violations of
  that guard and must stay 0).
- Locks (as in twist_mux). A lock is engaged while its last message was true,
  or while it has been silent for longer than `lock_timeout` (when positive).
  With a positive lock_timeout a lock never heard is engaged from the start
  until its publisher speaks (as in twist_mux, whose lock stamps start at 0):
  the safe reading of a dead-man switch that has not checked in. With lock_timeout = 0 locks
  never time out and a lock never heard is released. While any lock is
  engaged only the fallback is forwarded (or nothing) and nothing is learned.
  A suspended mixer (`suspended`: a managed node that is not active) acts as
  if a lock were engaged; "silent" forwards not even the fallback.
- Learning happens only from ticks whose command was sampled from pi; a
  fallback or locked tick still consumes its reward (pairing.py), so pairing
  stays in step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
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
    locked_ticks: int = 0
    stale_forwarded: int = 0  # a stale command about to be forwarded and stopped: must stay 0
    unlearned: int = 0  # transitions completed while learning was disabled or a lock engaged
    stale_ticks: dict[str, int] = field(default_factory=dict)  # per controller: ticks it was excluded


class LockSet:
    """twist_mux-style locks: engaged when true, or silent for longer than `timeout` (> 0)."""

    def __init__(self, names: Sequence[str], timeout: float) -> None:
        self.timeout = timeout
        self._value: dict[str, bool] = {name: False for name in names}
        self._heard: dict[str, float | None] = {name: None for name in names}

    @property
    def names(self) -> list[str]:
        return list(self._value)

    def on_lock(self, name: str, engaged: bool, now: float) -> None:
        self._value[name] = engaged
        self._heard[name] = now

    def last_message(self, name: str) -> tuple[bool, float] | None:
        """(value, time heard) of the newest message on lock `name`, None if never heard."""
        heard = self._heard.get(name)
        return None if heard is None else (self._value[name], heard)

    def engaged(self, name: str, now: float) -> bool:
        if self._value[name]:
            return True
        if self.timeout <= 0:
            return False
        heard = self._heard[name]
        return heard is None or now - heard > self.timeout

    def any_engaged(self, now: float) -> bool:
        return any(self.engaged(name, now) for name in self._value)


def carry_over_theta(theta: np.ndarray, old: Sequence[str], new: Sequence[str]) -> list[float]:
    """Weights for a new controller list: kept controllers keep theirs, new ones get the kept mean.

    Keeping the weights keeps the kept controllers' odds against each other; a
    newcomer starts as likely as the geometric-mean kept controller, neither
    favoured nor starved, and learning moves it from there.
    """
    kept = {name: float(theta[old.index(name)]) for name in new if name in old}
    start = float(np.mean(list(kept.values()))) if kept else 0.0
    return [kept.get(name, start) for name in new]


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
        controller_timeouts: Mapping[str, float] | None = None,
        locks: Sequence[str] = (),
        lock_timeout: float = 0.0,
    ) -> None:
        self._check_controllers(controllers, fallback_controller)
        self.controllers = list(controllers)
        self.state_dim = state_dim
        self.learner = learner
        self.rng = np.random.default_rng(seed)
        self.command_timeout = command_timeout
        self.controller_timeouts: dict[str, float] = dict(controller_timeouts or {})
        self.fallback_controller = fallback_controller
        self.learning_enabled = learning_enabled
        self.buffers = [CommandBuffer() for _ in controllers]
        self.assembler = TransitionAssembler(uses_done=episodic)
        self.counters = MixerCounters()
        self.started = now
        self.lockstep = lockstep
        self.locks = LockSet(locks, lock_timeout)
        self._locked = False  # as of the latest tick
        self.suspended: str | None = None  # None: running; "fallback" or "silent" (see the module docstring)
        self._last_arrival: float | None = None
        self._previous_arrival: float | None = None
        self.tick = -1
        self._state: np.ndarray | None = None
        self._stamp: object = None
        self._waiting: tuple[int, int, np.ndarray, float] | None = None  # tick, controller, probs, deadline
        self.last_decision: Decision | None = None

    @staticmethod
    def _check_controllers(controllers: Sequence[str], fallback_controller: str) -> None:
        if not controllers:
            raise ValueError("at least one controller is needed")
        if len(set(controllers)) != len(controllers):
            raise ValueError(f"controller names must be unique: {list(controllers)}")
        if not all(controllers):
            raise ValueError("controller names must not be empty")
        if fallback_controller and fallback_controller not in controllers:
            raise ValueError(f"fallback_controller {fallback_controller!r} is not one of {list(controllers)}")

    # --- freshness ----------------------------------------------------------
    def timeout(self, index: int) -> float:
        own = self.controller_timeouts.get(self.controllers[index], 0.0)
        return own if own > 0 else self.command_timeout

    def is_fresh(self, index: int, now: float) -> bool:
        received = self.buffers[index].last_received
        timeout = self.timeout(index)
        if self.lockstep:
            if received is None:
                return True  # never heard: a candidate until it misses a deadline
            reference = self._previous_arrival if self._previous_arrival is not None else now
            return received >= min(reference, now) - timeout
        if received is None:
            # never heard yet: give it its timeout after start to speak up
            return now - self.started <= timeout
        return now - received <= timeout

    def fresh_mask(self, now: float) -> np.ndarray:
        mask = np.array([self.is_fresh(i, now) for i in range(len(self.controllers))])
        for i, fresh in enumerate(mask):
            if not fresh and self.buffers[i].last_tick is not None:
                self.buffers[i].forget()
        return mask

    def locked(self, now: float) -> bool:
        return self.suspended is not None or self.locks.any_engaged(now)

    # --- inputs -------------------------------------------------------------
    def on_command(self, name: str, command: Any, now: float) -> Decision | None:
        """A command from controller `name`; may complete a tick waiting for it."""
        index = self.controllers.index(name)  # ValueError for unknown names: caller reports
        self.buffers[index].add(command, max(self.tick, 0), now)
        if self._waiting is not None and self._waiting[1] == index:
            tick, _, probs, _ = self._waiting
            if self.locked(now):
                self._waiting = None
                return self._fall_back(now)
            answer = self.buffers[index].answer_for(tick)
            if answer is not None:
                return self._forward(tick, index, probs, answer, now)
        return None

    def on_lock(self, name: str, engaged: bool, now: float) -> None:
        self.locks.on_lock(name, engaged, now)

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
            self._previous_arrival, self._last_arrival = self._last_arrival, now
            self._open_tick(state, now)
        if self._locked:
            return self._fall_back(now)
        mask = self._tick_mask(now)
        if not mask.any():
            return self._fall_back(now)
        probs = restricted_probabilities(self.learner.probabilities(), mask)
        index = sample(probs, self.rng.random())
        answer = self.buffers[index].answer_for(self.tick)
        if answer is not None:
            return self._forward(self.tick, index, probs, answer, now)
        self._waiting = (self.tick, index, probs, now + self.timeout(index))
        return None

    def on_timer(self, state: np.ndarray, now: float) -> Decision | None:
        """Timer tick: zero-order hold of the latest state; forward the latest fresh command."""
        self._open_tick(state, now)
        if self._locked:
            return self._fall_back(now)
        mask = self._tick_mask(now) & np.array([b.latest() is not None for b in self.buffers])
        if not mask.any():
            return self._fall_back(now)
        probs = restricted_probabilities(self.learner.probabilities(), mask)
        index = sample(probs, self.rng.random())
        return self._forward(self.tick, index, probs, self.buffers[index].latest()[0], now)

    def poll(self, now: float) -> Decision | None:
        """Lock-step: if the chosen controller missed its deadline, choose among those that answered."""
        if self._waiting is None:
            return None
        tick, index, _, deadline = self._waiting
        if now < deadline and not self.locked(now):
            return None
        self._waiting = None
        if self.locked(now):
            return self._fall_back(now)
        # it missed its deadline: stale until it speaks again
        self.buffers[index].forget()
        self.buffers[index].last_received = -np.inf
        answered = np.array(
            [
                self.is_fresh(i, now) and self.buffers[i].answer_for(tick) is not None
                for i in range(len(self.controllers))
            ]
        )
        if not answered.any():
            return self._fall_back(now)
        probs = restricted_probabilities(self.learner.probabilities(), answered)
        chosen = sample(probs, self.rng.random())
        return self._forward(tick, chosen, probs, self.buffers[chosen].answer_for(tick), now)

    # --- run-time changes ---------------------------------------------------
    def set_controllers(self, controllers: list[str]) -> None:
        """Add or remove controllers (cmd_vel_mux style) without forgetting what was learned.

        Kept controllers keep their buffers and weights (carry_over_theta); the learner resizes in
        place (Learner.resize: the critic values states, not controllers, and is kept).
        Transitions in flight refer to the old indices and probabilities, so they are dropped
        (at most a batch).
        """
        self._check_controllers(controllers, self.fallback_controller)
        old = self.controllers
        buffers = dict(zip(old, self.buffers, strict=True))
        if self.learner is not None:
            self.learner.resize(carry_over_theta(self.learner.theta, old, controllers))
        self.controllers = list(controllers)
        self.buffers = [buffers.get(name) or CommandBuffer() for name in controllers]
        self.assembler.reset()
        self._waiting = None
        self.last_decision = None

    def set_locks(self, names: Sequence[str], timeout: float) -> None:
        """New lock topics start as never heard; kept ones keep their last message."""
        previous = self.locks
        self.locks = LockSet(names, timeout)
        for name in names:
            last = previous.last_message(name)
            if last is not None:
                self.locks.on_lock(name, *last)

    # --- internals ----------------------------------------------------------
    def _open_tick(self, state: np.ndarray, now: float) -> None:
        if self.learner is None:
            raise RuntimeError("set_learner() before the first tick")
        self.tick += 1
        self.counters.ticks += 1
        self._waiting = None
        self._state = state
        self._learn(self.assembler.on_state(state, self.tick))
        self._locked = self.locked(now)
        if self._locked:
            self.counters.locked_ticks += 1

    def _tick_mask(self, now: float) -> np.ndarray:
        mask = self.fresh_mask(now)
        for i in np.flatnonzero(~mask):
            name = self.controllers[i]
            self.counters.stale_ticks[name] = self.counters.stale_ticks.get(name, 0) + 1
        return mask

    def _fall_back(self, now: float) -> Decision | None:
        if self.fallback_controller and self.suspended != "silent":
            index = self.controllers.index(self.fallback_controller)
            latest = self.buffers[index].latest()
            if latest is not None and self.is_fresh(index, now):
                self.counters.fallbacks += 1
                # not a sample of pi: its reward is consumed, not learned from
                self.assembler.on_unlearned_forward()
                return Decision(self.tick, index, np.eye(len(self.controllers))[index], latest[0], fallback=True)
        self.counters.silent_ticks += 1
        return None

    def _forward(self, tick: int, index: int, probs: np.ndarray, command: Any, now: float) -> Decision | None:
        self._waiting = None
        if not self.is_fresh(index, now):
            self.counters.stale_forwarded += 1
            return None
        self.counters.forwarded += 1
        if tick == self.tick:
            self.assembler.on_selection(index, probs)
        decision = Decision(tick, index, probs, command)
        self.last_decision = decision
        return decision

    def _learn(self, transitions: list) -> int:
        # suspended: not even a transition of the last active tick, so a checkpoint taken now stays the last word
        if not self.learning_enabled or self._locked or self.suspended is not None:
            self.counters.unlearned += len(transitions)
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

    # --- checkpoints --------------------------------------------------------
    def checkpoint(self, algorithm: str) -> dict[str, Any]:
        """Everything a restart needs: the learner's state, the sampling RNG, tick counters."""
        if self.learner is None:
            raise RuntimeError("nothing learned yet")
        return {
            "controllers": self.controllers,
            "algorithm": algorithm,
            "learner": self.learner.state_dict(),
            "rng": self.rng_state(),
            "tick": self.tick,
            "ticks": self.counters.ticks,
        }

    def restore(self, payload: Mapping[str, Any], algorithm: str) -> None:
        """Restore checkpoint(); ValueError saying why (and nothing changed) when it is another mixer's."""
        if payload.get("controllers") != self.controllers:
            raise ValueError(f"checkpoint is for controllers {payload.get('controllers')}, not {self.controllers}")
        if payload.get("algorithm") != algorithm:
            raise ValueError(f"checkpoint is for algorithm {payload.get('algorithm')!r}, this mixer runs {algorithm!r}")
        if self.learner is None:
            raise RuntimeError("set_learner() before restore()")
        try:
            rng = np.random.default_rng()
            rng.bit_generator.state = payload["rng"]
            tick, ticks = int(payload["tick"]), int(payload["ticks"])
            learner = payload["learner"]
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"checkpoint is incomplete: {error!r}") from error
        self.learner.load_state_dict(learner)  # ValueError (nothing changed) for another learner's state
        self.rng = rng
        self.tick, self.counters.ticks = tick, ticks
