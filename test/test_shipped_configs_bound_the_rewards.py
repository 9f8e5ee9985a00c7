"""Every shipped mixer configuration with learned controllers sets `reward_limits` (issue 21: one
reward of -1e12 fixes variant paper's mixture for good), and the limits hold every reward its own
graph can produce, so that they reject outliers only.

Queue demo: the reward is -sum Q, so [-buffer * queues, 0] exactly. Cartpole demo: the worst step
reward of a few episodes of its two gains, mixed at random, must lie well inside (a tenth of the
lower limit), so the limit is no cost a real fall reaches.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

CONFIG = Path(__file__).resolve().parents[1] / "config"


def _mixer_section(document: dict) -> dict:
    return next(v["ros__parameters"] for k, v in document.items() if k.split("/")[-1] in ("mixer", "twist_mux"))


def test_every_learning_config_sets_valid_reward_limits() -> None:
    learning = []
    for path in sorted(CONFIG.glob("*.yaml")):
        mixer = _mixer_section(yaml.safe_load(path.read_text()))
        if mixer.get("controllers"):
            learning.append(path.name)
            low, high = mixer.get("reward_limits", [0.0])[0], mixer.get("reward_limits", [0.0, 0.0])[-1]
            assert len(mixer.get("reward_limits", [])) == 2 and np.isfinite([low, high]).all() and low < high, path
    assert set(learning) == {"cartpole_demo.yaml", "mixer.yaml", "queue_demo.yaml", "robot_demo.yaml",
                             "robot_rounded_rectangle.yaml", "twist_mux_example.yaml"}


@pytest.mark.parametrize("config", ["robot_demo.yaml", "robot_rounded_rectangle.yaml"])
def test_robot_demo_limits_hold_every_step_reward(config: str) -> None:
    """A step's reward is -|cte| - heading_weight |heading error| - departure_penalty on a departure, and a
    departure (|cte| past departure_distance) ends the episode: with |cte| at most twice that distance in
    the step that leaves, the worst step is well inside the lower limit (within a fifth of it)."""
    import math

    from improper_ros.envs.diffdrive import DiffDriveConfig

    c = DiffDriveConfig()
    worst = -(2 * c.departure_distance + c.heading_weight * math.pi + c.departure_penalty)
    low, high = _mixer_section(yaml.safe_load((CONFIG / config).read_text()))["reward_limits"]
    assert high == 0.0 and worst > low / 5


def test_queue_demo_limits_are_the_rewards_range() -> None:
    document = yaml.safe_load((CONFIG / "queue_demo.yaml").read_text())
    sim = next(v["ros__parameters"] for k, v in document.items() if k.endswith("queue_sim"))
    assert _mixer_section(document)["reward_limits"] == [-float(sim["buffer"] * len(sim["rates"])), 0.0]


def test_cartpole_demo_limits_hold_its_falls() -> None:
    from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
    from improper_ros.policies.lqr import CartpoleModel, linearised_model, lqr_gain, perturb_gain

    document = yaml.safe_load((CONFIG / "cartpole_demo.yaml").read_text())
    low = _mixer_section(document)["reward_limits"][0]
    gains = []
    for name in ("k1", "k2"):
        k = next(v["ros__parameters"] for key, v in document.items() if key.endswith(f"/{name}"))
        base = lqr_gain(linearised_model(CartpoleModel(pole_inertia=k["pole_inertia"]), 0.02))
        gains.append(perturb_gain(base, k["perturbation"], k["perturbation_scale"], k["perturbation_sign"], k["seed"]))
    env = CartpoleEnv(CartpoleConfig())
    rng = np.random.default_rng(0)
    worst, falls = 0.0, 0
    for episode in range(10):
        mix, state = rng.uniform(), env.reset(seed=episode)
        for _ in range(500):
            gain = gains[0] if rng.uniform() < mix else gains[1]
            state, reward, fell, truncated = env.step(-float(gain @ state))
            worst = min(worst, reward)
            if fell or truncated:
                falls += fell
                break
    assert falls > 0, "the check needs falls, the costliest steps"
    assert worst > low / 10, f"worst step reward {worst} is within 10x of the lower limit {low}"
