"""The one in-process loop: sample m_t ~ pi_t, apply K_{m_t}, feed (s, m, r, s') to the learner.

Every in-process experiment (the queue experiment, the paper's cases, the cartpole table and the
ROS demo's in-process twin) runs through run_rollout, so they differ only in their environment,
their learner and these options:

- Controller draws come from a UniformStream (one uniform per step through mixture.sample), so a
  run is a function of its seeds. With `block` set, every episode starts at the next multiple of
  `block` in the stream: each SPGE rollout then owns its block of draws, which lets a vectorised
  simulation of all rollouts at once (experiments.paper.batched) consume exactly the same numbers.
- Restarts: with `restarts` (a generator) the driver honours learner.restart_probability(), the
  probability that the coming transition's next state is drawn from rho: the environment is reset
  after the step and the learner sees the reset state as s' (ACIL's P_bar, SPGE's s_0 ~ mu per
  rollout). Without it (the ROS twin, a continuing system) restarts are ignored.
- Episodic environments reset when an episode ends (done = terminated or truncated); the learner
  is told both done and truncated, and sees the state the episode ended in as s' (a truncated
  episode's last state still has a value to bootstrap from).
- on_episode(env, uniforms) runs after every reset, before the episode's first step (the paper
  runner's common random numbers rewind the arrivals and the stream there).

Controllers are drawn from learner.probabilities(s_t) (a contextual mixture depends on the state).
What is recorded: pi_theta = softmax(learner.theta) every `record_every` steps and at the end (SPGE's unperturbed
mixture, not the perturbed one it rolls out), the cost -r_t and the controller of every step, the
length and ending of every episode, and optionally theta after every step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from improper_ros.core.learner import Learner
from improper_ros.core.mixture import restricted_probabilities, sample, softmax


class ControlledEnv(Protocol):
    """An environment with its base controllers inside: step(m) applies controller m."""

    state_dim: int
    episodic: bool  # True: an episode ends on terminated or truncated, and reset() starts the next

    def reset(self) -> Any:
        """s_0 ~ rho (empty queues, s_1 of the chain, the episode's seeded cartpole start)."""

    def step(self, controller: int) -> tuple[float, Any, bool, bool]:
        """(reward, next state, terminated, truncated) after one step of controller `controller`."""


class UniformStream:
    """U(0, 1) draws of one seeded generator, drawn in blocks; position can be read and set."""

    _CHUNK = 65_536

    def __init__(self, seed: int, block: int | None = None) -> None:
        self._rng = np.random.default_rng(seed)
        self.block = block
        self._values = np.empty(0)
        self._start = 0  # stream index of _values[0]
        self.position = 0

    def next(self) -> float:
        i = self.position - self._start
        if not 0 <= i < len(self._values):
            self._fill()
            i = self.position - self._start
        self.position += 1
        return float(self._values[i])

    def align(self) -> None:
        """Skip to the next multiple of `block` (no-op without a block, or when already there)."""
        if self.block:
            self.position = -(-self.position // self.block) * self.block

    def _fill(self) -> None:
        # the previous chunk is kept, so a rewind (common random numbers) of up to a chunk still works;
        # drawing on from where the generator is gives the same stream whatever the chunking
        if self.position < self._start:
            raise ValueError(f"cannot rewind the stream by more than {self._CHUNK} draws")
        while self.position >= self._start + len(self._values):
            keep = self._values[-self._CHUNK:]
            self._start += len(self._values) - len(keep)
            self._values = np.concatenate([keep, self._rng.random(self._CHUNK)])


@dataclass
class Rollout:
    steps: list[int]  # the checkpoints (steps done)
    probabilities: np.ndarray  # checkpoints x M: pi_theta at each
    costs: np.ndarray  # -r_t of every step
    selected: np.ndarray  # m_t of every step
    episode_lengths: list[int] = field(default_factory=list)  # of the episodes that ended
    terminated: list[bool] = field(default_factory=list)  # per ended episode: terminated (e.g. fell)
    restarts: int = 0  # transitions whose s' was drawn from rho
    thetas: np.ndarray | None = None  # steps x M, with record_thetas

    @property
    def episodes(self) -> int:
        return len(self.episode_lengths)


def run_rollout(
    env: ControlledEnv,
    learner: Learner,
    uniforms: UniformStream,
    steps: int | None = None,
    episodes: int | None = None,
    restarts: np.random.Generator | None = None,
    record_every: int = 100,
    on_episode: Callable[[ControlledEnv, UniformStream], None] | None = None,
    progress: Callable[[int], None] | None = None,
    record_thetas: bool = False,
    restrict_to: np.ndarray | None = None,
) -> Rollout:
    """Run `steps` steps, or until `episodes` episodes have ended (whichever is given, or both).

    restrict_to: sample from pi renormalised over these controllers (mixture.restricted_probabilities,
    as the mixer does over the fresh ones), also when all are, so a twin of the ROS graph is bit-exact.
    """
    if steps is None and episodes is None:
        raise ValueError("give steps, episodes or both")
    limit = steps if steps is not None else np.iinfo(np.int64).max
    episode_limit = episodes if episodes is not None else np.iinfo(np.int64).max
    costs: list[float] = []
    selected: list[int] = []
    thetas: list[np.ndarray] | None = [] if record_thetas else None
    checkpoints, history = [0], [softmax(learner.theta)]
    lengths: list[int] = []
    ended: list[bool] = []
    restarted = 0
    # bound once: this loop is the hot path of every in-process experiment
    observe, probabilities, step, draw = learner.observe, learner.probabilities, env.step, uniforms.next
    restart_probability = learner.restart_probability if restarts is not None else None
    state = env.reset()
    if on_episode is not None:
        on_episode(env, uniforms)
    episode_steps = 0
    t = 0
    while t < limit and len(lengths) < episode_limit:
        p_restart = restart_probability() if restart_probability is not None else 0.0
        probs = probabilities(state)
        if restrict_to is not None:
            probs = restricted_probabilities(probs, restrict_to)
        m = sample(probs, draw())
        reward, next_state, terminated, truncated = step(m)
        done = terminated or truncated
        restart = not done and p_restart > 0.0 and (p_restart >= 1.0 or restarts.random() < p_restart)
        if restart:
            next_state = env.reset()  # s' ~ rho
            restarted += 1
        if truncated:
            observe(state, m, reward, next_state, probs, done, truncated=True)
        else:  # a learner written before `truncated` keeps working wherever nothing is cut
            observe(state, m, reward, next_state, probs, done)
        costs.append(-reward)
        selected.append(m)
        if thetas is not None:
            thetas.append(learner.theta)
        t += 1
        episode_steps += 1
        if done:
            lengths.append(episode_steps)
            ended.append(bool(terminated))
            episode_steps = 0
            if env.episodic:
                next_state = env.reset()
        state = next_state
        if (done and env.episodic) or restart:
            uniforms.align()
            if on_episode is not None:
                on_episode(env, uniforms)
        if t % record_every == 0:
            checkpoints.append(t)
            history.append(softmax(learner.theta))
            if progress is not None:
                progress(record_every)
    if t % record_every:
        checkpoints.append(t)  # the run's end is always a checkpoint
        history.append(softmax(learner.theta))
        if progress is not None:
            progress(t % record_every)
    return Rollout(
        steps=checkpoints, probabilities=np.asarray(history), costs=np.asarray(costs, dtype=float),
        selected=np.asarray(selected, dtype=np.int64), episode_lengths=lengths, terminated=ended,
        restarts=restarted, thetas=None if thetas is None else np.asarray(thetas).reshape(t, -1),
    )
