"""LQR base controllers for the cartpole: linearised model, DARE gain, perturbed gains.

The paper (Sec. 2.1 and the cartpole appendix) writes the state as
x = [s, s_dot, theta, theta_dot], the linearised dynamics as
x(t+1) = A_open x(t) + b u(t), the cost as sum x^T Q x + R u^2 and the optimal
controller as u = -K^T x with K = K_opt from the discrete algebraic Riccati
equation (DARE). Its base controllers are K_opt + Delta and K_opt - Delta, with
Delta's entries iid N(0, 0.1): `perturb_gain(..., "absolute", ...)`. The
"relative" form scales each entry by |K_opt_i| instead.

Here K is a row vector (shape (4,)), so u = -K @ x. The model linearises the
exact rigid-body equations of a cart with a uniform pole hinged at one end
(pole inertia about its centre I = m_p (2l)^2 / 12 by default), which is what
the bundled URDFs simulate; the paper's A_open is the same model in gym's
approximation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

STATE_DIM = 4


@dataclass(frozen=True)
class CartpoleModel:
    """Physical parameters: g, m_k (cart_mass), m_p (pole_mass), l (pole_half_length).

    pole_inertia is about the pole's centre of mass; None means a thin uniform
    rod, m_p (2l)^2 / 12.
    """

    cart_mass: float = 1.0
    pole_mass: float = 0.1
    pole_half_length: float = 0.5
    gravity: float = 9.81
    pole_inertia: float | None = None

    def inertia(self) -> float:
        if self.pole_inertia is not None:
            return self.pole_inertia
        return self.pole_mass * (2.0 * self.pole_half_length) ** 2 / 12.0


@dataclass(frozen=True)
class LinearModel:
    """Continuous (a, b) and zero-order-hold discrete (ad, bd) models at step dt."""

    a: np.ndarray
    b: np.ndarray
    ad: np.ndarray
    bd: np.ndarray
    dt: float


def continuous_model(model: CartpoleModel) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of x_dot = A x + B u about the upright equilibrium.

    From (m_k + m_p) s'' + m_p l theta'' = u and
    m_p l s'' + (I + m_p l^2) theta'' = m_p g l theta (small angles).
    """
    m, big_m, g = model.pole_mass, model.cart_mass, model.gravity
    half = model.pole_half_length
    inertia = model.inertia()
    det = (big_m + m) * (inertia + m * half * half) - (m * half) ** 2
    a = np.zeros((STATE_DIM, STATE_DIM))
    a[0, 1] = 1.0
    a[2, 3] = 1.0
    a[1, 2] = -(m * half) ** 2 * g / det
    a[3, 2] = (big_m + m) * m * g * half / det
    b = np.zeros((STATE_DIM, 1))
    b[1, 0] = (inertia + m * half * half) / det
    b[3, 0] = -m * half / det
    return a, b


def linearised_model(model: CartpoleModel, dt: float) -> LinearModel:
    """Linearise and discretise with a zero-order hold, the way the simulator applies u."""
    if dt <= 0.0:
        raise ValueError(f"dt must be positive, got {dt}")
    a, b = continuous_model(model)
    # expm of the augmented matrix gives exp(A dt) and int_0^dt exp(A t) B dt together
    augmented = np.zeros((STATE_DIM + 1, STATE_DIM + 1))
    augmented[:STATE_DIM, :STATE_DIM] = a
    augmented[:STATE_DIM, STATE_DIM:] = b
    discrete = scipy.linalg.expm(augmented * dt)
    return LinearModel(a, b, discrete[:STATE_DIM, :STATE_DIM], discrete[:STATE_DIM, STATE_DIM:], dt)


def default_cost() -> tuple[np.ndarray, float]:
    """(Q, R) used by the experiments and nodes unless configured otherwise."""
    return np.diag([1.0, 1.0, 10.0, 1.0]), 0.1


def lqr_gain(
    model: LinearModel, q: np.ndarray | None = None, r: float | None = None
) -> np.ndarray:
    """K_opt (shape (4,)) minimising sum x^T Q x + R u^2 on the discrete model, via DARE."""
    default_q, default_r = default_cost()
    q = default_q if q is None else np.asarray(q, dtype=float)
    r = default_r if r is None else float(r)
    r_mat = np.array([[r]])
    p = scipy.linalg.solve_discrete_are(model.ad, model.bd, q, r_mat)
    gain = np.linalg.solve(r_mat + model.bd.T @ p @ model.bd, model.bd.T @ p @ model.ad)
    return gain.ravel()


PERTURBATIONS = ("absolute", "relative")


def _check_perturbation(scale: float, sign: int) -> None:
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign}")
    if scale < 0.0:
        raise ValueError(f"scale must be non-negative, got {scale}")


def perturbed_gain(gain: np.ndarray, scale: float, sign: int, seed: int) -> np.ndarray:
    """K + sign * Delta with one seeded relative Delta_i = scale * |K_i| * N(0, 1).

    The same seed gives the same Delta for sign +1 and -1, so K_opt + Delta and
    K_opt - Delta are mirror images.
    """
    _check_perturbation(scale, sign)
    gain = np.asarray(gain, dtype=float)
    delta = scale * np.abs(gain) * np.random.default_rng(seed).standard_normal(gain.shape)
    return gain + sign * delta


def absolute_perturbed_gain(gain: np.ndarray, std: float, sign: int, seed: int) -> np.ndarray:
    """K + sign * Delta with one seeded absolute Delta_i = std * N(0, 1), the paper's form.

    The draw is perturbed_gain's (default_rng(seed).standard_normal), so the two
    forms differ only by the |K_i| factor; +1 and -1 are mirror images.
    """
    _check_perturbation(std, sign)
    gain = np.asarray(gain, dtype=float)
    return gain + sign * std * np.random.default_rng(seed).standard_normal(gain.shape)


def perturb_gain(gain: np.ndarray, perturbation: str, scale: float, sign: int, seed: int) -> np.ndarray:
    """K + sign * Delta with Delta of the named form: "absolute" (std = scale) or "relative"."""
    if perturbation == "absolute":
        return absolute_perturbed_gain(gain, scale, sign, seed)
    if perturbation == "relative":
        return perturbed_gain(gain, scale, sign, seed)
    raise ValueError(f"perturbation must be one of {', '.join(PERTURBATIONS)}, got {perturbation!r}")


def closed_loop_spectral_radius(model: LinearModel, gain: np.ndarray) -> float:
    """Largest |eigenvalue| of A_d - B_d K: below 1 means the linearised loop is stable."""
    closed = model.ad - model.bd @ np.asarray(gain, dtype=float).reshape(1, -1)
    return float(np.max(np.abs(np.linalg.eigvals(closed))))


class LQRController:
    """u = -K x, clipped to [-force_limit, force_limit] when a limit is given."""

    def __init__(self, gain: np.ndarray, force_limit: float | None = None) -> None:
        self.gain = np.asarray(gain, dtype=float).ravel()
        if self.gain.shape != (STATE_DIM,):
            raise ValueError(f"gain must have {STATE_DIM} entries, got {self.gain.shape}")
        if force_limit is not None and force_limit <= 0.0:
            raise ValueError(f"force_limit must be positive, got {force_limit}")
        self.force_limit = force_limit

    def __call__(self, state: np.ndarray) -> float:
        force = -float(self.gain @ np.asarray(state, dtype=float))
        if self.force_limit is not None:
            force = float(np.clip(force, -self.force_limit, self.force_limit))
        return force
