"""The robot graph in one process: simulator, path followers at their own rate, a mixer on a timer.

A twin of what the ROS demo runs, with the same clocks on one sim-time axis (physics at 1/240 s):

- odometry (the pose followers read) and the tracking state are sampled every `state_period`
  physics steps (60 Hz by default), as diffdrive_sim publishes them;
- every follower computes its command every `controller_period` steps (30 Hz) from the latest
  odometry, and holds it (zero-order hold), unsynchronised with the mixer;
- the mixer ticks every `tick_period` steps (20 Hz): step(m) forwards controller m's latest
  command as cmd_vel, and the robot follows it until the next tick.

step(m) is one mixer tick, so this is a rollout.ControlledEnv: the state is the tracking state at
the tick (the mixer's zero-order hold of the latest state message), the reward is the mean of the
simulator's per-step rewards over the tick (the reward messages' mean, as reward_aggregation: mean
takes them), and a departure terminates the episode (the simulator has already put the robot back
at the start).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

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
    episodic = True

    def __init__(self, specs: Sequence[FollowerSpec], config: DiffDriveConfig | None = None,
                 rates: Rates | None = None) -> None:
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
            if result.departed:
                departed = True
                self._steps = 0
                self._fresh_start()
                break
            if self._steps % rates.state_period == 0:
                self._odometry = self.robot.pose()
                self._state = self.robot.tracking_state()
            if self._steps % rates.controller_period == 0:
                self._commands = [f.command(*self._odometry) for f in self.followers]
        reward = total / rates.tick_period
        return reward, self._state.copy(), departed, False

    def close(self) -> None:
        self.robot.close()
