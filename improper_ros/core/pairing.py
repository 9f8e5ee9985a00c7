"""Pairing messages of the same step, whatever order DDS delivers them in.

Lock-step protocol (one tick per state message): the simulator publishes
r_t (the reward of the step just taken) and then s_{t+1}; controllers answer
each state with one command; the mixer forwards the chosen controller's
answer to the current state. Topics are delivered in order *within* a topic
(reliable QoS, one publisher) but in any order *across* topics, so:

- TransitionAssembler matches rewards to transitions first-in first-out:
  the k-th reward belongs to the k-th transition (s_k, m_k, s_{k+1}),
  whether it arrives before or after s_{k+1}. A reward that arrives while no
  forwarded selection awaits one (before the first tick, after a restart)
  belongs to no transition of ours and is dropped. A tick whose command was
  forwarded but must not be learned from (an override's) still awaits its
  reward, so that reward cannot slide onto the next learned tick; the
  transition is consumed and discarded instead. A lock-step simulator steps
  once per command it hears, so an override forwarded on a tick that already
  has a command (event-driven, between two states) is one more step: it
  awaits a reward of its own, after the tick's (`on_unlearned_step`).
- CommandBuffer numbers each controller's answers: its next command answers
  the state after the one its previous command answered. An answer can lag
  any number of states (a controller that was not chosen may be slow) but
  cannot be more than one state ahead of the newest state that can exist, so
  labels are capped there (the newest the mixer has seen, or later when
  forwarded overrides have stepped the simulator). This needs controllers
  that answer each state once (the package's controllers ignore a re-sent
  state with the same stamp); a controller that went stale restarts its
  numbering when it speaks.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass
class Transition:
    state: np.ndarray
    controller: int
    probs_used: np.ndarray
    reward: float
    next_state: np.ndarray
    tick: int  # tick of `state`
    done: bool = False  # the episode ended with this step: next_state starts a new one
    truncated: bool = False  # ...by a cut (a time limit), not in a terminal state


@dataclass
class _Pending:
    state: np.ndarray
    controller: int  # _UNLEARNED: forwarded but not learned from
    probs_used: np.ndarray | None
    next_state: np.ndarray
    tick: int


_UNLEARNED = -1  # selection marker of a forwarded tick that must not be learned from
_REJECTED = math.nan  # a refused reward's place in the queue (check_reward lets no NaN through)


class TransitionAssembler:
    """Builds (s_t, m_t, r_t, s_{t+1}) from states, selections and rewards."""

    def __init__(self, max_pending: int = 64, uses_done: bool = False) -> None:
        self.max_pending = max_pending
        # episodic simulators also publish one `done` flag per step, paired like rewards
        self.uses_done = uses_done
        self._dones: deque[tuple[bool, bool]] = deque()  # (done, truncated)
        self._pending: deque[_Pending] = deque()
        self._rewards: deque[float] = deque()
        self._last: tuple[np.ndarray, int | None, np.ndarray | None, int] | None = None
        self.discarded = 0  # transitions of unlearned ticks, consumed with their reward
        self._awaiting_reward = 0  # selections made whose reward has not arrived
        self._awaiting_done = 0  # the same for done flags (they may arrive before the reward)
        self._extra_steps = 0  # unlearned steps commanded after the latest state's own command
        self.dropped = 0  # transitions or rewards discarded because the other never came

    def on_state(self, state: np.ndarray, tick: int) -> list[Transition]:
        """A new state s_{t+1}; closes the previous tick's transition if it had a selection."""
        if self._last is not None:
            prev_state, controller, probs, prev_tick = self._last
            if controller is not None:
                self._pending.append(_Pending(prev_state, controller, probs, state, prev_tick))
            for _ in range(self._extra_steps):
                self._pending.append(_Pending(prev_state, _UNLEARNED, None, state, prev_tick))
            while len(self._pending) > self.max_pending:
                self._pending.popleft()
                self.dropped += 1
        self._extra_steps = 0
        self._last = (state, None, None, tick)
        return self._match()

    def on_selection(self, controller: int, probs_used: np.ndarray) -> None:
        """The controller chosen (and forwarded) for the latest state."""
        if self._last is None:
            raise RuntimeError("a selection needs a state first")
        state, previous, _, tick = self._last
        if previous is None:
            self._awaiting_reward += 1
            self._awaiting_done += int(self.uses_done)
        self._last = (state, controller, probs_used, tick)

    def on_unlearned_forward(self) -> None:
        """A command was forwarded for the latest state that must not be learned from."""
        if self._last is not None:  # no state since a reset: no transition to mark
            self.on_selection(_UNLEARNED, None)

    def on_unlearned_step(self) -> None:
        """A command that must not be learned from was forwarded to a simulator stepping per command:
        it earns one reward, whether or not the latest state already had its command."""
        if self._last is None:
            return
        if self._last[1] is None:
            self.on_selection(_UNLEARNED, None)
            return
        self._extra_steps += 1
        self._awaiting_reward += 1
        self._awaiting_done += int(self.uses_done)

    def on_reward(self, reward: float) -> list[Transition]:
        if self._awaiting_reward == 0:
            self.dropped += 1
            return []
        self._awaiting_reward -= 1
        self._rewards.append(reward)
        if len(self._rewards) > self.max_pending:
            self._rewards.popleft()
            self.dropped += 1
        return self._match()

    def on_rejected_reward(self) -> list[Transition]:
        """A reward message that arrived but was refused (NaN, outside reward_limits): it still takes its
        step's place in the queue, so the next reward pairs with the next step; that step is not learned."""
        return self.on_reward(_REJECTED)

    def on_done(self, done: bool, truncated: bool = False) -> list[Transition]:
        """The episode-end flags of a step, paired first-in first-out like rewards."""
        if not self.uses_done or self._awaiting_done == 0:
            if self.uses_done:
                self.dropped += 1
            return []
        self._awaiting_done -= 1
        self._dones.append((bool(done), bool(truncated)))
        return self._match()

    def reset(self) -> None:
        """Forget everything in flight (e.g. after an episode reset or a lock)."""
        self._pending.clear()
        self._rewards.clear()
        self._last = None
        self._awaiting_reward = 0
        self._awaiting_done = 0
        self._extra_steps = 0
        self._dones.clear()

    def _match(self) -> list[Transition]:
        complete = []
        while self._pending and self._rewards and (self._dones or not self.uses_done):
            p = self._pending.popleft()
            ended, cut = self._dones.popleft() if self.uses_done else (False, False)
            reward = self._rewards.popleft()
            if p.controller == _UNLEARNED or math.isnan(reward):
                self.discarded += 1
                continue
            complete.append(Transition(p.state, p.controller, p.probs_used, reward, p.next_state, p.tick, ended, cut))
        return complete


class CommandBuffer:
    """One controller's recent commands, each labelled with the tick it answers."""

    def __init__(self, keep: int = 4) -> None:
        self._by_tick: dict[int, tuple[Any, float]] = {}
        self._keep = keep
        self.last_tick: int | None = None
        self.last_received: float | None = None  # seconds, the mixer's clock
        self.count = 0  # commands received: names the latest one (timer mode: "already forwarded?")

    def add(self, command: Any, newest_state_tick: int, now: float) -> int:
        """Store a command received at `now`; returns the tick it is taken to answer."""
        guess = newest_state_tick if self.last_tick is None else self.last_tick + 1
        tick = min(guess, newest_state_tick + 1)
        self.last_tick = tick
        self.last_received = now
        self.count += 1
        self._by_tick[tick] = (command, now)
        for old in sorted(self._by_tick)[: -self._keep]:
            del self._by_tick[old]
        return tick

    def answer_for(self, tick: int) -> Any | None:
        entry = self._by_tick.get(tick)
        return None if entry is None else entry[0]

    def latest(self) -> tuple[Any, float] | None:
        if self.last_tick is None:
            return None
        return self._by_tick.get(self.last_tick)

    def forget(self) -> None:
        """The controller went stale: its numbering restarts when it speaks again."""
        self._by_tick.clear()
        self.last_tick = None
