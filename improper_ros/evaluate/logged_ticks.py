"""A recorded mixer run as one row per decided tick, checked before anything is learned from it.

Per tick t: the probabilities pi_used,t the controller was drawn from (`mixer/probabilities`), the
index m_t (`mixer/selected`), the state s_t the tick decided on and the reward r_t that followed.
The mixer publishes mixer/selected and mixer/probabilities once per decided tick; how rewards and
states meet ticks depends on the tick mode, read off the counts:

- lock-step (as many rewards as ticks, within one): the k-th reward and the k-th state are tick
  k's, by position (the mixer pairs rewards first-in first-out, one per step);
- timer (more rewards than ticks): tick t's reward is the mean of the rewards the bag received
  between tick t's selection and tick t + 1's (the mixer's reward_aggregation: mean, on the
  recorder's clock instead of the mixer's; a tick without one takes the latest before it), and
  its state the latest received before its selection.

A run recorded without mixer/probabilities (a fixed mixture, `ros2 bag record` of mixer/selected
only) can be read with `logging_mixture`, the probabilities the run sampled from, taken as used on
every tick (no controller stale). Refused, each with one line (LogError): a damaged or truncated
bag, no probabilities, rows that are not probabilities, a selection the logged probabilities gave
no chance, non-finite rewards or states, and topics whose counts do not fit one another.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from improper_ros.bag.errors import BagError
from improper_ros.bag.layout import resolve_bag
from improper_ros.bag.reader import bag_info, read_messages
from improper_ros.evaluate.run_data import PROBABILITIES, REWARD, SELECTED, STATE, match_topics

LOCK_STEP, TICK_WINDOW = "lock-step, by position", "timer, by tick window"


class LogError(ValueError):
    """A log that cannot support learning from it; str() is the one line to print."""


@dataclass
class LoggedTicks:
    source: str
    controllers: list[str]
    probabilities: np.ndarray  # T x M, what each tick's controller was drawn from
    selected: np.ndarray  # T
    rewards: np.ndarray  # T, the reward that followed each tick's decision
    states: np.ndarray  # T x d, the state each tick decided on
    alignment: str  # LOCK_STEP or TICK_WINDOW
    from_logging_mixture: bool = False  # probabilities given by the caller, not logged

    def __len__(self) -> int:
        return len(self.selected)


def _state_values(message: object) -> np.ndarray | None:
    if hasattr(message, "position"):
        return np.asarray(message.position, dtype=float)
    if hasattr(message, "data") and hasattr(message, "layout"):
        return np.asarray(message.data, dtype=float)
    return None


def _read(bag: Path | str, topics: dict[str, str], progress: bool) -> tuple[dict[str, list], dict[str, list], str]:
    """Values and receive times per role, and the controllers' label of mixer/probabilities."""
    roles = {topic: role for role, topic in topics.items()}
    values: dict[str, list] = {role: [] for role in topics}
    times: dict[str, list] = {role: [] for role in topics}
    label = ""
    try:
        total = bag_info(bag)["message_count"]
        for message in tqdm(read_messages(bag, roles), total=total, unit="msg", disable=not progress, leave=False,
                            desc=Path(bag).name):
            role, data = roles[message.topic], message.message
            if role == PROBABILITIES:
                values[role].append(np.asarray(data.data, dtype=float))
                label = label or (data.layout.dim[0].label if data.layout.dim else "")
            elif role == SELECTED:
                values[role].append(int(data.data))
            elif role == REWARD:
                values[role].append(float(data.data))
            else:
                state = _state_values(data)
                if state is None:
                    raise LogError(f"{bag}: the state topic {topics[STATE]} is a {message.msgtype}, not a JointState "
                                   "or a Float64MultiArray")
                values[role].append(state)
            times[role].append(message.timestamp_ns)
    except BagError as error:
        raise LogError(f"{bag} is damaged or truncated ({error.problem}): refusing to learn from part of a run") \
            from None
    return values, times, label


def _rows(rows: list[np.ndarray], what: str, bag: Path | str) -> np.ndarray:
    sizes = {len(row) for row in rows}
    if len(sizes) != 1:
        raise LogError(f"{bag}: {what} rows have sizes {sorted(sizes)}: the controller set or state changed mid-run")
    table = np.array(rows, dtype=float)
    if not np.all(np.isfinite(table)):
        first = int(np.argwhere(~np.isfinite(table))[0, 0])
        raise LogError(f"{bag}: {what} holds non-finite values (first at row {first})")
    return table


def _check_probabilities(probabilities: np.ndarray, selected: np.ndarray, bag: Path | str) -> None:
    bad = np.flatnonzero((probabilities < 0).any(axis=1) | (np.abs(probabilities.sum(axis=1) - 1.0) > 1e-6))
    if bad.size:
        raise LogError(f"{bag}: mixer/probabilities row {bad[0]} is not a probability vector "
                       f"({probabilities[bad[0]].tolist()})")
    if selected.min() < 0 or selected.max() >= probabilities.shape[1]:
        raise LogError(f"{bag}: mixer/selected names controller {int(selected.max())} of {probabilities.shape[1]}")
    chosen = probabilities[np.arange(len(selected)), selected]
    zero = np.flatnonzero(chosen <= 0.0)
    if zero.size:
        raise LogError(f"{bag}: tick {zero[0]} selected controller {selected[zero[0]]}, which its logged "
                       "probabilities gave no chance: these are not the probabilities it was drawn from")


def _window_means(tick_times: np.ndarray, reward_times: np.ndarray, rewards: np.ndarray) -> np.ndarray:
    """Mean of the rewards received in [tick t, tick t+1) per tick; a tick without one takes the latest before."""
    bins = np.searchsorted(tick_times, reward_times, side="right") - 1  # the tick each reward fell in (-1: before)
    inside = bins >= 0
    sums = np.bincount(bins[inside], weights=rewards[inside], minlength=len(tick_times))
    counts = np.bincount(bins[inside], minlength=len(tick_times))
    means = np.full(len(tick_times), np.nan)
    means[counts > 0] = sums[counts > 0] / counts[counts > 0]
    for t in np.flatnonzero(counts == 0):
        earlier = np.flatnonzero(reward_times < tick_times[t])
        means[t] = rewards[earlier[-1]] if earlier.size else np.nan
    return means


def load_logged_ticks(bag: Path | str, namespace: str | None = None, logging_mixture: Sequence[float] | None = None,
                      progress: bool = True) -> LoggedTicks:
    """Read and check one bag; LogError (one line) if it cannot support learning."""
    try:
        resolve_bag(bag)
        available = list(bag_info(bag)["topics"])
    except BagError as error:
        raise LogError(f"{bag} cannot be read ({error.problem})") from None
    topics = {role: topic for role, topic in match_topics(available, namespace).items()
              if role in (PROBABILITIES, SELECTED, REWARD, STATE)}
    missing = [role for role in (SELECTED, REWARD, STATE) if role not in topics]
    if PROBABILITIES not in topics and logging_mixture is None:
        raise LogError(f"{bag} has no mixer/probabilities: without the probabilities each tick was drawn from there "
                       "is nothing to weight by (give the run's fixed mixture with --logging-mixture if it had one)")
    if missing:
        raise LogError(f"{bag} has no {', '.join(missing)} topic: learning needs the mixer's selections, the rewards "
                       "and the states")
    values, times, label = _read(bag, topics, progress)
    selected = np.asarray(values[SELECTED], dtype=int)
    ticks = len(selected)
    if ticks < 2:
        raise LogError(f"{bag} holds {ticks} decided tick(s)")
    if logging_mixture is not None and PROBABILITIES not in topics:
        mixture = np.asarray(logging_mixture, dtype=float)
        probabilities = np.tile(mixture, (ticks, 1))
        label = ""
    else:
        probabilities = _rows(values[PROBABILITIES], "mixer/probabilities", bag)
        if len(probabilities) != ticks:
            raise LogError(f"{bag}: {len(probabilities)} mixer/probabilities but {ticks} mixer/selected messages: "
                           "every decided tick publishes both")
    _check_probabilities(probabilities, selected, bag)
    rewards = np.asarray(values[REWARD], dtype=float)
    if not np.all(np.isfinite(rewards)):
        raise LogError(f"{bag}: reward holds non-finite values")
    states = _rows(values[STATE], "state", bag)
    tick_times = np.asarray(times[SELECTED])
    if abs(len(rewards) - ticks) <= 1 and abs(len(states) - ticks) <= 1:
        alignment = LOCK_STEP
        ticks = min(ticks, len(rewards), len(states))  # the last tick's reward may not have come
        rewards, states = rewards[:ticks], states[:ticks]
    elif len(rewards) > ticks:
        alignment = TICK_WINDOW
        rewards = _window_means(tick_times, np.asarray(times[REWARD]), rewards)
        state_of = np.searchsorted(np.asarray(times[STATE]), tick_times, side="right") - 1
        known = (state_of >= 0) & np.isfinite(rewards)
        first = int(np.argmax(known))
        if not known[first:].all():
            raise LogError(f"{bag}: ticks after the first state lack a reward or a state")
        ticks_kept = slice(first, None)
        rewards, states = rewards[ticks_kept], states[state_of[ticks_kept]]
        selected, probabilities = selected[ticks_kept], probabilities[ticks_kept]
        ticks = len(selected)
    else:
        raise LogError(f"{bag}: {len(rewards)} rewards and {len(states)} states for {ticks} ticks: neither lock-step "
                       "(one each per tick) nor a timer (rewards at least as often as ticks)")
    width = probabilities.shape[1]
    controllers = label.split(",") if label else [f"controller{i}" for i in range(width)]
    if len(controllers) != width:
        raise LogError(f"{bag}: mixer/probabilities is labelled {controllers} but holds {width} values")
    return LoggedTicks(str(bag), controllers, probabilities[:ticks], selected[:ticks], rewards, states, alignment,
                       from_logging_mixture=PROBABILITIES not in topics)
