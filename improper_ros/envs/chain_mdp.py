"""The appendix's chain MDP ('State Dependent controllers -- Chain MDP').

Ten states s_1 .. s_10, two actions; the episode starts in s_1 and ends on
reaching s_10, and the one reward is 1 for the transition s_9 -> s_10.
K1 takes the step towards s_10 with probability 1 everywhere except in s_5,
where it does so with probability 0.1 (and steps back otherwise); K2 is the
same with s_6 in place of s_5. A mixture pi = (p, 1 - p) of the two steps
forward from s_5 and from s_6 with probability 0.1 p + (1 - p) and p + 0.1 (1 - p).

Reading of the paper's text: it writes K_i(left | s_j) = 1 for the ordinary
states, which taken literally never reaches s_10; 'left' must be the
direction of s_10 in its (lost) figure, so here action 1 ('forward') moves
s_j -> s_{j+1} and action 0 ('back') moves s_j -> s_{j-1} (s_1 stays put).
It also says 's_100' for the terminal state, a typo for s_10.

States are one-hot vectors of length 10 (a tabular critic for ACIL with
identity features). `exact_value` solves the Bellman equation of a mixture;
`paper_value_single` and `paper_value_mixture` are the appendix's closed forms,
which count the back-and-forth loops differently from the exact solution
(see the report for the numbers).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

NUM_STATES = 10
DISCOUNT = 0.9  # the value the appendix compares mixtures by: V(s_1) = E[gamma^(T-1)], T the steps to s_10
BACK, FORWARD = 0, 1
GOAL = NUM_STATES - 1  # s_10, 0-based


def forward_probabilities(trap_state: int, trap_forward: float = 0.1) -> np.ndarray:
    """P(forward | s_j) of a base controller whose trap is s_<trap_state> (1-based)."""
    probs = np.ones(NUM_STATES)
    probs[trap_state - 1] = trap_forward
    probs[GOAL] = 0.0  # terminal: never acts
    return probs


K1_FORWARD = forward_probabilities(5)
K2_FORWARD = forward_probabilities(6)
CONTROLLERS = (K1_FORWARD, K2_FORWARD)


def one_hot(index: int) -> np.ndarray:
    state = np.zeros(NUM_STATES)
    state[index] = 1.0
    return state


class ChainMDP:
    """step(action) -> (reward, one-hot next state, done)."""

    def __init__(self) -> None:
        self.position = 0

    def reset(self) -> np.ndarray:
        self.position = 0
        return one_hot(0)

    def step(self, action: int) -> tuple[float, np.ndarray, bool]:
        if self.position == GOAL:
            raise RuntimeError("the episode has ended; call reset()")
        before = self.position
        self.position = before + 1 if action == FORWARD else max(before - 1, 0)
        reward = 1.0 if (before == GOAL - 1 and self.position == GOAL) else 0.0
        return reward, one_hot(self.position), self.position == GOAL


def controller_action(controller: int, position: int, uniform: float) -> int:
    """The action base controller K_{controller+1} takes in s_{position+1}."""
    return FORWARD if uniform < CONTROLLERS[controller][position] else BACK


def mixture_forward(probabilities: Sequence[float]) -> np.ndarray:
    """P(forward | s) of the ergodic mixture sum_m pi(m) K_m."""
    return sum(p * k for p, k in zip(probabilities, CONTROLLERS, strict=True))


def exact_value(probabilities: Sequence[float], discount: float) -> float:
    """V^pi(s_1) from the Bellman equation V = r + gamma P V on the non-terminal states."""
    return exact_value_of_forward(mixture_forward(probabilities), discount)


def exact_value_of_forward(forward: np.ndarray, discount: float) -> float:
    """V(s_1) of any policy, stationary or state-dependent, given its P(forward | s_j) per state."""
    n = GOAL  # non-terminal states 0..8
    transition = np.zeros((n, n))
    reward = np.zeros(n)
    for j in range(n):
        if j + 1 < n:
            transition[j, j + 1] += forward[j]
        else:
            reward[j] = forward[j]  # s_9 -> s_10 pays 1 and ends
        transition[j, max(j - 1, 0)] += 1.0 - forward[j]
    values = np.linalg.solve(np.eye(n) - discount * transition, reward)
    return float(values[0])


def best_mixture(discount: float, grid: int = 1001) -> float:
    """argmax_p V^{(p, 1-p)}(s_1) on a grid (p = 0.5 by the K1/K2 symmetry)."""
    ps = np.linspace(0.0, 1.0, grid)
    return float(ps[int(np.argmax([exact_value((p, 1 - p), discount) for p in ps]))])


def paper_value_single(discount: float) -> float:
    """The appendix's V^{K_i}(s_1) = 0.1 gamma^9 / (1 - 0.1 * 0.9 gamma^2)."""
    return 0.1 * discount**9 / (1.0 - 0.1 * 0.9 * discount**2)


def paper_value_mixture(discount: float) -> float:
    """The appendix's V^{K_mix}(s_1) = 0.55^2 gamma^9 / (1 - 2 * 0.55 * 0.45 gamma^2)."""
    return 0.55**2 * discount**9 / (1.0 - 2 * 0.55 * 0.45 * discount**2)
