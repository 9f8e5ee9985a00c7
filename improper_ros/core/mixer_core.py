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
  learner is told those probabilities. With none fresh nothing is published
  (a fallback is a twist_mux input below the mixture: it wins while the
  mixture has nothing fresh). A stale command is never forwarded
  (`stale_forwarded` counts violations of that guard and must stay 0).
- The same holds when fresh controllers exist but pi gives them no positive
  probability together (a one-hot or fixed mixture whose controller is stale
  or late, a softmax that underflowed to 0 for every fresh one, a restriction):
  the tick forwards nothing and is learned from by no transition, counted in
  `zero_probability_ticks`; a learner whose probabilities are not finite (a
  diverged theta) likewise, in `invalid_probability_ticks`. Neither raises:
  the mixture counts as having nothing fresh (`has_fresh_controller`), so
  `mixer/active` says idle and an input below it may win.
- Arbitration (twist_mux's priorities and locks, core/arbitration.py) is the
  `gate`: asked at every decision, it says whether the mixture may forward
  now or who holds it off (an override input that wins, or a lock that masks
  the mixture). A held tick forwards nothing from the mixture, and nothing
  reaches the learner while held. The node forwards
  the override's own messages and reports each (`on_override_forward`): in
  lock-step every forwarded command is one simulator step whose reward is
  consumed unlearned; when the hold ends the unanswered tick is decided at the
  next `poll`, so the loop resumes.
  A suspended mixer (`suspended`: a managed node that is not active) is held
  as by a lock: the mixture forwards nothing and learns nothing, not even a
  transition of its last active tick.
- Learning happens only from ticks whose command was sampled from pi; a
  held tick still consumes its reward (pairing.py), so pairing stays in step.
- Rewards: lock-step pairs them first-in first-out (pairing.py); timer mode
  gives each tick the rewards received during it, aggregated by
  `reward_aggregation` (core/tick_window.py), whatever the reward topic's rate.
- Dwell (`hold_ticks` k): a sampled controller is kept for k consecutive
  ticks while it stays fresh; the learner sees one transition per k-tick
  decision (core/decision_chain.py). k = 1 samples every tick.
- Timer-mode forwarding (`forwarding`). `on_arrival` (default): the tick
  decides which controller the mixture uses until the next tick, and that
  controller's own messages are forwarded as they arrive (`on_command`
  returns them), as twist_mux forwards its winning input: a follower behind a
  one-hot mixture reaches the actuator at its own rate and with one hop of
  latency, as it would alone. At the tick itself the chosen controller's
  latest message is forwarded once if it is not already the mixture's last
  output (it is after a tick that kept the controller, so nothing is sent
  twice; after a switch, the new controller drives from the tick on instead
  of up to one of its periods later). The learner's transitions stay one per
  tick, and each forwarded message is a Decision of its tick (`arrival`), so
  a log can tie every message to the tick's sampled probabilities.
  `per_tick`: sample-and-hold, the chosen controller's latest message once
  per tick, for an actuator that wants commands at the tick rate. Lock-step
  forwards each state's answer once in either case.
- Guarded switch (`set_guard`, core/switch_guard.py). Until the guard's bound says the candidate is
  better, the mixture is the trusted one (the learner, if any, still observes); every learned
  transition is also the guard's, and each look goes to `on_guard_look`. At the switch the
  candidate's learner (a loaded checkpoint) becomes the mixer's learner, or the mixer's own learner
  (the online learner's answer was the candidate) starts driving. Arbitration stays above it: held
  ticks reach neither the learner nor the guard.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from improper_ros.core.arbitration import Hold
from improper_ros.core.checkpoint_schema import check_mixer_checkpoint
from improper_ros.core.decision_chain import DecisionChain
from improper_ros.core.episode_ends import EpisodeEndPairing
from improper_ros.core.learner import Learner
from improper_ros.core.mixture import INVALID, restricted_probabilities, sample, sampling_problem
from improper_ros.core.pairing import CommandBuffer, Transition, TransitionAssembler
from improper_ros.core.switch_guard import GuardLook, SwitchGuard
from improper_ros.core.tick_window import TickWindowAssembler, check_aggregation

INACTIVE = Hold("suspended", "the lifecycle state (not active)")


FORWARDING = ("on_arrival", "per_tick")


def check_forwarding(forwarding: str) -> str:
    if forwarding not in FORWARDING:
        raise ValueError(f"forwarding {forwarding!r} is not one of {', '.join(FORWARDING)}")
    return forwarding


@dataclass
class Decision:
    tick: int
    controller: int  # index into controllers
    probs_used: np.ndarray
    command: Any  # None: nothing to send now (timer, on_arrival: the controller's latest is already out)
    arrival: bool = False  # a message forwarded on arrival for tick `tick`'s decision, not a new decision


@dataclass
class MixerCounters:
    ticks: int = 0
    forwarded: int = 0
    silent_ticks: int = 0  # nothing fresh to forward (including the two below)
    zero_probability_ticks: int = 0  # fresh controllers, but pi gave them no positive probability together
    invalid_probability_ticks: int = 0  # the learner's probabilities were NaN, infinite or negative
    messages_forwarded: int = 0  # commands the mixture put out (timer on_arrival: several per decision)
    transitions: int = 0  # handed to the learner (decisions, with hold_ticks > 1)
    overridden_ticks: int = 0  # ticks an override input won over the mixture
    masked_ticks: int = 0  # ticks a lock masked the mixture
    override_steps: int = 0  # override (and zero) commands forwarded: never learned from
    switches: int = 0  # forwarded controller differs from the previous forwarded one
    stale_forwarded: int = 0  # a stale command about to be forwarded and stopped: must stay 0
    unlearned: int = 0  # transitions completed while learning was disabled or the mixture held off
    stale_ticks: dict[str, int] = field(default_factory=dict)  # per controller: ticks it was excluded


@dataclass
class Dwell:
    """The decision being held: its controller, the probabilities it was drawn from, its ticks so far."""

    controller: int
    probs: np.ndarray
    number: int
    start_tick: int
    ticks: int = 0


def carry_over_theta(theta: np.ndarray, old: Sequence[str], new: Sequence[str]) -> list[float]:
    """Weights for a new controller list: kept controllers keep theirs, new ones get the kept mean.

    Keeping the weights keeps the kept controllers' odds against each other; a
    newcomer starts as likely as the geometric-mean kept controller, neither
    favoured nor starved, and learning moves it from there. A contextual Theta
    (M x d, flat) carries over row by row the same way.
    """
    rows = np.asarray(theta, dtype=float).reshape(len(old), -1)
    kept = {name: rows[old.index(name)] for name in new if name in old}
    start = np.mean(list(kept.values()), axis=0) if kept else np.zeros(rows.shape[1])
    return np.array([kept.get(name, start) for name in new]).ravel().tolist()


class MixerCore:
    """Lock-step (`on_state` opens a tick) or timer (`on_timer` opens a tick) mixing."""

    def __init__(
        self,
        controllers: list[str],
        learner: Learner | None,
        seed: int = 0,
        command_timeout: float = 0.5,
        learning_enabled: bool = True,
        now: float = 0.0,
        state_dim: int = 0,
        lockstep: bool = True,
        episodic: bool = False,
        truncation: bool = False,
        controller_timeouts: Mapping[str, float] | None = None,
        gate: Callable[[float], Hold | None] | None = None,
        hold_ticks: int = 1,
        discount: float = 0.9,
        reward_aggregation: str = "mean",
        forwarding: str = "on_arrival",
    ) -> None:
        self._check_controllers(controllers)
        self.controllers = list(controllers)
        self.state_dim = state_dim
        self.learner = learner
        self.rng = np.random.default_rng(seed)
        self.command_timeout = command_timeout
        self.controller_timeouts: dict[str, float] = dict(controller_timeouts or {})
        self.learning_enabled = learning_enabled
        self.buffers = [CommandBuffer() for _ in controllers]
        self.assembler = (
            TransitionAssembler(uses_done=episodic)
            if lockstep
            else TickWindowAssembler(reward_aggregation, uses_done=episodic)
        )
        # truncation: the simulator also says which episode endings were cuts (on_truncated)
        self.episode_ends = EpisodeEndPairing() if truncation else None
        self.counters = MixerCounters()
        self.started = now
        self.lockstep = lockstep
        self.forwarding = check_forwarding(forwarding)
        self.gate = gate
        self._held: Hold | None = None  # as of the latest tick, or since an override was forwarded
        # lock-step: commands forwarded (the mixture's and overrides'); the simulator steps once per command,
        # so state number `tick` already has a command on its way when more than `tick` went out
        self._commands_out = 0
        self.hold_ticks = hold_ticks
        self.chain = DecisionChain(hold_ticks, discount)
        self._dwell: Dwell | None = None
        self._decisions_started = 0
        self._decision_of_tick: dict[int, tuple[int, int]] = {}  # tick -> (decision number, position)
        self._last_forwarded: int | None = None
        self.suspended = False  # a managed node that is not active: held (see the module docstring)
        self._last_arrival: float | None = None
        self._previous_arrival: float | None = None
        self.tick = -1
        self._state: np.ndarray | None = None
        self._stamp: object = None
        self._waiting: tuple[int, int, np.ndarray, float] | None = None  # tick, controller, probs, deadline
        self.last_decision: Decision | None = None
        self._opened_at: float | None = None  # clock reading of the latest tick
        # timer mode: (window start, window end, reward) of the latest tick transition handed to learning
        self.last_learned: tuple[float, float, float] | None = None
        self._window: tuple[float, float] | None = None  # the window that the opening tick just closed
        # timer, on_arrival: the open tick's decision (controller, probabilities) whose messages go out on arrival
        self._tick_choice: tuple[int, np.ndarray] | None = None
        # the mixture's message last put out: (its controller's buffer, that buffer's message count); None after
        # an override's or a zero command, or before any
        self._on_output: tuple[CommandBuffer, int] | None = None
        self.guard: SwitchGuard | None = None
        self._candidate_learner: Learner | None = None  # a loaded checkpoint's, the mixer's learner after the switch
        self.on_guard_look: Callable[[GuardLook], None] | None = None

    @staticmethod
    def _check_controllers(controllers: Sequence[str]) -> None:
        if not controllers:
            raise ValueError("at least one controller is needed")
        if len(set(controllers)) != len(controllers):
            raise ValueError(f"controller names must be unique: {list(controllers)}")
        if not all(controllers):
            raise ValueError("controller names must not be empty")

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

    def hold(self, now: float) -> Hold | None:
        """Who holds the mixture off now (None: it may forward)."""
        if self.suspended:
            return INACTIVE
        return None if self.gate is None else self.gate(now)

    @property
    def held(self) -> Hold | None:
        return self._held

    def has_fresh_controller(self, now: float) -> bool:
        """Whether the mixture has a command it could forward: the mixture input's freshness.

        A fresh controller counts only if pi gives the fresh ones a positive probability together
        (before the learner exists, being fresh is enough: there is no pi to ask yet)."""
        # sampling_problem's rule in one loop: the arbitration asks on every decision and check
        probs = None if self.learner is None else self.mixture(self._state).tolist()
        found = False
        for i in range(len(self.controllers)):
            p = 1.0 if probs is None else probs[i]
            if not 0.0 <= p < math.inf:  # NaN fails every comparison: nothing can be sampled
                return False
            found = found or (p > 0.0 and self.is_fresh(i, now)
                              and (self.lockstep or self.buffers[i].latest() is not None))
        return found

    # --- inputs -------------------------------------------------------------
    def on_command(self, name: str, command: Any, now: float) -> Decision | None:
        """A command from controller `name`; may complete a tick waiting for it."""
        index = self.controllers.index(name)  # ValueError for unknown names: caller reports
        # the newest state that can exist: the simulator may have stepped on overrides the mixer has not seen
        self.buffers[index].add(command, max(self.tick, self._commands_out - 1, 0), now)
        choice = self._tick_choice
        if choice is not None and choice[0] == index:
            return self._forward_arrival(index, choice[1], command, now)
        if self._waiting is not None and self._waiting[1] == index:
            tick, _, probs, _ = self._waiting
            held = self.hold(now)
            if held is not None:
                self._waiting = None
                self._held = held
                return None
            answer = self.buffers[index].answer_for(tick)
            if answer is not None:
                return self._forward(tick, index, probs, answer, now)
        return None

    def on_override_forward(self, now: float, held: Hold | None = None) -> None:
        """The node forwarded an override input's message (or a zero command) instead of the mixture;
        `held`: who holds the mixture off, if the caller knows (else the gate is asked)."""
        self._waiting = None
        self._dwell = None
        self._tick_choice = None  # the open tick's controller no longer drives
        self._on_output = None
        held = held or self.hold(now)
        if held is not None:
            self._held = held
        self.counters.override_steps += 1
        if not self.lockstep:
            self.assembler.on_unlearned_forward()  # the open tick's window is not the mixture's alone
        if self.lockstep and self.tick >= 0:
            # the simulator steps on it: one reward to consume, never to learn from
            self.assembler.on_unlearned_step()
            self._commands_out += 1

    def on_reward(self, reward: float) -> int:
        """A reward; returns how many transitions it completed (and taught)."""
        return self._learn(self.assembler.on_reward(reward))

    def on_rejected_reward(self) -> int:
        """A reward message refused by the node's checks. Lock-step: its step is consumed unlearned, so
        the pairing does not slip by one for good; timer mode: its tick's window just never had it."""
        if not self.lockstep:
            return 0
        return self._learn(self.assembler.on_rejected_reward())

    def on_done(self, done: bool) -> int:
        """An episode-end flag (episodic simulators); returns how many transitions it completed."""
        if self.episode_ends is not None:
            return self._learn_ends(self.episode_ends.on_done(done))
        return self._learn(self.assembler.on_done(done))

    def on_truncated(self, truncated: bool) -> int:
        """A step's flag saying its episode ending was a cut (with `truncation`); as on_done."""
        if self.episode_ends is None:
            return 0
        return self._learn_ends(self.episode_ends.on_truncated(truncated))

    def _learn_ends(self, ends: list[tuple[bool, bool]]) -> int:
        return sum(self._learn(self.assembler.on_done(done, truncated)) for done, truncated in ends)

    def on_state(self, state: np.ndarray, now: float, stamp: object = None) -> Decision | None:
        """Lock-step tick: a new state arrived; sample a controller for it.

        A state with the same stamp as the previous one is a re-send (the
        simulator heard no command): it opens no tick; the decision already
        made for it is forwarded again, or, if none could be made, made now.
        """
        if stamp is not None and stamp == self._stamp:
            # the simulator holds no command for this state, whatever went out before
            self._commands_out = self.tick
            if self.last_decision is not None and self.last_decision.tick == self.tick:
                self._commands_out += 1
                self.counters.messages_forwarded += 1
                return self.last_decision
            if self._waiting is not None:
                return None
        else:
            self._stamp = stamp
            self._previous_arrival, self._last_arrival = self._last_arrival, now
            self._open_tick(state, now)
        if self._held is not None or self._commands_out > self.tick:
            return None  # held off, or an override forwarded after the previous state will step this one
        return self._decide_lockstep(now)

    def _decide_lockstep(self, now: float) -> Decision | None:
        mask = self._tick_mask(now)
        if not mask.any():
            return self._silent()
        chosen = self._choose(mask)
        if chosen is None:
            return None
        index, probs = chosen
        answer = self.buffers[index].answer_for(self.tick)
        if answer is not None:
            return self._forward(self.tick, index, probs, answer, now)
        self._waiting = (self.tick, index, probs, now + self.timeout(index))
        return None

    def on_timer(self, state: np.ndarray, now: float) -> Decision | None:
        """Timer tick: zero-order hold of the latest state; choose a controller among the fresh ones.

        per_tick forwards its latest command now; on_arrival forwards it now only if it is not the
        mixture's last output, and its next messages as they arrive (on_command)."""
        self._open_tick(state, now)
        self._tick_choice = None
        if self._held is not None:
            return None
        mask = self._tick_mask(now) & np.array([b.latest() is not None for b in self.buffers])
        if not mask.any():
            return self._silent()
        chosen = self._choose(mask)
        if chosen is None:
            return None
        index, probs = chosen
        buffer = self.buffers[index]
        command = buffer.latest()[0]
        if self.forwarding == "on_arrival":
            self._tick_choice = (index, probs)
            if self._on_output == (buffer, buffer.count):
                command = None  # already out: a follower alone would not have sent it twice either
        return self._forward(self.tick, index, probs, command, now)

    def poll(self, now: float) -> Decision | None:
        """Lock-step: if the chosen controller missed its deadline, choose among those that answered;
        if the hold on an unanswered tick has ended, decide it now."""
        if self._waiting is None:
            return self._resume(now)
        tick, index, _, deadline = self._waiting
        held = self.hold(now)
        if now < deadline and held is None:
            return None
        self._waiting = None
        if held is not None:
            self._held = held
            return None
        # it missed its deadline: stale until it speaks again
        self.buffers[index].forget()
        self.buffers[index].last_received = -np.inf
        self._dwell = None
        answered = np.array(
            [
                self.is_fresh(i, now) and self.buffers[i].answer_for(tick) is not None
                for i in range(len(self.controllers))
            ]
        )
        if not answered.any():
            return self._silent()
        choice = self._choose(answered)
        if choice is None:
            return None
        chosen, probs = choice
        return self._forward(tick, chosen, probs, self.buffers[chosen].answer_for(tick), now)

    def _resume(self, now: float) -> Decision | None:
        """The latest state went unanswered while the mixture was held: decide it once the hold ends."""
        if not self.lockstep or self._held is None or self._commands_out > self.tick or self.tick < 0:
            return None
        if self.hold(now) is not None:
            return None
        self._held = None
        return self._decide_lockstep(now)

    # --- run-time changes ---------------------------------------------------
    def set_controllers(self, controllers: list[str]) -> None:
        """Add or remove controllers (cmd_vel_mux style) without forgetting what was learned.

        Kept controllers keep their buffers and weights (carry_over_theta); the learner resizes in
        place (Learner.resize: the critic values states, not controllers, and is kept).
        Transitions in flight refer to the old indices and probabilities, so they are dropped
        (at most a batch).
        """
        self._check_controllers(controllers)
        old = self.controllers
        buffers = dict(zip(old, self.buffers, strict=True))
        if self.learner is not None:
            self.learner.resize(carry_over_theta(self.learner.theta, old, controllers))
        self.controllers = list(controllers)
        self.buffers = [buffers.get(name) or CommandBuffer() for name in controllers]
        self.assembler.reset()
        self.chain.reset()
        self._decision_of_tick.clear()
        self._dwell = None
        self._last_forwarded = None
        self._waiting = None
        self._tick_choice = None
        self.last_decision = None

    # --- internals ----------------------------------------------------------
    def _open_tick(self, state: np.ndarray, now: float) -> None:
        if self.learner is None:
            raise RuntimeError("set_learner() before the first tick")
        self.tick += 1
        self.counters.ticks += 1
        self._waiting = None
        self._state = state
        self._window = None if self._opened_at is None else (self._opened_at, now)
        self._opened_at = now
        self._learn(self.assembler.on_state(state, self.tick))
        self._held = self.hold(now)
        if self._held is not None:
            if self._held.kind == "masked":
                self.counters.masked_ticks += 1
            else:
                self.counters.overridden_ticks += 1
            if not self.lockstep:
                # a timer tick has its reward whatever was forwarded: consume it unlearned
                self.assembler.on_unlearned_forward()

    def _choose(self, available: np.ndarray) -> tuple[int, np.ndarray] | None:
        """The controller for this tick: the held decision's while it lasts and is available, else a sample;
        None (a silent tick, counted) when pi gives the available controllers nothing to sample from."""
        dwell = self._dwell
        if (
            dwell is not None
            and dwell.ticks < self.hold_ticks
            and self.tick == dwell.start_tick + dwell.ticks
            and available[dwell.controller]
        ):
            return dwell.controller, dwell.probs
        pi = self.mixture(self._state)
        problem = sampling_problem(pi, available)
        if problem is not None:
            self._dwell = None
            self.counters.silent_ticks += 1
            if problem == INVALID:
                self.counters.invalid_probability_ticks += 1
            else:
                self.counters.zero_probability_ticks += 1
            return None
        probs = restricted_probabilities(pi, available)
        index = sample(probs, self.rng.random())
        self._decisions_started += 1
        self._dwell = Dwell(index, probs, self._decisions_started, self.tick)
        return index, probs

    def _tick_mask(self, now: float) -> np.ndarray:
        mask = self.fresh_mask(now)
        for i in np.flatnonzero(~mask):
            name = self.controllers[i]
            self.counters.stale_ticks[name] = self.counters.stale_ticks.get(name, 0) + 1
        return mask

    def _silent(self) -> None:
        self.counters.silent_ticks += 1
        return None

    def _forward_arrival(self, index: int, probs: np.ndarray, command: Any, now: float) -> Decision | None:
        """on_arrival: a message of the controller the open tick chose, forwarded unless the mixture is held."""
        if self.hold(now) is not None:
            # an override or a lock took over mid-tick: this tick's window is no longer the mixture's alone
            self._tick_choice = None
            self._dwell = None
            self.assembler.on_unlearned_forward()
            return None
        if not self.is_fresh(index, now):
            self.counters.stale_forwarded += 1
            return None
        self._put_out(index)
        return Decision(self.tick, index, probs, command, arrival=True)

    def _put_out(self, index: int) -> None:
        buffer = self.buffers[index]
        self._on_output = (buffer, buffer.count)
        self.counters.messages_forwarded += 1

    def _forward(self, tick: int, index: int, probs: np.ndarray, command: Any, now: float) -> Decision | None:
        self._waiting = None
        if not self.is_fresh(index, now):
            self.counters.stale_forwarded += 1
            self._tick_choice = None
            return None
        self.counters.forwarded += 1
        if command is not None:
            self._put_out(index)
        if tick == self.tick:
            self.assembler.on_selection(index, probs)
            self._commands_out += 1
            dwell = self._dwell
            if self.hold_ticks > 1 and dwell is not None and dwell.controller == index:
                self._decision_of_tick[tick] = (dwell.number, dwell.ticks)
                dwell.ticks += 1
                if len(self._decision_of_tick) > 4 * self.assembler.max_pending:
                    for old in sorted(self._decision_of_tick)[: self.assembler.max_pending]:
                        del self._decision_of_tick[old]
        self._note_forwarded(index)
        decision = Decision(tick, index, probs, command)
        self.last_decision = decision
        return decision

    def _note_forwarded(self, index: int) -> None:
        if self._last_forwarded is not None and index != self._last_forwarded:
            self.counters.switches += 1
        self._last_forwarded = index

    def _learn(self, transitions: list[Transition]) -> int:
        if not transitions:
            return 0
        # suspended: not even a transition of the last active tick, so a checkpoint taken now stays the last word
        if self._held is not None or self.suspended:
            self.counters.unlearned += len(transitions)
            return 0
        if self.guard is not None and not self.guard.switched:
            self._guard_observe(transitions)
        if not self.learning_enabled:
            self.counters.unlearned += len(transitions)
            return 0
        if not self.lockstep and self._window is not None:
            self.last_learned = (*self._window, transitions[-1].reward)
        if self.hold_ticks > 1:
            transitions = [
                decision
                for t in transitions
                for decision in self.chain.push(t, *self._decision_of_tick.pop(t.tick, (-1, -1)))
            ]
        for t in transitions:
            if t.truncated:
                self.learner.observe(t.state, t.controller, t.reward, t.next_state, t.probs_used, done=t.done,
                                     truncated=True)
            else:  # a learner written before `truncated` keeps working wherever nothing is cut
                self.learner.observe(t.state, t.controller, t.reward, t.next_state, t.probs_used, done=t.done)
        self.counters.transitions += len(transitions)
        return len(transitions)

    def set_reward_aggregation(self, aggregation: str) -> None:
        """Timer mode: mean | sum | latest over a tick's rewards, from the open tick's window on."""
        if not self.lockstep:
            self.assembler.aggregation = check_aggregation(aggregation)

    def set_learner(self, learner: Learner) -> None:
        self.learner = learner

    # --- the guarded switch -------------------------------------------------
    def mixture(self, state: np.ndarray | None) -> np.ndarray:
        """What the mixture samples from: the trusted mixture while the guard holds, else the learner's."""
        if self.guard is not None and not self.guard.switched:
            return self.guard.trusted
        return self.learner.probabilities(state)

    def set_guard(self, guard: SwitchGuard, candidate_learner: Learner | None = None) -> None:
        """Guard the switch to `candidate_learner` (a loaded checkpoint's), or to the mixer's own learner (None)."""
        if guard.trusted.size != len(self.controllers):
            raise ValueError(f"the trusted mixture has {guard.trusted.size} probabilities for "
                             f"{len(self.controllers)} controllers")
        self.guard, self._candidate_learner = guard, candidate_learner

    def _guard_observe(self, transitions: list[Transition]) -> None:
        for t in transitions:
            look = self.guard.observe(t.tick, t.state, t.controller, t.probs_used, t.reward)
            if look is None:
                continue
            if look.switched and self._candidate_learner is not None:
                self.learner, self._candidate_learner = self._candidate_learner, None
            if self.on_guard_look is not None:
                self.on_guard_look(look)
            if look.switched:
                return

    def rng_state(self) -> dict:
        return self.rng.bit_generator.state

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
        """Restore checkpoint(); ValueError saying why (and nothing changed) when it is another mixer's or invalid."""
        check_mixer_checkpoint(payload, self.controllers, algorithm)
        if self.learner is None:
            raise RuntimeError("set_learner() before restore()")
        rng = np.random.default_rng()
        rng.bit_generator.state = payload["rng"]
        self.learner.load_state_dict(payload["learner"])  # ValueError (nothing changed) for another learner's state
        self.rng = rng
        self.tick, self.counters.ticks = payload["tick"], payload["ticks"]
