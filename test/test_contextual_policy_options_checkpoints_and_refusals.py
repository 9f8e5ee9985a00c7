"""policy_features: none is today's stationary mixture bit for bit; the contextual kinds' shapes, their
checkpoints, and the learners and checkpoints that refuse them, saying why."""

from __future__ import annotations

import json

import numpy as np
import pytest

from improper_ros.core.acil_variants import build_acil
from improper_ros.core.contextual_policy import ContextualPolicy
from improper_ros.core.learners import make_learner
from improper_ros.core.policy_features import make_policy_features, policy_feature_dim
from improper_ros.envs.queues import QueueNetworkConfig
from improper_ros.experiments.paper.queue_run import run_queue

TWO = ("serve:0", "serve:1")


def _run(settings: dict, through_contextual_code: bool = False, seed: int = 3):
    def build(m: int, d: int):
        learner = build_acil("nac", m, d, settings)
        if through_contextual_code:
            # f = [1] through the contextual path: psi (x) [1] and softmax(Theta [1]) must be the stationary ones
            learner._policy = ContextualPolicy("none", 1.0, m, d)
        return learner
    return run_queue(QueueNetworkConfig(rates=(0.4, 0.3)), (*TWO, "lqf"), build, 6_000, seed, record_every=50)


@pytest.mark.parametrize("variant", ["robust", "paper"])
def test_none_is_the_stationary_mixture_bit_for_bit(variant: str) -> None:
    settings = {"variant": variant, "theta_init": [0.3, 0.0, -0.2], "actor_step_size": 0.5}
    plain = _run(settings)
    named = _run({**settings, "policy_features": "none"})
    via_contextual = _run(settings, through_contextual_code=True)
    for other in (named, via_contextual):
        np.testing.assert_array_equal(plain.probabilities, other.probabilities)
        np.testing.assert_array_equal(plain.costs, other.costs)
    assert np.ptp(plain.probabilities[:, 0]) > 0.01  # it learned, so the equality says something


def test_feature_kinds_and_their_sizes() -> None:
    states = np.array([[2.0, 4.0, 6.0]])
    np.testing.assert_array_equal(make_policy_features("none", 3, 2.0)(states), [[1.0]])
    np.testing.assert_array_equal(make_policy_features("bias_state", 3, 2.0)(states), [[1.0, 1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(make_policy_features("fields:2,0", 3, 2.0)(states), [[1.0, 3.0, 1.0]])
    quadratic = make_policy_features("bias_quadratic", 2, 2.0)(np.array([[2.0, 4.0]]))
    np.testing.assert_array_equal(quadratic, [[1.0, 1.0, 2.0, 1.0, 2.0, 4.0]])
    assert [policy_feature_dim(k, 3) for k in ("none", "bias_state", "bias_quadratic", "fields:1")] == [1, 4, 10, 2]


@pytest.mark.parametrize("spec, message", [
    ("bias", "policy_features must be one of"), ("fields:a", "fields:<i>"), ("fields:0,0", "distinct"),
    ("fields:5", "names field 5, but the state has 2"),
])
def test_bad_policy_features_are_refused_naming_them(spec: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        build_acil("nac", 2, 2, {"policy_features": spec})


def test_bad_scale_and_theta_init_are_refused() -> None:
    with pytest.raises(ValueError, match="policy_feature_scale must be a positive finite number"):
        build_acil("nac", 2, 2, {"policy_features": "bias_state", "policy_feature_scale": 0.0})
    with pytest.raises(ValueError, match=r"2 \(the bias column\) or 6 \(all of Theta, 2 x 3\)"):
        build_acil("nac", 2, 2, {"policy_features": "bias_state", "theta_init": [1.0, 2.0, 3.0]})


@pytest.mark.parametrize("algorithm", ["spge", "exp3", "fixed"])
def test_stationary_learners_refuse_a_contextual_policy(algorithm: str) -> None:
    make_learner(algorithm, 2, 2, {"policy_features": "none"})  # stationary: accepted
    # a contextual policy is a setting of the actor-critic learners only: refused as another algorithm's
    with pytest.raises(ValueError, match=rf"{algorithm} does not take policy_features \(a setting of nac, ac\)"):
        make_learner(algorithm, 2, 2, {"policy_features": "bias_state"})


def test_contextual_checkpoint_round_trip_and_refusals() -> None:
    settings = {"policy_features": "bias_state", "policy_feature_scale": 5.0, "theta_init": [1.4, 0.0]}
    original = build_acil("nac", 2, 2, settings)
    rng = np.random.default_rng(0)
    transitions = [(rng.integers(0, 9, 2).astype(float), int(rng.integers(2)), -float(rng.integers(0, 20)),
                    rng.integers(0, 9, 2).astype(float)) for _ in range(1_000)]
    for t in transitions[:613]:
        original.observe(*t)
    saved = json.loads(json.dumps(original.state_dict()))
    assert len(saved["theta"]) == 6 and saved["fingerprint"]["policy_features"] == "bias_state"
    restored = build_acil("nac", 2, 2, settings)
    restored.load_state_dict(saved)
    for t in transitions[613:]:
        original.observe(*t)
        restored.observe(*t)
    np.testing.assert_array_equal(original.theta, restored.theta)
    assert original.actor_updates > 0 and np.ptp(original.theta[[1, 2, 4, 5]]) > 0  # the state columns moved

    stationary = build_acil("nac", 2, 2, {}).state_dict()
    with pytest.raises(ValueError, match="policy_features 'none' \\(this learner: 'bias_state'\\)"):
        build_acil("nac", 2, 2, settings).load_state_dict(stationary)
    legacy = {**stationary, "fingerprint": {k: v for k, v in stationary["fingerprint"].items()
                                            if not k.startswith("policy_")}}
    with pytest.raises(ValueError, match="policy_features 'none'"):
        build_acil("nac", 2, 2, settings).load_state_dict(legacy)  # written before contextual policies existed
    build_acil("nac", 2, 2, {}).load_state_dict(legacy)
    with pytest.raises(ValueError, match="policy_features 'bias_state' \\(this learner: 'none'\\)"):
        build_acil("nac", 2, 2, {}).load_state_dict(saved)
    with pytest.raises(ValueError, match="policy_feature_scale 5.0 \\(this learner: 2.0\\)"):
        build_acil("nac", 2, 2, {**settings, "policy_feature_scale": 2.0}).load_state_dict(saved)
    # a consistent file of another Theta shape (every per-weight field cut to 4): refused on its size
    kesten = {k: v[:4] for k, v in saved["addons"].get("kesten", {}).items()}
    addons = {**saved["addons"], **({"kesten": kesten} if kesten else {})}
    short = {**saved, "theta": saved["theta"][:4], "output_theta": saved["output_theta"][:4], "addons": addons}
    with pytest.raises(ValueError, match="theta has 4 weights, this learner's Theta 2 x 3"):
        build_acil("nac", 2, 2, settings).load_state_dict(short)


def test_controllers_added_keep_each_kept_row_of_theta() -> None:
    from improper_ros.core.mixer_core import carry_over_theta

    theta = np.array([1.0, 0.5, -0.5, 3.0, 0.1, 0.3])  # rows a, b of a 2 x 3 Theta
    assert carry_over_theta(theta, ["a", "b"], ["b", "c", "a"]) == [3.0, 0.1, 0.3, 2.0, 0.3, -0.1, 1.0, 0.5, -0.5]
    learner = build_acil("nac", 2, 2, {"policy_features": "bias_state"})
    learner.resize(carry_over_theta(learner.theta, ["a", "b"], ["a", "b", "c"]))
    assert learner.num_controllers == 3 and learner.probabilities(np.array([1.0, 2.0])).shape == (3,)
