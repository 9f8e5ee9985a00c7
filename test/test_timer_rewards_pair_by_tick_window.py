"""Timer mode: every learned transition carries the rewards received during its own tick.

A 20 Hz mixer tick (MixerCore.on_timer) beside a reward topic at 3x and at 0.5x
the tick rate, each reward delivered in order after a random delay of up to
half a tick (so many cross into the next tick), two controllers at their own
rates (23 Hz and 31 Hz) and a joystick that pre-empts the mixture for 2 s every
1000 ticks. Each reward's value encodes the tick window it arrives in (the
integer part) and its place in that window (thousandths), so a transition
carrying any other tick's rewards shows. Over 10,000 ticks, for mean, sum and
latest: the learner gets exactly the ticks the mixture won, each with the
aggregate of its own window (for an empty window the latest reward, or 0 under
sum: test_tick_window_holds_and_cuts_at_done.py has the rules alone), and no
tick of a joystick period (measured: 9,550 of the 10,000 ticks learned, the
other 450 the joystick's). FIFO pairing (lock-step's rule) on the same messages
gets them wrong (measured: at 0.5x all 5,000 transitions it completes slip, by
up to 64 ticks, its pending cap; at 3x all 9,999 carry the window's first
reward, not its mean), so this test can fail.
"""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.arbitration import Hold
from improper_ros.core.baselines import FixedMixture
from improper_ros.core.mixer_core import MixerCore
from improper_ros.core.pairing import TransitionAssembler
from improper_ros.core.tick_window import REWARD_AGGREGATIONS, TickWindowAssembler

TICK = 0.05  # 20 Hz
TICKS = 10_000
CONTROLLER_HZ = (23.0, 31.0)
TELEOP_EVERY, TELEOP_SECONDS, TELEOP_HZ, TELEOP_TIMEOUT = 1000, 2.0, 17.0, 0.5
GAMMA = 0.9
TICK_TIMES = np.arange(TICKS + 1) * TICK
TELEOP = Hold("overridden", "joystick")


class RecordingLearner(FixedMixture):
    def __init__(self) -> None:
        super().__init__([0.5, 0.5], 2)
        self.seen: list[tuple[int, float, int]] = []  # (tick of s, reward, tick of s')
        self.dones: list[bool] = []

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False):
        self.seen.append((int(state[0]), reward, int(next_state[0])))
        self.dones.append(done)


def reward_arrivals(ratio: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Arrival times (in order, as one DDS topic delivers) and values encoding their tick window."""
    rng = np.random.default_rng(seed)
    period = TICK / ratio
    published = rng.uniform(0, period) + np.arange(int(TICKS * TICK / period)) * period
    arrivals = np.maximum.accumulate(published + rng.uniform(0, 0.5 * TICK, published.size))
    arrivals = arrivals[arrivals < TICK_TIMES[-1]]
    window = np.searchsorted(TICK_TIMES, arrivals, side="right") - 1
    place = np.concatenate([[0], np.cumsum(window[1:] == window[:-1])])
    place -= np.maximum.accumulate(np.where(np.concatenate([[True], window[1:] != window[:-1]]), place, 0))
    return arrivals, window + 1e-3 * place


def expected_rewards(arrivals: np.ndarray, values: np.ndarray, aggregation: str) -> list[float | None]:
    """Each tick's reward computed from the arrival times alone: its window's aggregate, else the latest
    (no increment under sum)."""
    window = np.searchsorted(TICK_TIMES, arrivals, side="right") - 1
    rewards: list[float | None] = []
    latest = None
    for t in range(TICKS):
        mine = values[window == t]
        if mine.size:
            latest = mine[-1]
            rewards.append({"mean": mine.mean(), "sum": mine.sum(), "latest": mine[-1]}[aggregation])
        else:
            rewards.append(0.0 if aggregation == "sum" and latest is not None else latest)
    return rewards


def same(reward: float, expected: float | None) -> bool:
    """Equal to well below the encoding's thousandths (np.isclose's relative default is not)."""
    return expected is not None and abs(reward - expected) < 1e-7


def teleop_messages() -> np.ndarray:
    starts = (np.arange(1, TICKS // TELEOP_EVERY) * TELEOP_EVERY + 0.37) * TICK  # mid-tick, not on one
    return np.concatenate([s + np.arange(int(TELEOP_SECONDS * TELEOP_HZ)) / TELEOP_HZ for s in starts])


def run(aggregation: str, ratio: float, seed: int, hold_ticks: int = 1) -> tuple[RecordingLearner, MixerCore]:
    arrivals, values = reward_arrivals(ratio, seed)
    teleop = teleop_messages()
    # the gate as twist_mux's rule: the joystick wins from its first message until its timeout after the last
    starts = teleop[np.concatenate([[True], np.diff(teleop) > TELEOP_TIMEOUT])]
    ends = teleop[np.concatenate([np.diff(teleop) > TELEOP_TIMEOUT, [True]])] + TELEOP_TIMEOUT

    def gate(now: float) -> Hold | None:
        i = np.searchsorted(starts, now, side="right") - 1
        return TELEOP if i >= 0 and now <= ends[i] else None

    learner = RecordingLearner()
    core = MixerCore(["a", "b"], learner, seed=seed, command_timeout=0.5, lockstep=False, gate=gate,
                     hold_ticks=hold_ticks, discount=GAMMA, reward_aggregation=aggregation)
    # (time, order at equal times, kind, payload): commands before a tick at the same instant
    events = [(t, 2, "tick", i) for i, t in enumerate(TICK_TIMES)]
    events += [(t, 1, "reward", v) for t, v in zip(arrivals, values, strict=True)]
    events += [(t, 1, "teleop", 0) for t in teleop]
    for name, hz in zip(core.controllers, CONTROLLER_HZ, strict=True):
        events += [(k / hz, 0, "command", name) for k in range(int(TICK_TIMES[-1] * hz) + 1)]
    for now, _, kind, payload in sorted(events, key=lambda e: (e[0], e[1])):
        if kind == "tick":
            core.on_timer(np.array([float(payload)]), now)
        elif kind == "reward":
            core.on_reward(float(payload))
        elif kind == "teleop":
            core.on_override_forward(now)
        else:
            core.on_command(payload, 1.0, now)
    return learner, core


def mixture_ticks() -> set[int]:
    """Ticks the mixture won and kept: not held by the joystick, no joystick message before the next tick."""
    teleop = teleop_messages()
    window = set((np.searchsorted(TICK_TIMES, teleop, side="right") - 1).tolist())
    starts = teleop[np.concatenate([[True], np.diff(teleop) > TELEOP_TIMEOUT])]
    ends = teleop[np.concatenate([np.diff(teleop) > TELEOP_TIMEOUT, [True]])] + TELEOP_TIMEOUT
    held = {t for t in range(TICKS) if any(s <= TICK_TIMES[t] <= e for s, e in zip(starts, ends, strict=True))}
    return set(range(TICKS)) - held - window


@pytest.mark.parametrize("ratio", [3.0, 0.5])
@pytest.mark.parametrize("aggregation", REWARD_AGGREGATIONS)
def test_each_learned_transition_carries_its_own_ticks_rewards(aggregation: str, ratio: float) -> None:
    seed = int(ratio * 10)
    arrivals, values = reward_arrivals(ratio, seed)
    expected = expected_rewards(arrivals, values, aggregation)
    learner, core = run(aggregation, ratio, seed)

    learned = {tick: (reward, after) for tick, reward, after in learner.seen}
    assert len(learned) == len(learner.seen), "a tick learned twice"
    assert all(after == tick + 1 for tick, (_, after) in learned.items()), "s' is the next tick's state"
    # the ticks of an episode start before the first reward have nothing to hold: not learned
    first_reward = next(t for t, r in enumerate(expected) if r is not None)
    assert set(learned) == {t for t in mixture_ticks() if t >= first_reward}
    wrong = [(t, r, expected[t]) for t, (r, _) in learned.items() if not same(r, expected[t])]
    assert not wrong, f"{len(wrong)} transitions carry another tick's rewards, e.g. {wrong[:3]}"
    # the integer part names the arrival window: a tick's own, or an earlier one held for an empty window
    heard = set((np.searchsorted(TICK_TIMES, arrivals, side="right") - 1).tolist())
    if aggregation != "sum":
        assert all(int(r) == t if t in heard else int(r) < t for t, (r, _) in learned.items())
    empty = TICKS - len(heard)  # ticks closed without a reward message
    assert core.assembler.ticks_without_reward == empty
    assert empty < 0.01 * TICKS if ratio > 1 else empty > 0.3 * TICKS  # at 0.5x the hold is exercised
    assert core.counters.stale_forwarded == 0


def test_no_transition_of_a_joystick_period_is_learned() -> None:
    learner, core = run("mean", 3.0, 1)
    teleop = teleop_messages()
    first, last = teleop[0], teleop[int(TELEOP_SECONDS * TELEOP_HZ) - 1] + TELEOP_TIMEOUT
    during = [t for t, _, _ in learner.seen if first - TICK < TICK_TIMES[t] <= last]
    before = [t for t, _, _ in learner.seen if TICK_TIMES[t] <= first - TICK]
    assert len(before) > 900, "learning happened before the joystick"
    assert during == [], f"ticks learned while the joystick won: {during[:5]}"
    assert core.counters.overridden_ticks > 0 and core.counters.override_steps == teleop.size


def test_a_dwell_decision_sums_its_own_ticks_rewards() -> None:
    """hold_ticks 4, rewards at 0.5x: each decision is 4 consecutive mixture ticks, R = sum gamma^j r_j."""
    arrivals, values = reward_arrivals(0.5, 7)
    expected = expected_rewards(arrivals, values, "mean")
    learner, core = run("mean", 0.5, 7, hold_ticks=4)
    allowed = mixture_ticks()
    assert len(learner.seen) > 0.2 * TICKS / 4  # measured: 2,382 decisions of 2,500, 8 cut
    for tick, reward, after in learner.seen:
        assert after == tick + 4 and set(range(tick, tick + 4)) <= allowed
        assert same(reward, sum(GAMMA**j * expected[tick + j] for j in range(4)))
    assert core.chain.cut > 0  # decisions cut by the joystick were dropped, not learned


@pytest.mark.parametrize("ratio", [3.0, 0.5])
def test_fifo_pairing_would_slip_at_other_rates(ratio: float) -> None:
    """The lock-step rule on the same message stream: the k-th reward taken as the k-th tick's."""
    seed = int(ratio * 10)
    arrivals, values = reward_arrivals(ratio, seed)
    expected = expected_rewards(arrivals, values, "mean")
    events = sorted([(t, 1, None) for t in TICK_TIMES[:-1]] + [(t, 0, v) for t, v in zip(arrivals, values,
                                                                                            strict=True)])
    for assembler in (TransitionAssembler(), TickWindowAssembler("mean")):
        transitions, tick = [], -1
        for _, is_tick, value in events:
            if is_tick:
                tick += 1
                transitions += assembler.on_state(np.array([float(tick)]), tick)
                assembler.on_selection(0, np.array([1.0, 0.0]))
            else:
                transitions += assembler.on_reward(float(value))
        wrong = sum(not same(t.reward, expected[t.tick]) for t in transitions)
        if isinstance(assembler, TickWindowAssembler):
            assert wrong == 0 and len(transitions) > 0.99 * TICKS
        else:
            assert wrong > 0.5 * len(transitions), (wrong, len(transitions))
            if ratio < 1:
                slip = max(abs(t.tick - int(t.reward)) for t in transitions)
                assert slip > 10, slip


def test_an_episode_end_closes_its_tick_and_its_reward_is_not_held_into_the_next() -> None:
    """done_t is any done in the window, whose reward stops at the done (-2 and -50, not the next episode's 0
    after it); the next episode's first tick without a reward holds that episode's 0, not this one's -50."""
    learner = RecordingLearner()
    core = MixerCore(["a", "b"], learner, command_timeout=1e9, lockstep=False, episodic=True)
    core.on_command("a", 1.0, 0.0)
    core.on_command("b", 2.0, 0.0)
    windows = [[(-1.0, False)], [(-2.0, False), (-50.0, True), (0.0, False)], [], [(-3.0, False)]]
    for tick, messages in enumerate(windows):
        core.on_timer(np.array([float(tick)]), tick * TICK)
        for reward, done in messages:
            core.on_reward(reward)
            core.on_done(done)
    core.on_timer(np.array([4.0]), 4 * TICK)
    assert [(t, r) for t, r, _ in learner.seen] == [(0, -1.0), (1, -26.0), (2, 0.0), (3, -3.0)]
    assert learner.dones == [False, True, False, False]
    assert core.assembler.rewards_after_done == 1 and core.assembler.ticks_without_reward == 1
    assert core.assembler.dropped == 0


def test_aggregation_changes_live_and_unknown_names_are_refused() -> None:
    learner = RecordingLearner()
    core = MixerCore(["a", "b"], learner, command_timeout=1e9, lockstep=False)
    core.on_command("a", 1.0, 0.0)
    core.on_timer(np.array([0.0]), 0.0)
    core.on_reward(-1.0)
    core.on_reward(-3.0)
    core.set_reward_aggregation("sum")
    core.on_timer(np.array([1.0]), TICK)
    assert learner.seen == [(0, -4.0, 1)]
    with pytest.raises(ValueError, match="reward_aggregation 'median' is not one of mean, sum, latest"):
        core.set_reward_aggregation("median")
    assert core.assembler.aggregation == "sum"
