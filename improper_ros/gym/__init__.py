"""gymnasium for improper_ros: the ImproperEnv adapter and the package's environments, registered.

    import gymnasium, improper_ros.gym
    env = gymnasium.make("improper_ros/TwoQueue-v0")

Registered: improper_ros/TwoQueue-v0 and improper_ros/Path4-v0 (continuing queues, cut after
1000 slots), improper_ros/ChainMDP-v0 (cut after 200 steps), improper_ros/Cartpole-v0
(pybullet; its own step limit truncates). gymnasium.make("improper_ros.gym:improper_ros/...")
imports this module itself.
"""

from __future__ import annotations

import gymnasium

from improper_ros.gym.adapter import ImproperEnv

ENVIRONMENTS = {
    "improper_ros/TwoQueue-v0": ("improper_ros.gym.envs:TwoQueueEnv", 1000),
    "improper_ros/Path4-v0": ("improper_ros.gym.envs:Path4Env", 1000),
    "improper_ros/ChainMDP-v0": ("improper_ros.gym.envs:ChainMDPEnv", 200),
    "improper_ros/Cartpole-v0": ("improper_ros.gym.envs:CartpoleGymEnv", None),
}


def register_envs() -> None:
    """Register every environment of ENVIRONMENTS (again is a no-op)."""
    for env_id, (entry_point, max_steps) in ENVIRONMENTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, max_episode_steps=max_steps)


register_envs()

__all__ = ["ENVIRONMENTS", "ImproperEnv", "register_envs"]
