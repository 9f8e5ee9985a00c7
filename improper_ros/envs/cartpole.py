"""A pybullet cartpole with the paper's state, quadratic cost and fall detection.

State x = [s, s_dot, theta, theta_dot] (the paper's [s, s_dot, theta, theta_dot]
with s written x here): a positive force pushes the cart towards +x, and a
positive theta tilts the pole's tip towards +x. The reward of a step is
-(x^T Q x + R u^2) for the state reached and the force applied, minus
fall_penalty when the pole falls (|theta| > theta_limit or |x| > x_limit).

Physics: the joints' default velocity motors are switched off (they would hold
the pole), link damping is zeroed (pybullet's 0.04 default biases the dynamics
away from the linearised model) and inertias come from the URDF. A torque
command in pybullet lasts one stepSimulation, so the force is re-sent on every
substep: the force is a zero-order hold over dt, as the discretised model assumes.

Noise, both off by default: actuator_noise_std adds N(0, std^2) newtons to the
force applied in each step (the reward still charges the commanded force);
process_noise_std adds N(0, std^2) to [s_dot, theta_dot] after each step, a
random impulse on the cart and on the pole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet

from improper_ros.envs.cartpole_urdf import URDF_FILES, find_urdf  # noqa: F401 - re-exported
from improper_ros.policies.lqr import CartpoleModel, default_cost

SLIDER_JOINT = 0
POLE_JOINT = 1


@dataclass(frozen=True)
class CartpoleConfig:
    """Simulator settings; the defaults are gym's cartpole limits at 50 Hz."""

    urdf: str = "gym"
    dt: float = 0.02
    substeps: int = 5
    gravity: float = 9.81
    max_steps: int = 500
    theta_limit: float = math.radians(12.0)
    x_limit: float = 2.4
    initial_range: float = 0.05
    fall_penalty: float = 100.0
    force_limit: float | None = None
    actuator_noise_std: float = 0.0
    process_noise_std: float = 0.0
    gui: bool = False

    def __post_init__(self) -> None:
        if self.dt <= 0.0 or self.substeps < 1 or self.max_steps < 1:
            raise ValueError("dt must be positive, substeps and max_steps at least 1")
        if self.theta_limit <= 0.0 or self.x_limit <= 0.0 or self.initial_range < 0.0:
            raise ValueError("limits must be positive and initial_range non-negative")
        if self.force_limit is not None and self.force_limit <= 0.0:
            raise ValueError("force_limit must be positive")
        if self.actuator_noise_std < 0.0 or self.process_noise_std < 0.0:
            raise ValueError("noise standard deviations must be non-negative")


class CartpoleEnv:
    """One cartpole in its own pybullet client, so several can run side by side."""

    def __init__(
        self,
        config: CartpoleConfig | None = None,
        q: np.ndarray | None = None,
        r: float | None = None,
        seed: int | None = None,
    ) -> None:
        self.config = config or CartpoleConfig()
        default_q, default_r = default_cost()
        self.q = default_q if q is None else np.asarray(q, dtype=float)
        self.r = default_r if r is None else float(r)
        if self.q.shape != (4, 4):
            raise ValueError(f"Q must be 4x4, got {self.q.shape}")
        self.rng = np.random.default_rng(seed)
        mode = pybullet.GUI if self.config.gui else pybullet.DIRECT
        self.client = pybullet.connect(mode)
        if self.client < 0:
            raise RuntimeError("could not connect to pybullet")
        kw = {"physicsClientId": self.client}
        pybullet.setGravity(0.0, 0.0, -self.config.gravity, **kw)
        pybullet.setTimeStep(self.config.dt / self.config.substeps, **kw)
        self.body = pybullet.loadURDF(
            str(find_urdf(self.config.urdf)),
            useFixedBase=True,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            **kw,
        )
        for link in (-1, SLIDER_JOINT, POLE_JOINT):
            pybullet.changeDynamics(
                self.body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0, **kw
            )
        for joint in (SLIDER_JOINT, POLE_JOINT):
            pybullet.setJointMotorControl2(
                self.body, joint, pybullet.VELOCITY_CONTROL, force=0.0, **kw
            )
        self.steps = 0
        self.done = True

    def model(self) -> CartpoleModel:
        """The physical parameters of the loaded URDF, for designing LQR gains."""
        kw = {"physicsClientId": self.client}
        cart = pybullet.getDynamicsInfo(self.body, SLIDER_JOINT, **kw)
        pole = pybullet.getDynamicsInfo(self.body, POLE_JOINT, **kw)
        return CartpoleModel(
            cart_mass=cart[0],
            pole_mass=pole[0],
            pole_half_length=pole[3][2],
            gravity=self.config.gravity,
            pole_inertia=pole[2][1],
        )

    def reset(self, seed: int | None = None, state: np.ndarray | None = None) -> np.ndarray:
        """Start an episode from state, or from U(-initial_range, initial_range)^4."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        if state is None:
            r = self.config.initial_range
            state = self.rng.uniform(-r, r, size=4)
        state = np.asarray(state, dtype=float)
        if state.shape != (4,) or not np.all(np.isfinite(state)):
            raise ValueError(f"state must be 4 finite numbers, got {state!r}")
        self._set_state(state)
        self.steps = 0
        self.done = False
        return self.state()

    def state(self) -> np.ndarray:
        """[x, x_dot, theta, theta_dot] now."""
        (x, x_dot, *_), (theta, theta_dot, *_) = pybullet.getJointStates(
            self.body, [SLIDER_JOINT, POLE_JOINT], physicsClientId=self.client
        )
        return np.array([x, x_dot, theta, theta_dot])

    def step(self, force: float) -> tuple[np.ndarray, float, bool, bool]:
        """Apply force (N, along +x) for dt; return (state, reward, fell, truncated).

        truncated is True when the step limit is reached without a fall. After
        either, the episode is over and reset() must be called.
        """
        if self.done:
            raise RuntimeError("episode is over: call reset() first")
        force = float(force)
        if not math.isfinite(force):
            raise ValueError(f"force must be finite, got {force}")
        if self.config.force_limit is not None:
            force = min(max(force, -self.config.force_limit), self.config.force_limit)
        applied = force
        if self.config.actuator_noise_std > 0.0:
            applied += self.config.actuator_noise_std * self.rng.standard_normal()
        kw = {"physicsClientId": self.client}
        for _ in range(self.config.substeps):
            pybullet.setJointMotorControl2(
                self.body, SLIDER_JOINT, pybullet.TORQUE_CONTROL, force=applied, **kw
            )
            pybullet.stepSimulation(**kw)
        state = self.state()
        if self.config.process_noise_std > 0.0:
            state[[1, 3]] += self.config.process_noise_std * self.rng.standard_normal(2)
            self._set_state(state)
        self.steps += 1
        fell = bool(abs(state[2]) > self.config.theta_limit or abs(state[0]) > self.config.x_limit)
        truncated = not fell and self.steps >= self.config.max_steps
        self.done = fell or truncated
        reward = -float(state @ self.q @ state + self.r * force * force)
        if fell:
            reward -= self.config.fall_penalty
        return state, reward, fell, truncated

    def close(self) -> None:
        if self.client >= 0:
            pybullet.disconnect(physicsClientId=self.client)
            self.client = -1

    def __enter__(self) -> CartpoleEnv:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _set_state(self, state: np.ndarray) -> None:
        kw = {"physicsClientId": self.client}
        pybullet.resetJointState(self.body, SLIDER_JOINT, state[0], state[1], **kw)
        pybullet.resetJointState(self.body, POLE_JOINT, state[2], state[3], **kw)
