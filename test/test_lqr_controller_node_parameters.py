"""lqr_controller designs K_opt +/- Delta from parameters and rejects bad ones."""

from __future__ import annotations

import os

import numpy as np
import pytest
from requirements import require

rclpy = require("rclpy")
from rclpy.parameter import Parameter  # noqa: E402

from improper_ros.nodes.lqr_controller_node import LqrControllerNode  # noqa: E402
from improper_ros.policies.lqr import (  # noqa: E402
    CartpoleModel,
    linearised_model,
    lqr_gain,
    perturbed_gain,
)

pytestmark = pytest.mark.ros


@pytest.fixture
def node(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", str(os.getpid() % 20 + 80))
    rclpy.init()
    lqr = LqrControllerNode()
    yield lqr
    lqr.destroy_node()
    rclpy.try_shutdown()


def test_gain_is_dare_then_perturbed_then_explicit(node) -> None:
    optimal = lqr_gain(linearised_model(CartpoleModel(), 0.02))
    np.testing.assert_allclose(node.controller.gain, optimal)
    results = node.set_parameters([
        Parameter("perturbation_scale", value=0.7),
        Parameter("perturbation_sign", value=-1),
        Parameter("seed", value=11),
    ])
    assert all(r.successful for r in results)
    np.testing.assert_allclose(node.controller.gain, perturbed_gain(optimal, 0.7, -1, 11))
    assert node.set_parameters([Parameter("gain", value=[1.0, 2.0, 3.0, 4.0])])[0].successful
    np.testing.assert_allclose(node.controller.gain, [1.0, 2.0, 3.0, 4.0])


def test_absolute_perturbation_gives_the_tables_paper_point_gains(node) -> None:
    """The table's K1/K2 at the paper point (absolute std 5.0, seed 446) from the node's own parameters."""
    from improper_ros.envs.cartpole import CartpoleEnv
    from improper_ros.experiments.paper.cartpole_operating_points import PAPER_DELTA
    from improper_ros.experiments.paper.cartpole_table import design_gains

    with CartpoleEnv() as env:
        table = design_gains(env, PAPER_DELTA)
        inertia = env.model().pole_inertia
    for sign, name in ((1, "K1"), (-1, "K2")):
        results = node.set_parameters([
            Parameter("pole_inertia", value=inertia),
            Parameter("perturbation", value="absolute"),
            Parameter("perturbation_scale", value=PAPER_DELTA.scale),
            Parameter("perturbation_sign", value=sign),
            Parameter("seed", value=PAPER_DELTA.seed),
        ])
        assert all(r.successful for r in results)
        np.testing.assert_allclose(node.controller.gain, table[name], rtol=1e-6)


def test_unknown_perturbation_is_rejected_and_keeps_the_gain(node) -> None:
    before = node.controller.gain.copy()
    result = node.set_parameters([Parameter("perturbation", value="multiplicative")])[0]
    assert not result.successful and "perturbation" in result.reason
    np.testing.assert_allclose(node.controller.gain, before)


def test_bad_cost_is_rejected_with_a_reason_and_keeps_the_gain(node) -> None:
    before = node.controller.gain.copy()
    result = node.set_parameters([Parameter("q_diag", value=[1.0, 1.0])])[0]
    assert not result.successful and "q_diag" in result.reason
    np.testing.assert_allclose(node.controller.gain, before)
