"""The robot graph in one process: simulator, path followers at their own rate, a mixer on a timer.

A twin of what the ROS demo runs, with the same clocks on one sim-time axis (physics at 1/240 s):

- odometry (the pose followers read) and the tracking state are sampled every `state_period`
  physics steps (60 Hz by default), as diffdrive_sim publishes them;
- every follower computes its command every `controller_period` steps (30 Hz) from the latest
  odometry, and holds it (zero-order hold), unsynchronised with the mixer;
- the mixer ticks every `tick_period` steps (20 Hz) and chooses controller m for the tick, as the
  mixer node does with `forwarding: on_arrival` (core/mixer_core.py): step(m) forwards m's latest
  command at the tick (a no-op when m already drives), then each new command of m as the follower
  computes it, at the follower's own rate, until the next tick. With `forwarding="per_tick"`
  (sample-and-hold) m's latest command at the tick drives the whole tick.

step(m) is one mixer tick, so this is a rollout.ControlledEnv: the state is the tracking state at
the tick (the mixer's zero-order hold of the latest state message), the reward is the mean of the
simulator's per-step rewards over the tick (the reward messages' mean, as reward_aggregation: mean
takes them). The run is continuing (episodic False), as the robot's is: a departure (or the end of
an open course) is flagged terminated and logged as an episode's end, but the simulator has already
put the robot back at the start and the run goes on from there; the learner learns it as one
trajectory (core.rollout.run_rollout), as the mixer does without a done_topic.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from improper_ros.core.mixer_core import check_forwarding
from improper_ros.envs.diffdrive import DiffDriveConfig, DiffDriveEnv
from improper_ros.policies.path_followers import FollowerSpec


@dataclass(frozen=True)
class Rates:
    """Periods in physics steps of 1/240 s: 60 Hz odometry, 30 Hz controllers, 20 Hz mixer ticks."""

    state_period: int = 4
    controller_period: int = 8
    tick_period: int = 12


class MixedFollowersEnv:
    state_dim = 5
    episodic = False

    def __init__(self, specs: Sequence[FollowerSpec], config: DiffDriveConfig | None = None,
                 rates: Rates | None = None, forwarding: str = "on_arrival") -> None:
        self.forwarding = check_forwarding(forwarding)
        self.robot = DiffDriveEnv(config)
        self.rates = rates or Rates()
        self.specs = list(specs)
        self.followers = [spec.build(self.robot.course) for spec in self.specs]
        self.trace: list[tuple[float, float, float, int]] | None = None  # (t, x, y, m) per tick, if set
        self._steps = 0
        self._fresh_start()

    def _fresh_start(self) -> None:
        for follower in self.followers:
            follower.index = None
        self._odometry = self.robot.pose()
        self._state = self.robot.tracking_state()
        self._commands = [f.command(*self._odometry) for f in self.followers]

    @property
    def tick_seconds(self) -> float:
        """Sim seconds per mixer tick: the robot is a system sampled in time (core.time_scale)."""
        return self.rates.tick_period * self.robot.config.physics_dt

    def reset(self) -> np.ndarray:
        return self._state.copy()

    def step(self, controller: int) -> tuple[float, np.ndarray, bool, bool]:
        self.robot.set_command(*self._commands[controller])
        if self.trace is not None:
            x, y, _ = self.robot.pose()
            self.trace.append((self.robot.time, x, y, controller))
        rates, total, departed = self.rates, 0.0, False
        for _ in range(rates.tick_period):
            result = self.robot.step()
            total += result.reward
            self._steps += 1
            if result.departed or result.reached_end:
                departed = True
                self._steps = 0
                self._fresh_start()
                break
            if self._steps % rates.state_period == 0:
                self._odometry = self.robot.pose()
                self._state = self.robot.tracking_state()
            if self._steps % rates.controller_period == 0:
                self._commands = [f.command(*self._odometry) for f in self.followers]
                if self.forwarding == "on_arrival":
                    self.robot.set_command(*self._commands[controller])
        reward = total / rates.tick_period
        return reward, self._state.copy(), departed, False

    def close(self) -> None:
        self.robot.close()
