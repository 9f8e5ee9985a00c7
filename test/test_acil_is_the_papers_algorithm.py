"""core.acil.ACIL with every option at the paper's reading performs exactly the updates of Alg. 2-3.

The reference below is a literal transcription of the two algorithm boxes (outer loop t, Critic-TD
with w_0 = 0 at every call, the actor's batch of B with F_t accumulated, the AC or NAC step,
theta_0 = (1, ..., 1)), fed the same transitions as the online learner: T = 3 outer iterations with
H = 2, T_c = 2, B = 3. It shares nothing with the package but the learner under test: its own
softmax, its own constants read from the paper's appendix, and its own reading of phi (the identity
map, normalised by the buffer of 1000; and, literally, phi(s) = s). The restart to rho (P_bar) and
the output iterate theta_T_hat are the parts the learner hands to its driver and its output: they
are checked separately.
"""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.acil import ACIL, ACILConfig

# Appendix, "Choice of hyperparameters" (ACIL on the queues); gamma = 0.9 is the appendix's discount
PAPER = {"alpha": 1e-4, "beta": 1e-3, "lam": 0.1, "gamma": 0.9, "B": 50, "H": 30, "T_c": 20}
BUFFER = 1000.0  # "a buffer of size 1000 ... used to normalize the ||phi(s)||_2 across time"
PHI = {
    "buffer_scaled": lambda s: np.asarray(s, dtype=float) / BUFFER,  # phi(s) = s, normalised by the buffer
    "identity": lambda s: np.asarray(s, dtype=float),  # "the identity mapping phi(s) = s", literally
}


def paper_softmax(theta: np.ndarray) -> np.ndarray:
    """pi_theta(m) = exp(theta_m) / sum_m' exp(theta_m') (no shift: the weights here stay small)."""
    e = np.exp(np.asarray(theta, dtype=float))
    return e / e.sum()


def paper_alg2(transitions, num_controllers: int, phi, alpha: float, beta: float, lam: float, gamma: float,
               B: int, H: int, T_c: int, nac: bool, outer: int) -> list[np.ndarray]:  # noqa: N803
    """theta_1 .. theta_T of Alg. 2 (calling Alg. 3) on a given stream of (s, m, r, s')."""
    stream = iter(transitions)
    theta = np.ones(num_controllers)  # Initialize: theta_0 = (1, 1, ..., 1)
    iterates = []
    for _t in range(outer):
        # Critic-TD(s_init, pi_theta_t, phi, beta, T_c, H)
        w = np.zeros(len(phi(transitions[0][0])))  # Initialize: w_0
        for _k in range(T_c):
            batch = [next(stream) for _ in range(H)]
            w = w + beta / H * sum((r + gamma * phi(s2) @ w - phi(s) @ w) * phi(s) for s, _, r, s2 in batch)
        pi = paper_softmax(theta)
        fisher = np.zeros((num_controllers, num_controllers))  # F_t(theta_t) <- 0
        total = np.zeros(num_controllers)
        for _i in range(B):
            s, m, r, s2 = next(stream)
            error = r + (gamma * phi(s2) - phi(s)) @ w  # E_{w_t}(s, m, s')
            psi = np.eye(num_controllers)[m] - pi  # psi_theta(m) = grad_theta log pi_theta(m)
            fisher += np.outer(psi, psi) / B
            total += error * psi
        if nac:
            theta = theta + np.linalg.solve(fisher + lam * np.eye(num_controllers), alpha / B * total)
        else:
            theta = theta + alpha / B * total
        iterates.append(theta)
    return iterates


def test_the_defaults_are_the_papers_constants() -> None:
    config = ACILConfig()
    assert (config.actor_step_size, config.critic_step_size, config.fisher_regularization, config.discount,
            config.actor_batch, config.critic_batch, config.critic_iterations) == tuple(PAPER.values())
    assert (config.algorithm, config.features, config.feature_scale) == ("nac", "buffer_scaled", BUFFER)
    assert (config.theta_init, config.critic_init, config.restart, config.output_iterate) == (
        None, "zero", "rho", "uniform")


def _stream(seed: int, length: int, num_controllers: int) -> list[tuple]:
    rng = np.random.default_rng(seed)
    return [(rng.integers(0, 900, 2).astype(float), int(rng.integers(num_controllers)), -float(rng.integers(0, 50)),
             rng.integers(0, 900, 2).astype(float)) for _ in range(length)]


@pytest.mark.parametrize("features", ["buffer_scaled", "identity"])
@pytest.mark.parametrize("algorithm", ["nac", "ac"])
@pytest.mark.parametrize("steps", [{}, {"alpha": 0.5, "beta": 0.3}])
def test_online_learner_performs_alg_2_and_3_exactly(features: str, algorithm: str, steps: dict) -> None:
    constants = {**PAPER, "B": 3, "H": 2, "T_c": 2, **steps}
    config = ACILConfig(algorithm=algorithm, features=features, actor_batch=3, critic_batch=2, critic_iterations=2,
                        actor_step_size=constants["alpha"], critic_step_size=constants["beta"])
    outer, num_controllers = 3, 3
    scale = 1.0 if features == "buffer_scaled" else 1 / 300  # phi(s) = s stays below 3, so w stays moderate
    transitions = [(s * scale, m, r, s2 * scale) for s, m, r, s2 in _stream(7, outer * (2 * 2 + 3), num_controllers)]
    expected = paper_alg2(transitions, num_controllers, PHI[features], **constants, nac=algorithm == "nac",
                          outer=outer)
    learner = ACIL(config, num_controllers, 2)
    iterates = []
    for s, m, r, s2 in transitions:
        learner.observe(s, m, r, s2)
        if learner.actor_updates > len(iterates):
            iterates.append(learner.theta)
    assert len(iterates) == outer
    np.testing.assert_allclose(iterates, expected, rtol=1e-11, atol=1e-15)
    assert np.abs(iterates[-1] - 1.0).max() > 1e-7  # theta moved, so the comparison is not vacuous


def test_restarts_are_asked_for_the_actor_phase_only_with_probability_one_minus_gamma() -> None:
    config = ACILConfig(actor_batch=3, critic_batch=2, critic_iterations=2, discount=0.9)
    learner = ACIL(config, 2, 2)
    asked = []
    for s, m, r, s2 in _stream(1, 14, 2):
        asked.append(learner.restart_probability())
        learner.observe(s, m, r, s2)
    # per cycle: 2 x 2 critic transitions (P), then 3 actor transitions (P_bar = 0.9 P + 0.1 rho)
    np.testing.assert_allclose(asked, [0, 0, 0, 0, 0.1, 0.1, 0.1] * 2)
    one_path = ACIL(ACILConfig(actor_batch=3, critic_batch=2, critic_iterations=2, restart="none"), 2, 2)
    for s, m, r, s2 in _stream(1, 14, 2):
        assert one_path.restart_probability() == 0.0
        one_path.observe(s, m, r, s2)


def test_output_is_a_uniformly_drawn_iterate() -> None:
    """Over 3,000 seeds each of theta_1..theta_3 is the output about a third of the time.

    The band 1/3 +- 0.03 is 3.5 standard deviations of a frequency from 3,000 draws.
    """
    transitions = _stream(3, 3 * 7, 2)
    counts = np.zeros(3)
    for seed in range(3000):
        config = ACILConfig(actor_batch=3, critic_batch=2, critic_iterations=2, actor_step_size=0.5, seed=seed)
        learner = ACIL(config, 2, 2)
        iterates = []
        for s, m, r, s2 in transitions:
            learner.observe(s, m, r, s2)
            if learner.actor_updates > len(iterates):
                iterates.append(paper_softmax(learner.theta))
        chosen = [np.allclose(learner.output_probabilities(), it, rtol=1e-12, atol=0) for it in iterates]
        assert sum(chosen) == 1
        counts[chosen.index(True)] += 1
    np.testing.assert_allclose(counts / counts.sum(), [1 / 3] * 3, atol=0.03)
    last = ACIL(ACILConfig(actor_batch=3, critic_batch=2, critic_iterations=2, output_iterate="last"), 2, 2)
    for s, m, r, s2 in transitions:
        last.observe(s, m, r, s2)
    np.testing.assert_array_equal(last.output_probabilities(), last.probabilities())


def test_warm_critic_init_carries_w_across_cycles() -> None:
    transitions = _stream(5, 2 * 7, 2)
    zero = ACIL(ACILConfig(actor_batch=3, critic_batch=2, critic_iterations=2, critic_step_size=0.1), 2, 2)
    warm = ACIL(ACILConfig(actor_batch=3, critic_batch=2, critic_iterations=2, critic_step_size=0.1,
                           critic_init="warm"), 2, 2)
    for s, m, r, s2 in transitions[:7]:
        zero.observe(s, m, r, s2)
        warm.observe(s, m, r, s2)
    assert np.all(zero.critic_weights() == 0.0)  # the next cycle starts from w_0 = 0
    assert np.any(warm.critic_weights() != 0.0)  # the next cycle starts from the last w
