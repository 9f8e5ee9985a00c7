"""Fuzz ACIL.observe with finite but extreme transitions: theta and w never leave the floats.

The adapters let any finite number through, and 1e300 squared by the
quadratic features is inf; the learner's divergence guards (critic reset,
actor step skipped) must keep theta, w and pi finite whatever arrives.

The paper variant has no trust region, so a reward near the float maximum
gives a theta step at the edge of the floats; the actor's guard skips a step
whose theta is not finite, and the float-maximum case below is its regression
test. The stream fuzz of the
paper variant stays below 1e150; the robust variant (the package default) is
fuzzed up to the float maximum.
"""

from __future__ import annotations

import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from improper_ros.core.acil_addons import ADDON_NAMES, KestenGain
from improper_ros.core.acil_variants import build_acil

FUZZ = settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])

MAX = 1.7976931348623157e308
EXTREME = st.sampled_from([0.0, 5e-324, 1e-300, 1e150, -1e150, 1e300, -1e300, MAX, -MAX])
VALUE = st.one_of(st.floats(-10.0, 10.0), EXTREME, st.floats(-MAX, MAX))
BELOW_1E150 = st.one_of(
    st.floats(-10.0, 10.0), st.sampled_from([0.0, 5e-324, 1e-300, 1e100, -1e100]), st.floats(-1e150, 1e150)
)
STATE_DIM = 2
NUM_CONTROLLERS = 3


@st.composite
def transitions(draw: st.DrawFn, value: st.SearchStrategy[float]) -> tuple:
    state = np.array(draw(st.lists(value, min_size=STATE_DIM, max_size=STATE_DIM)))
    next_state = np.array(draw(st.lists(value, min_size=STATE_DIM, max_size=STATE_DIM)))
    controller = draw(st.integers(0, NUM_CONTROLLERS - 1))
    # the mixer passes the (possibly renormalised) probabilities it sampled with, or None
    weights = draw(st.none() | st.lists(st.floats(1e-6, 1.0), min_size=NUM_CONTROLLERS, max_size=NUM_CONTROLLERS))
    probs = None if weights is None else np.array(weights) / sum(weights)
    return state, controller, draw(value), next_state, probs, draw(st.booleans())


def run_and_check(algorithm: str, variant: str, features: str, stream: list) -> None:
    # short batches so that a 25-transition stream runs several critic and actor steps
    settings = {"variant": variant, "features": features, "actor_batch": 3, "critic_batch": 2, "critic_iterations": 2}
    if variant == "robust" and features != "quadratic":
        settings["robust_addons"] = [name for name in ADDON_NAMES if name != "quadratic"]
    learner = build_acil(algorithm, NUM_CONTROLLERS, STATE_DIM, settings)
    gains = [addon for addon in learner.addons if isinstance(addon, KestenGain)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # overflow inside the update is expected; its result is not
        for state, controller, reward, next_state, probs, done in stream:
            learner.observe(state, controller, reward, next_state, probs, done=done)
            assert np.all(np.isfinite(learner.theta)), learner.theta
            assert np.all(np.isfinite(learner.critic_weights())), learner.critic_weights()
            probabilities = learner.probabilities()
            assert np.all(np.isfinite(probabilities)) and abs(probabilities.sum() - 1.0) < 1e-9
            assert all(np.all(np.isfinite(addon.gain)) for addon in gains)


ALGORITHM = st.sampled_from(["nac", "ac"])
FEATURES = st.sampled_from(["identity", "buffer_scaled", "scaled", "quadratic", "bias"])


@FUZZ
@given(ALGORITHM, FEATURES, st.lists(transitions(VALUE), min_size=1, max_size=25))
def test_robust_variant_stays_finite_up_to_the_float_maximum(algorithm: str, features: str, stream: list) -> None:
    run_and_check(algorithm, "robust", features, stream)


@FUZZ
@given(ALGORITHM, FEATURES, st.lists(transitions(BELOW_1E150), min_size=1, max_size=25))
def test_paper_variant_stays_finite_below_1e150(algorithm: str, features: str, stream: list) -> None:
    run_and_check(algorithm, "paper", features, stream)


def test_paper_variant_survives_a_reward_at_the_float_maximum() -> None:
    zero = np.zeros(STATE_DIM)
    stream = [(zero, c, r, zero, None, False) for c, r in [(0, 0.0)] * 4 + [(0, MAX), (1, 0.0), (1, 0.0)]]
    run_and_check("nac", "paper", "identity", stream)
