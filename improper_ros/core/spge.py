"""SPGE: Softmax PG with Gradient Estimation (appendix, 'Simulation Details').

Symbols: theta (mixture weights), pi_theta = softmax(theta), eta learning rate,
alpha perturbation radius, u^i ~ Unif(S^{M-1}) a random direction per run,
theta_alpha = theta + alpha u^i, #runs directions per gradient estimate,
#rollouts trajectories per direction, lt the last step index of a rollout
(rewards r_0 .. r_lt, so lt + 1 of them), gamma discount, mr(i) the mean
discounted return of run i. GradEst returns

    GradValue = (1/#runs) sum_i mr(i) u^i M / alpha,

an unbiased estimate of the gradient of the alpha-ball smoothing of V(theta)
(for a quadratic V, of the gradient itself), and SPGE steps
theta <- theta + eta * GradValue, optionally rescaled to norm
gradient_norm (the paper's 10 / ||GradValue|| for the cartpole).

Here the loop is an online state machine fed one transition at a time:
probabilities() is pi_alpha of the current run, a rollout ends when observe()
gets a termination (done and not truncated: the return after it is 0) or after
lt + 1 rewards, and the update happens after
#runs x #rollouts rollouts. GradEst draws every rollout from s_0 ~ mu, so
restart_probability() is 1 for the last step of a rollout: a driver that can
reset its simulator does so after that step; a continuing caller (the ROS
graph) ignores it and the next rollout starts where the last one stopped.
A truncation (an episode cut by a time limit) does not end the rollout: the
state it left still has a value, so the return goes on counting up to lt + 1
rewards from the state the driver continues from.

`antithetic=True` (off in the paper) pairs every direction u with -u and uses
(mr(+u) - mr(-u)) u M / (2 alpha): still unbiased for a quadratic, with the
return's common part cancelled, so far fewer rollouts are needed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from improper_ros.core.checkpoint_schema import check_spge_state
from improper_ros.core.learner import WithoutCritic
from improper_ros.core.mixture import softmax

# the norm the paper rescales GradValue to in its cartpole runs (10 / ||GradValue||)
PAPER_CARTPOLE_GRADIENT_NORM = 10.0


@dataclass
class SPGEConfig:
    """Defaults are the paper's cartpole/queue settings; see `fast()` for quicker ones."""

    learning_rate: float = 1e-4  # eta
    runs: int = 10  # #runs
    rollouts: int = 10  # #rollouts
    rollout_length: int = 30  # lt
    discount: float = 0.9  # gamma
    perturbation: float | None = None  # alpha; None means 1 / sqrt(#runs)
    gradient_norm: float | None = None  # rescale GradValue to this norm (paper: 10)
    antithetic: bool = False
    theta_init: list[float] | None = None  # None: the paper's theta^1_m = 1

    @classmethod
    def fast(cls, **overrides: Any) -> SPGEConfig:
        """Settings that learn the cartpole mixture in about 1e5 steps.

        Longer, less discounted rollouts (lt 200, gamma 0.99) so a return sees a
        fall that the paper's 30-step, gamma 0.9 horizon misses, antithetic
        directions, and a normalised step of eta * 10 = 0.2 in theta-space.
        """
        settings: dict[str, Any] = dict(
            learning_rate=0.02, runs=2, rollouts=4, rollout_length=200, discount=0.99,
            perturbation=0.5, gradient_norm=PAPER_CARTPOLE_GRADIENT_NORM, antithetic=True,
        )
        settings.update(overrides)
        return cls(**settings)

    def alpha(self) -> float:
        return self.perturbation if self.perturbation is not None else 1.0 / np.sqrt(self.runs)

    def validate(self, num_controllers: int) -> None:
        if self.learning_rate <= 0.0 or self.alpha() <= 0.0:
            raise ValueError("learning_rate and perturbation must be positive")
        if self.runs < 1 or self.rollouts < 1 or self.rollout_length < 0:
            raise ValueError("runs and rollouts must be >= 1, rollout_length >= 0")
        if not 0.0 <= self.discount <= 1.0:
            raise ValueError(f"discount must be in [0, 1], got {self.discount}")
        if self.gradient_norm is not None and self.gradient_norm <= 0.0:
            raise ValueError("gradient_norm must be positive")
        if self.theta_init is not None and len(self.theta_init) != num_controllers:
            raise ValueError(f"theta_init needs {num_controllers} entries")


def random_direction(rng: np.random.Generator, dim: int) -> np.ndarray:
    """u ~ Unif(S^{dim-1}): a normalised standard normal vector."""
    u = rng.standard_normal(dim)
    return u / np.linalg.norm(u)


def grad_value(run_means: np.ndarray, directions: np.ndarray, alpha: float) -> np.ndarray:
    """GradValue = (1/#runs) sum_i mr(i) u^i M / alpha (one-sided GradEst)."""
    num_controllers = directions.shape[1]
    return (run_means[:, None] * directions).mean(axis=0) * num_controllers / alpha


def grad_est(
    theta: np.ndarray,
    alpha: float,
    runs: int,
    value: Callable[[np.ndarray], float],
    rng: np.random.Generator,
) -> np.ndarray:
    """GradEst with value(theta_alpha) standing in for the mean of the rollouts."""
    theta = np.asarray(theta, dtype=float)
    directions = np.array([random_direction(rng, theta.size) for _ in range(runs)])
    means = np.array([value(theta + alpha * u) for u in directions])
    return grad_value(means, directions, alpha)


@dataclass
class SPGEState:
    """Everything that must survive a restart."""

    theta: list[float]
    plan: list[list[float]]  # u^1 .. u^#runs of the estimate in progress, drawn when it starts
    run: int = 0
    sign: int = 1  # antithetic only: +1 rolls out theta + alpha u, -1 theta - alpha u
    rollout: int = 0
    rollout_return: float = 0.0
    rollout_steps: int = 0
    returns: list[float] = field(default_factory=list)  # this run's rollout returns
    run_means: list[float] = field(default_factory=list)  # mr(i), or mr(+u) - mr(-u)
    plus_mean: float = 0.0
    updates: int = 0
    rollouts_done: int = 0
    steps: int = 0
    rng: dict[str, Any] = field(default_factory=dict)


class SPGE(WithoutCritic):
    """SPGE as a Learner: rollouts under perturbed mixtures, one update per estimate."""

    def __init__(self, config: SPGEConfig, num_controllers: int, seed: int = 0) -> None:
        config.validate(num_controllers)
        self.config = config
        self.num_controllers = num_controllers
        self.rng = np.random.default_rng(seed)
        theta = np.ones(num_controllers) if config.theta_init is None else config.theta_init
        self.state = SPGEState(theta=[float(t) for t in theta], plan=self._draw_plan())

    def _draw_plan(self) -> list[list[float]]:
        # all of an estimate's directions at its start: the same draws, in the same order, as one per run
        return [random_direction(self.rng, self.num_controllers).tolist() for _ in range(self.config.runs)]

    @property
    def theta(self) -> np.ndarray:
        return np.array(self.state.theta)

    def restart_probability(self) -> float:
        """1 when the coming transition is the last of its rollout (the next one starts from s_0 ~ mu)."""
        return 1.0 if self.state.rollout_steps >= self.config.rollout_length else 0.0

    def perturbed_theta(self, run: int | None = None, sign: int | None = None) -> np.ndarray:
        """theta_alpha of the rollout in progress (or of another run/sign of this estimate)."""
        s = self.state
        direction = np.array(s.plan[s.run if run is None else run])
        return self.theta + self.config.alpha() * (s.sign if sign is None else sign) * direction

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        """pi_alpha = softmax(theta_alpha), the mixture being rolled out."""
        return softmax(self.perturbed_theta())

    def rollout_plan(self) -> list[np.ndarray]:
        """pi_alpha of every rollout still to come in this estimate, in the order they are rolled out.

        Lets a driver simulate them all at once (experiments.paper.batched) and then feed them to
        observe() in this order, which is exactly what a sequential driver does.
        """
        s, plan = self.state, []
        signs = (1, -1) if self.config.antithetic else (1,)
        for run in range(s.run, self.config.runs):
            for sign in signs:
                if run == s.run and signs.index(sign) < signs.index(s.sign):
                    continue  # this run's +u rollouts are done
                first = s.rollout if (run, sign) == (s.run, s.sign) else 0
                plan += [softmax(self.perturbed_theta(run, sign))] * (self.config.rollouts - first)
        return plan

    def output_probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        """pi_theta, the unperturbed mixture learned so far."""
        return softmax(self.theta)

    def resize(self, theta: list[float] | np.ndarray) -> None:
        """Start afresh over len(theta) controllers from theta: the estimate in progress is dropped."""
        counters = (self.state.updates, self.state.rollouts_done, self.state.steps)
        self.num_controllers = len(theta)
        self.state = SPGEState(theta=[float(t) for t in theta], plan=self._draw_plan())
        self.state.updates, self.state.rollouts_done, self.state.steps = counters

    def stats(self) -> dict[str, float]:
        return {"updates": float(self.state.updates), "rollouts": float(self.state.rollouts_done),
                "steps": float(self.state.steps)}

    def observe(self, state: np.ndarray, controller: int, reward: float, next_state: np.ndarray,
                probs_used: np.ndarray | None = None, done: bool = False, truncated: bool = False) -> None:
        """Add gamma^j r_j to the rollout's return; close the rollout on a termination or at lt."""
        s = self.state
        s.steps += 1
        s.rollout_return += self.config.discount ** s.rollout_steps * float(reward)
        s.rollout_steps += 1
        if (done and not truncated) or s.rollout_steps > self.config.rollout_length:
            self._close_rollout()

    def _close_rollout(self) -> None:
        s = self.state
        s.returns.append(s.rollout_return)
        s.rollout_return = 0.0
        s.rollout_steps = 0
        s.rollout += 1
        s.rollouts_done += 1
        if s.rollout < self.config.rollouts:
            return
        mean = float(np.mean(s.returns))
        s.returns = []
        s.rollout = 0
        if self.config.antithetic and s.sign == 1:
            s.plus_mean = mean
            s.sign = -1
            return
        # antithetic: (mr(+u) - mr(-u)) / 2 has the same expectation times u as mr(+u)
        s.run_means.append((s.plus_mean - mean) / 2.0 if self.config.antithetic else mean)
        s.sign = 1
        s.run += 1
        if s.run >= self.config.runs:
            self._update()

    def _update(self) -> None:
        s = self.state
        s.theta = spge_step(self.theta, np.array(s.run_means), np.array(s.plan), self.config).tolist()
        s.run_means = []
        s.run = 0
        s.updates += 1
        s.plan = self._draw_plan()

    def state_dict(self) -> dict[str, Any]:
        self.state.rng = self.rng.bit_generator.state
        return asdict(self.state)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        check_spge_state(state, self.num_controllers)  # every field, before anything changes
        try:
            restored = SPGEState(**state)
        except TypeError as error:
            raise ValueError(f"not an SPGE checkpoint: {error}") from None
        if len(restored.theta) != self.num_controllers:
            raise ValueError(f"checkpoint is for {len(restored.theta)} controllers, this learner has "
                             f"{self.num_controllers}")
        self.state = restored
        if self.state.rng:
            self.rng.bit_generator.state = self.state.rng


def spge_step(theta: np.ndarray, run_means: np.ndarray, directions: np.ndarray, config: SPGEConfig) -> np.ndarray:
    """theta + eta * GradValue, GradValue rescaled to gradient_norm when that is set."""
    gradient = grad_value(run_means, directions, config.alpha())
    norm = float(np.linalg.norm(gradient))
    if config.gradient_norm is not None and norm > 0.0:
        gradient = gradient * (config.gradient_norm / norm)
    return theta + config.learning_rate * gradient
