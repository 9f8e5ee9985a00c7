"""Load the mixer's topics from a bag into numpy arrays, one pass, only the topics needed.

Topic conventions (defaults of the mixer and the simulators): ``mixer/probabilities``
(Float64MultiArray, ``layout.dim[0].label`` = comma-joined controller names: the probabilities
each tick was sampled with, perturbed by SPGE and restricted to the fresh controllers; the
off-policy estimators need exactly these), ``mixer/learning`` (Float64MultiArray labelled
``theta_<name>,...``: the learned mixture pi_theta_t = softmax(theta_t) of every tick, unperturbed
and unrestricted), ``mixer/selected`` (Int32), ``reward`` (Float64), ``state`` (JointState: names and positions,
or a Float64MultiArray labelled in ``layout.dim[0].label`` as the robot's) and
``/diagnostics``. A topic matches with or without a leading '/' and under any
namespace prefix ('/robot1/mixer/selected'); with several matches the
shortest name wins, or pass ``namespace`` to pick one.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from improper_ros.bag.errors import BagError
from improper_ros.bag.layout import resolve_bag
from improper_ros.bag.reader import bag_info, read_messages, read_raw

PROBABILITIES, LEARNING, SELECTED, REWARD, STATE, DIAGNOSTICS = (
    "mixer/probabilities",
    "mixer/learning",
    "mixer/selected",
    "reward",
    "state",
    "diagnostics",
)
THETA = "theta_"  # mixer/learning's label prefix of a controller's weight
QUEUE_NAME = re.compile(r"q\d+$")


@dataclass
class RunData:
    """What one recorded run holds, as arrays indexed by message order."""

    controllers: list[str] = field(default_factory=list)
    probabilities: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # sampled with, per tick
    learned: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # softmax(theta_t), per tick
    selected: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    rewards: np.ndarray = field(default_factory=lambda: np.zeros(0))
    state_names: list[str] = field(default_factory=list)
    state_positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    diagnostics: list[dict[str, str]] = field(default_factory=list)  # name, hardware_id, message and values
    topics: dict[str, str] = field(default_factory=dict)
    message_counts: dict[str, int] = field(default_factory=dict)  # every topic's, from the bag's content
    damage: str | None = None

    @property
    def is_queue_state(self) -> bool:
        return bool(self.state_names) and all(QUEUE_NAME.match(n) for n in self.state_names)

    @property
    def is_cartpole_state(self) -> bool:
        return self.state_names[:2] == ["x", "theta"]


def match_topics(available: list[str], namespace: str | None = None) -> dict[str, str]:
    """Map each convention (``reward``, ``mixer/selected``...) to the bag topic that carries it."""
    chosen = {}
    for suffix in (PROBABILITIES, LEARNING, SELECTED, REWARD, STATE, DIAGNOSTICS):
        if namespace is not None and suffix != DIAGNOSTICS:
            wanted = "/" + "/".join(p for p in (namespace.strip("/"), suffix) if p)
            candidates = [t for t in available if "/" + t.lstrip("/") == wanted]
        else:
            candidates = [t for t in available if t.lstrip("/") == suffix or t.endswith("/" + suffix)]
        if candidates:
            chosen[suffix] = min(candidates, key=len)
    return chosen


def _rows(rows: list[np.ndarray], width: int) -> np.ndarray:
    """Stack rows; rows of another width (controller set changed) become NaN."""
    table = np.full((len(rows), width), np.nan)
    for index, row in enumerate(rows):
        if len(row) == width:
            table[index] = row
    return table


def thetas_of(message) -> np.ndarray:
    """theta_t of one mixer/learning message (its theta_<name> entries, in the controllers' order)."""
    labels = message.layout.dim[0].label.split(",") if message.layout.dim else []
    values = np.asarray(message.data, dtype=float)
    return np.array([v for label, v in zip(labels, values, strict=False) if label.startswith(THETA)])


def _state_of(message) -> tuple[list[str], np.ndarray] | None:
    """(names, values) of a state message: a JointState's names and positions, or a Float64MultiArray's
    labels (layout.dim[0]) and data; None for another type."""
    if hasattr(message, "position"):
        return list(message.name), np.asarray(message.position, dtype=float)
    if hasattr(message, "data") and hasattr(message, "layout"):
        labels = message.layout.dim[0].label.split(",") if message.layout.dim else []
        return labels, np.asarray(message.data, dtype=float)
    return None


def softmax_rows(thetas: np.ndarray) -> np.ndarray:
    """pi_theta = softmax(theta) of every row (NaN rows stay NaN)."""
    if thetas.size == 0:
        return thetas
    z = np.exp(thetas - np.max(thetas, axis=1, keepdims=True))  # shifted: large weights cannot overflow
    return z / z.sum(axis=1, keepdims=True)


def _salvaged_topics(bag: Path | str) -> list[str]:
    topics: set[str] = set()
    try:
        for raw in read_raw(bag):
            topics.add(raw.topic)
    except BagError:
        pass  # the damage itself is reported by load_run
    return sorted(topics)


def load_run(bag: Path | str, namespace: str | None = None, progress: bool = True) -> RunData:
    """Read the mixer topics of ``bag``; a damaged bag gives what was salvaged plus ``damage``."""
    resolve_bag(bag)  # BagError: a bag that cannot be opened at all (no files, bad metadata.yaml) is no run
    run = RunData()
    try:
        info = bag_info(bag)
        total = info["message_count"]
        available = list(info["topics"])
        run.message_counts = {name: entry["count"] for name, entry in info["topics"].items()}
    except BagError as error:
        run.damage = str(error)
        total, available = error.salvaged, []
    if not available:  # damaged bag: learn its topics from what is readable
        available = _salvaged_topics(bag)
    run.topics = match_topics(available, namespace)
    by_topic = {topic: role for role, topic in run.topics.items()}
    probabilities: list[np.ndarray] = []
    thetas: list[np.ndarray] = []
    selected: list[int] = []
    rewards: list[float] = []
    positions: list[np.ndarray] = []
    label = ""
    messages = read_messages(bag, by_topic)
    try:
        for message in tqdm(messages, total=total, unit="msg", disable=not progress, leave=False):
            role, data = by_topic[message.topic], message.message
            if role == PROBABILITIES:
                probabilities.append(np.asarray(data.data, dtype=float))
                if data.layout.dim:
                    label = data.layout.dim[0].label
            elif role == LEARNING:
                thetas.append(thetas_of(data))
            elif role == SELECTED:
                selected.append(int(data.data))
            elif role == REWARD:
                rewards.append(float(data.data))
            elif role == STATE:
                state = _state_of(data)
                if state is None:
                    continue
                if not run.state_names:
                    run.state_names = state[0]
                positions.append(state[1])
            else:
                for status in data.status:
                    entry = {"name": status.name, "hardware_id": status.hardware_id, "message": status.message}
                    entry.update({kv.key: kv.value for kv in status.values})
                    run.diagnostics.append(entry)
    except BagError as error:
        run.damage = str(error)
    width = len(probabilities[-1]) if probabilities else 0
    run.controllers = label.split(",") if label else [f"controller{i}" for i in range(width)]
    run.probabilities = _rows(probabilities, width)
    run.learned = softmax_rows(_rows(thetas, width))
    run.selected = np.asarray(selected, dtype=int)
    run.rewards = np.asarray(rewards, dtype=float)
    run.state_positions = _rows(positions, len(run.state_names))
    return run
