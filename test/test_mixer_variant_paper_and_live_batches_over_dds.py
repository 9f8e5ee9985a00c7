"""The mixer node honours `variant: paper` in every parameter, and lowered batch sizes never stall it.

Over DDS, through the mixer's parameter services: started with -p variant:=paper the learner
parameters are exactly the paper's (alpha 1e-4, beta 1e-3, lambda 0.1, B 50, H 30, T_c 20, phi
linear: s / buffer, no add-ons), and the start-up log names the one reading it runs differently
(restart: none); with -p actor_step_size:=0.01 on top alpha differs too, and the log names it.
Lowering critic_batch, actor_batch and critic_iterations of a running robust mixer keeps the
actor updating (its actor_updates in /diagnostics) with bounded pending transitions.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")
from mixer_dds_harness import Harness, controller, domain_for, mixer  # noqa: E402

pytestmark = pytest.mark.ros

PAPER = {
    "actor_step_size": 1e-4, "critic_step_size": 1e-3, "fisher_regularization": 0.1, "discount": 0.9,
    "actor_batch": 50, "critic_batch": 30, "critic_iterations": 20, "features": "buffer_scaled",
    "feature_scale": 1000.0, "critic_init": "zero", "output_iterate": "uniform", "robust_addons": [""],
}


def _values(harness: Harness) -> dict:
    return {name: harness.get_parameter(name) for name in PAPER}


def test_variant_paper_is_the_paper_in_every_parameter(tmp_path: Path) -> None:
    domain = domain_for(11)
    harness = Harness(domain)
    processes = [controller(f"c{i}", i, domain, tmp_path) for i in range(2)]
    try:
        for overrides, log in (({}, "paper.log"), ({"actor_step_size": "0.01"}, "alpha.log")):
            node = mixer(domain, tmp_path, {"controllers": "[c0,c1]", "algorithm": "nac", "variant": "paper",
                                            **overrides}, log_name=log)
            try:
                harness.wait_for(lambda: harness.get_client.service_is_ready(), 20.0, "the mixer's services")
                values = _values(harness)
                expected = {**PAPER, **{k: float(v) for k, v in overrides.items()}}
                assert values == expected, values
                assert harness.get_parameter("variant") == "paper"
            finally:
                node.stop()
            harness.wait_for(lambda: not harness.get_client.service_is_ready(), 10.0, "the mixer to go")
        paper_log, alpha_log = (tmp_path / "paper.log").read_text(), (tmp_path / "alpha.log").read_text()
        # the node runs restart: none, so it never claims "exactly" the paper: it names that reading
        assert "variant paper: differs from the paper's ACIL in: restart none (paper: rho)" in paper_log
        assert "exactly the paper" not in paper_log
        assert ("differs from the paper's ACIL in: actor_step_size 0.01 (paper: 0.0001); restart none (paper: rho)"
                in alpha_log)
        assert "no restarts to rho" in paper_log  # the one thing a mixer cannot do, said on its own line
    finally:
        for process in processes:
            process.stop()
        harness.close()


def test_lowering_batches_live_keeps_the_actor_updating(tmp_path: Path) -> None:
    """Measured here: two more actor updates 2.9, 2.0 and 1.9 s after the three changes (read from the
    1 Hz /diagnostics, at the harness's 50 rewards/s); the test allows 6 s for each."""
    domain = domain_for(12)
    harness = Harness(domain)
    processes = [controller(f"c{i}", i, domain, tmp_path) for i in range(2)]
    processes.append(mixer(domain, tmp_path, {"controllers": "[c0,c1]", "algorithm": "nac"}))
    try:
        harness.wait_for(lambda: float(harness.diagnostic("actor_updates") or 0) >= 1, 30.0, "a first actor update")
        for name, value in (("critic_batch", 5), ("actor_batch", 10), ("critic_iterations", 1)):
            assert harness.set_parameter(name, value) == (True, "")
            changed = time.monotonic()
            before = float(harness.diagnostics_since(changed)["actor_updates"])
            harness.wait_for(lambda b=before: float(harness.diagnostic("actor_updates") or 0) >= b + 2,
                             6.0, f"two actor updates after {name} = {value}")
            print(f"{name} = {value}: two actor updates {time.monotonic() - changed:.1f} s after the change")
            assert float(harness.diagnostic("pending")) <= 100  # never more than one (old) cycle
        settled = harness.diagnostics_since(time.monotonic() + 1.0, timeout=5.0)
        assert float(settled["pending"]) <= 15  # one cycle at the new sizes: H T_c + B = 5 + 10
        assert processes[-1].alive()
    finally:
        for process in reversed(processes):
            process.stop()
        harness.close()
