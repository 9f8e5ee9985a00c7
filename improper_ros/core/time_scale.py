"""The `auto` rule: which learner a task gets, picked by the time scale its steps are on.

A task is one of three kinds, told apart by two facts the caller knows (learn_mixture reads them
off the environment, the mixer off its parameters):

- episodic (the environment ends episodes: a gymnasium task, the chain, the cartpole; the mixer
  has a done_topic): the value is an episode's return, which no single step's reward shows
  (discounted by the task's `discount` when its value is: the chain's V(s_1)).
  -> blocks over whole episodes (EPISODES), each sign of a perturbation held for an episode.
- sampled in time (each tick is tick_seconds of a physical system that moves on its own clock: a
  robot on a timer; an environment with a `tick_seconds` attribute, the robot's twin): a tick is a
  sample, not a decision of the system, and its effects play out over seconds.
  -> blocks over ticks (TICKS), with turns of TURN_SECONDS and SETTLE_SECONDS not scored, in ticks.
- stepped (a continuing system whose every step is its own: a queue network's slot, lock-step).
  -> nac (the robust variant) with STEPPED's one change: its critic values the next state, and a
  step's effect shows there; the Kesten gains are kept at least 0.05 (robust: 0.005), since at 0.005
  they froze theta before the path graph's narrow stable region in 2 of 4 seeds from a far start.

bench/gradient_check.py and bench/robot_learner.py measure the robot's choice. A caller can always name an
algorithm instead; `auto` only fills in what the caller did not set.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

TURN_SECONDS = 15.0  # a sign of the perturbation is held this long on a sampled-time task
SETTLE_SECONDS = 3.0  # and its first seconds, the previous turn's state settling, are not scored
EPISODES: dict[str, Any] = {  # blocks over whole episodes
    "blocks_unit": "episodes", "blocks_turn_episodes": 1, "blocks_turns": 2, "blocks_perturbation": 1.0,
    "blocks_step_size": 0.3, "blocks_step_decay": 20.0, "blocks_average_weight": 0.05,
}
TICKS: dict[str, Any] = {"blocks_unit": "ticks", "blocks_turns": 2, "blocks_perturbation": 0.5,
                         "blocks_step_size": 0.3}
STEPPED: dict[str, Any] = {"min_gain": 0.05}  # nac robust's, but this


@dataclass(frozen=True)
class TimeScale:
    """What the rule reads: does the task end episodes, and how long is a tick (None: a step of its own)."""

    episodic: bool
    tick_seconds: float | None = None
    discount: float = 1.0  # of an episodic task's value (the chain's V(s_1): 0.9); 1: the return

    def __post_init__(self) -> None:
        if self.tick_seconds is not None and not self.tick_seconds > 0:
            raise ValueError(f"tick_seconds must be positive, got {self.tick_seconds!r}")


def pick(time_scale: TimeScale) -> tuple[str, dict[str, Any]]:
    """(algorithm, its settings) of the rule for a task on `time_scale`."""
    if time_scale.episodic:
        return "blocks", {**EPISODES, "blocks_discount": time_scale.discount}
    if time_scale.tick_seconds is not None:
        ticks = {"blocks_turn": max(2, round(TURN_SECONDS / time_scale.tick_seconds)),
                 "blocks_settle": max(1, round(SETTLE_SECONDS / time_scale.tick_seconds))}
        return "blocks", {**TICKS, **ticks}
    return "nac", dict(STEPPED)


def time_scale_of(env: Any) -> TimeScale:
    """A ControlledEnv's (or gymnasium-style env's) time scale: its `episodic`, `tick_seconds` and `discount`
    attributes (absent: episodic, stepped, undiscounted)."""
    return TimeScale(bool(getattr(env, "episodic", True)), getattr(env, "tick_seconds", None),
                     float(getattr(env, "discount", 1.0)))
