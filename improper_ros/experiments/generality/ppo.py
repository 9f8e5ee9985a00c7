"""PPO (stable-baselines3) over a task's base policies, as a Discrete(M) action, judged as the mixtures are.

The bench extra (setup.py: extras_require bench; torch on the CPU) is imported here only, when a
run starts, so nothing else of the package needs it. PPO sees the task through the package's gym
adapters (ImproperEnv on a gymnasium task, ControlledGymEnv elsewhere; a continuing task cut by a
time limit to bootstrap through), with stable-baselines3's default PPO (MlpPolicy, n_steps 2048,
batch 64, 10 epochs, learning rate 3e-4, gamma 0.99) and VecNormalize on observations and rewards
(as rl-zoo does for classic control: queue lengths run to 1000). It learns for the task's budget of
steps on seed s; at each checkpoint its greedy policy (deterministic=True, as SB3's evaluate_policy
judges) is copied with the observation statistics of that moment, and judged afterwards like every
other policy of the task, on the judging seed of s. PPO's policy looks at the state, so it can end
above the best stationary mixture.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from improper_ros.experiments.generality.runs import judge_on
from improper_ros.experiments.generality.tasks import opened_gym, suite_task
from improper_ros.experiments.trials.tasks import Task, call

PPO_SETTINGS = {"policy": "MlpPolicy", "normalize": "VecNormalize(obs, reward)", "deterministic": True}


def ppo_task(task: str, scale: float, controllers: list[Any], seed: int) -> Task:
    return call("improper_ros.experiments.generality.ppo:run_ppo", name=f"{task}/ppo/seed {seed}", task=task,
                scale=scale, controllers=controllers, seed=seed)


class GreedyPolicy:
    """PPO's policy as the judges take it: state -> one-hot of its deterministic action (argmax of the logits).

    The MlpPolicy's actor (linear layers with its activation between them, then action_net) is copied
    into numpy at the checkpoint: a judged window calls it once per step, and torch's per-call
    overhead (~0.5 ms) would cost more than the learning.
    """

    def __init__(self, policy: Any, mean: np.ndarray, var: np.ndarray, clip: float, epsilon: float) -> None:
        import torch

        layers = [m for m in policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
        self.layers = [(m.weight.detach().numpy().copy(), m.bias.detach().numpy().copy())
                       for m in [*layers, policy.action_net]]
        if policy.activation_fn is not torch.nn.Tanh:
            raise ValueError(f"the judge's copy of PPO's actor assumes tanh, not {policy.activation_fn.__name__}")
        self.mean, self.scale, self.clip = mean, np.sqrt(var + epsilon), clip

    def __call__(self, state: np.ndarray) -> np.ndarray:
        x = np.clip((np.asarray(state, dtype=np.float64).ravel() - self.mean) / self.scale, -self.clip, self.clip)
        for k, (weight, bias) in enumerate(self.layers):
            x = weight @ x + bias
            if k < len(self.layers) - 1:
                x = np.tanh(x)
        probs = np.zeros(x.size)
        probs[int(np.argmax(x))] = 1.0
        return probs


def run_ppo(task: str, scale: float, controllers: list[Any], seed: int) -> dict[str, Any]:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)  # one core per worker, as every trial of the engine
    suite = suite_task(task, scale)
    at = set(suite.checkpoint_steps())
    copies: dict[int, GreedyPolicy] = {}

    with opened_gym(suite, controllers, seed) as env:
        venv = VecNormalize(DummyVecEnv([lambda: env]))

        def keep(steps: int) -> None:
            rms = venv.obs_rms
            copies[steps] = GreedyPolicy(model.policy, rms.mean.copy(), rms.var.copy(), venv.clip_obs, venv.epsilon)

        class Checkpoints(BaseCallback):
            def _on_step(self) -> bool:
                if self.num_timesteps in at:
                    keep(self.num_timesteps)
                return self.num_timesteps < suite.budget

        model = PPO("MlpPolicy", venv, seed=seed, device="cpu", verbose=0)
        keep(0)
        model.learn(total_timesteps=suite.budget, callback=Checkpoints())
    steps = sorted(copies)
    results = [judge_on(suite, controllers, copies[t], seed) for t in steps]
    return {"steps": steps, "results": results, "learner": "PPO"}
