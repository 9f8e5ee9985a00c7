"""The public Python API: light imports, checked settings, open features, learn and evaluate a mixture."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from improper_ros import ACILConfig, SPGEConfig, evaluate_mixture, learn_mixture, make_learner
from improper_ros.core.acil import ACIL
from improper_ros.core.spge import SPGE
from improper_ros.envs.controlled import ChainEnv

REPO = Path(__file__).resolve().parents[1]

BLOCKER = textwrap.dedent("""
    import importlib.abc, sys
    BLOCKED = ("rclpy", "pybullet", "rosbags", "gymnasium", "matplotlib")

    class Blocker(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ImportError(f"blocked: {name}")
            return None

    sys.meta_path.insert(0, Blocker())
""")


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", BLOCKER + textwrap.dedent(code)], cwd=REPO, capture_output=True,
                          text=True, timeout=60, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})


def test_the_blocker_blocks() -> None:
    """The blocker is seen to work: importing rclpy (installed) fails under it."""
    done = _run("import rclpy")
    assert done.returncode != 0 and "blocked: rclpy" in done.stderr


def test_the_api_imports_and_learns_with_ros_pybullet_rosbags_and_gymnasium_blocked() -> None:
    done = _run("""
        import sys
        import improper_ros
        from improper_ros import ACILConfig, SPGEConfig, evaluate_mixture, learn_mixture, make_learner
        from improper_ros.envs.controlled import ChainEnv
        result = learn_mixture(ChainEnv(0), None, make_learner("spge", 2, 10), steps=300, seed=0)
        assert result.probabilities.shape[1] == 2
        print(sorted(name for name in sys.modules if name.split(".")[0] in ("rclpy", "pybullet", "rosbags")))
    """)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_misspelt_settings_are_refused_with_the_nearest_names() -> None:
    with pytest.raises(ValueError, match=r"'actor_step' \(did you mean actor_step_size"):
        make_learner({"algorithm": "nac", "actor_step": 1e-3}, 2, 2)
    with pytest.raises(ValueError, match=r"'spge_rollout_lenght' \(did you mean spge_rollout_length"):
        make_learner({"algorithm": "spge", "spge_rollout_lenght": 10}, 2, 2)
    with pytest.raises(ValueError, match="unknown algorithm 'nca'"):
        make_learner("nca", 2, 2)


def test_a_batch_size_that_is_not_a_whole_number_is_refused() -> None:
    """actor_batch 2.5 would compare as "3 rows" and cut every batch silently; a whole float is a count."""
    for bad in (2.5, "50", True, float("inf"), 0):
        with pytest.raises(ValueError, match="actor_batch must be a whole number at least 1"):
            make_learner({"algorithm": "nac", "actor_batch": bad}, 2, 2)
    assert make_learner({"algorithm": "nac", "actor_batch": 50.0}, 2, 2).config.actor_batch == 50.0


def test_make_learner_takes_typed_configs_and_mappings() -> None:
    acil = make_learner(ACILConfig(actor_batch=7), 3, 2)
    assert isinstance(acil, ACIL) and acil.config.actor_batch == 7 and acil.addons == []
    spge = make_learner(SPGEConfig(rollout_length=5), 2, 1, seed=3)
    assert isinstance(spge, SPGE) and spge.config.rollout_length == 5
    paper = make_learner({"algorithm": "nac", "variant": "paper", "actor_batch": 9}, 2, 2)
    assert paper.config.actor_batch == 9 and paper.config.feature_scale == 1000.0
    assert make_learner({"algorithm": "spge", "spge_rollout_length": 12}, 2, 1).config.rollout_length == 12


def test_per_dimension_feature_scale_divides_each_dimension() -> None:
    learner = make_learner(ACILConfig(features="scaled", feature_scale=[2.0, 10.0]), 2, 2)
    np.testing.assert_allclose(learner._phi(np.array([[4.0, 5.0]])), [[2.0, 0.5]])
    assert learner.config.feature_scale == [2.0, 10.0]
    with pytest.raises(ValueError, match="feature_scale needs 1 or 2 values"):
        make_learner(ACILConfig(features="scaled", feature_scale=[1.0, 2.0, 3.0]), 2, 2)
    with pytest.raises(ValueError, match="feature_scale must be a positive finite number"):
        ACILConfig(feature_scale=[1.0, -1.0]).validate()


def test_a_feature_callable_is_the_critics_phi() -> None:
    def phi(states: np.ndarray) -> np.ndarray:
        return np.hstack([states, states**2, np.ones((len(states), 1))])

    learner = make_learner(ACILConfig(critic_batch=1, critic_step_size=0.5, discount=0.5), 2, 1, features=phi)
    assert learner.critic_weights().shape == (3,)
    learner.observe(np.array([2.0]), 0, 1.0, np.array([0.0]))
    # w = 0: E = r = 1, w += 0.5 * 1 * phi(2) = 0.5 * [2, 4, 1]
    np.testing.assert_allclose(learner.critic_weights(), [1.0, 2.0, 0.5])
    assert learner.fingerprint()["features"] == "callable"
    with pytest.raises(ValueError, match="only ACIL"):
        make_learner("spge", 2, 1, features=phi)
    with pytest.raises(ValueError, match="features must map"):
        make_learner(ACILConfig(), 2, 1, features=lambda states: states[0])


def test_learn_mixture_honours_restarts_and_returns_the_run() -> None:
    """SPGE asks for a fresh rollout from s_1 after lt + 1 steps; learn_mixture resets the chain for it by
    itself. With lt = 5 no rollout reaches the goal (9 steps away): a restart every 6th step, 50 in 300."""
    short = learn_mixture(ChainEnv(0), None, make_learner(SPGEConfig(rollout_length=5), 2, 10), steps=300, seed=0)
    assert short.restarts == 50 and short.episodes == 0
    result = learn_mixture(ChainEnv(0), None, make_learner(SPGEConfig(), 2, 10), steps=300, seed=0)
    assert result.steps[-1] == 300 and result.probabilities.shape == (len(result.steps), 2)
    assert result.episodes == len(result.episode_lengths) == len(result.terminated) >= 1
    # the chain pays 1 once, at the goal: every ended episode terminated there with return 1
    assert np.all(result.terminated) and np.all(result.episode_returns == 1.0)
    assert result.returns is result.episode_returns  # the name Evaluation uses
    np.testing.assert_allclose(result.final_probabilities, result.probabilities[-1])
    again = learn_mixture(ChainEnv(0), None, make_learner(SPGEConfig(), 2, 10), steps=300, seed=0)
    np.testing.assert_array_equal(again.probabilities, result.probabilities)


def test_evaluate_mixture_tells_the_better_policy() -> None:
    """A gymnasium-style env with two policies: 'right' reaches the goal in 3 steps, 'left' never does
    (cut at 10 steps). Returns: 'right' 1.0 in every episode, 'left' 0.0."""
    class Corridor:
        def reset(self, seed=None):
            self.x, self.t = 0, 0
            return np.array([0.0]), {}

        def step(self, action):
            self.x, self.t = max(0, self.x + action), self.t + 1
            return np.array([float(self.x)]), float(self.x == 3), self.x == 3, self.t >= 10 and self.x != 3, {}

    policies = [lambda obs: 1, lambda obs: -1]
    right = evaluate_mixture(Corridor(), policies, [1.0, 0.0], episodes=4, seed=0)
    left = evaluate_mixture(Corridor(), policies, [0.0, 1.0], episodes=4, seed=0)
    assert right.returns.tolist() == [1.0] * 4 and right.lengths.tolist() == [3] * 4 and all(right.terminated)
    assert left.returns.tolist() == [0.0] * 4 and left.lengths.tolist() == [10] * 4 and not any(left.terminated)
    with pytest.raises(ValueError, match="mixes 3 controllers, but 2 policies"):
        learn_mixture(Corridor(), policies, make_learner("spge", 3, 1), steps=10)
    with pytest.raises(ValueError, match="sum to 1"):
        evaluate_mixture(Corridor(), policies, [0.5, 0.6], episodes=1)


def test_a_learner_made_for_other_states_is_refused_before_any_step() -> None:
    """A learner for 3-value states on the 10-state chain: one ValueError naming both sizes and the fix,
    where the learner's matmul would otherwise fail mid-rollout; the right size learns."""
    with pytest.raises(ValueError, match=r"states of 3 values, but the env's observations flatten to 10: "
                                         r"make_learner\(\.\.\., state_dim=10\)"):
        learn_mixture(ChainEnv(0), None, make_learner("nac", 2, 3), steps=10, seed=0)
    assert learn_mixture(ChainEnv(0), None, make_learner("nac", 2, 10), steps=10, seed=0).steps[-1] == 10
