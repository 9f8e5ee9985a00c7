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
  is told done, and truncated when the episode was cut without terminating, and sees the state the
  episode ended in as s' (a truncated episode's last state still has a value to bootstrap from). A
  step that is both terminated and truncated (gymnasium's TimeLimit sets both when the last allowed
  step also terminates) is a termination: nothing is bootstrapped from it.
- A continuing environment (episodic False: a queue network, the robot's twin) has no episodes to end:
  a step it flags terminated is an event it recovered from on its own (the robot left the track and
  was put back at the start). The event is logged as an ended episode, but the learner is not told
  done: it learns the run as the one trajectory it is, as the mixer beside a real robot does, and
  the state after the event is the next state of that step.
- on_episode(env, uniforms) runs after every reset, before the episode's first step (the paper
  runner's common random numbers rewind the arrivals and the stream there).

Controllers are drawn from learner.probabilities(s_t) (a contextual mixture depends on the state).
What is recorded: the mixture every `record_every` steps and at the end, the cost -r_t and the
controller of every step, the length and ending of every episode, and optionally theta after every
step. The mixture (Rollout.mixture names which) is, for a stationary learner, pi_theta =
softmax(learner.theta) at the checkpoint (SPGE's unperturbed mixture, not the perturbed one it rolls
out); for a contextual one, whose theta is Theta (M x d) flat and whose pi depends on the state, the
state-averaged mixture: the mean of pi_Theta(. | s_t) over the steps since the previous checkpoint
(at step 0, pi_Theta(. | s_0)).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from improper_ros.core.learner import Learner
from improper_ros.core.mixture import restricted_probabilities, sample, softmax

STATIONARY_MIXTURE = "stationary"  # pi_theta = softmax(theta) at each checkpoint
STATE_AVERAGED = "state-averaged"  # a contextual learner's mean pi_Theta(. | s_t) over the steps since the last one


def is_contextual(learner: Learner) -> bool:
    """True when the learner's pi depends on the state: its theta holds more weights than it has controllers."""
    return np.size(learner.theta) != np.size(learner.probabilities())


class ControlledEnv(Protocol):
    """An environment with its base controllers inside: step(m) applies controller m."""

    state_dim: int
    episodic: bool  # True: an episode ends on terminated or truncated, and reset() starts the next; False:
    # continuing, a terminated step marks an event the environment recovered from itself (see run_rollout)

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
    thetas: np.ndarray | None = None  # steps x M (M x d for a contextual learner), with record_thetas
    mixture: str = STATIONARY_MIXTURE  # what `probabilities` holds: STATIONARY_MIXTURE or STATE_AVERAGED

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
    contextual = is_contextual(learner)
    lengths: list[int] = []
    ended: list[bool] = []
    restarted = 0
    # bound once: this loop is the hot path of every in-process experiment
    observe, probabilities, step, draw = learner.observe, learner.probabilities, env.step, uniforms.next
    restart_probability = learner.restart_probability if restarts is not None else None
    episodic = env.episodic
    state = env.reset()
    if on_episode is not None:
        on_episode(env, uniforms)
    checkpoints = [0]
    history = [probabilities(state).copy() if contextual else softmax(learner.theta)]
    window = np.zeros_like(history[0])  # contextual: the sum of pi_Theta(. | s_t) since the last checkpoint
    episode_steps = 0
    t = 0
    while t < limit and len(lengths) < episode_limit:
        p_restart = restart_probability() if restart_probability is not None else 0.0
        probs = probabilities(state)
        if contextual:
            window += probs
        if restrict_to is not None:
            probs = restricted_probabilities(probs, restrict_to)
        m = sample(probs, draw())
        reward, next_state, terminated, truncated = step(m)
        done = terminated or truncated
        restart = not done and p_restart > 0.0 and (p_restart >= 1.0 or restarts.random() < p_restart)
        if restart:
            next_state = env.reset()  # s' ~ rho
            restarted += 1
        if not episodic:  # a continuing run goes on through whatever the environment recovered from
            observe(state, m, reward, next_state, probs)
        elif truncated and not terminated:
            observe(state, m, reward, next_state, probs, done, truncated=True)
        else:  # termination wins over a cut on the same step (gymnasium's TimeLimit can set both): s' has no value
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
            if episodic:
                next_state = env.reset()
        state = next_state
        if (done and episodic) or restart:
            uniforms.align()
            if on_episode is not None:
                on_episode(env, uniforms)
        if t % record_every == 0:
            checkpoints.append(t)
            history.append(window / record_every if contextual else softmax(learner.theta))
            window = np.zeros_like(window)
            if progress is not None:
                progress(record_every)
    if t % record_every:
        checkpoints.append(t)  # the run's end is always a checkpoint
        history.append(window / (t % record_every) if contextual else softmax(learner.theta))
        if progress is not None:
            progress(t % record_every)
    return Rollout(
        steps=checkpoints, probabilities=np.asarray(history), costs=np.asarray(costs, dtype=float),
        selected=np.asarray(selected, dtype=np.int64), episode_lengths=lengths, terminated=ended,
        restarts=restarted, thetas=None if thetas is None else np.asarray(thetas).reshape(t, -1),
        mixture=STATE_AVERAGED if contextual else STATIONARY_MIXTURE,
    )
