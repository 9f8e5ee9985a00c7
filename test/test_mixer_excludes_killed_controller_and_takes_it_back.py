"""kill -9 one of three controllers mid-run: it is excluded within command_timeout + one tick,
no command of it is forwarded after that, and it is mixed in again once it is restarted.
With every controller dead the mixer goes silent and keeps running;
that mixer is given no message types and discovers them from the graph.

Each controller publishes a distinct constant, so the forwarded value names its source.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from requirements import require

require("rclpy")
from mixer_dds_harness import STATE_HZ, Harness, controller, domain_for, mixer  # noqa: E402

pytestmark = pytest.mark.ros

TIMEOUT = 0.3
TICK = 1.0 / 50.0
# DDS delivery to the mixer and from it to the test, on two shared cores under load
LATENCY = 0.2


def _log(logs: Path) -> str:
    return (logs / "mixer.log").read_text(errors="replace")


def test_killed_controller_is_excluded_then_rejoins(tmp_path: Path) -> None:
    domain = domain_for(0)
    harness = Harness(domain)
    processes = [controller(f"c{i}", i, domain, tmp_path) for i in range(3)]
    mix = mixer(domain, tmp_path, {"controllers": "[c0,c1,c2]", "command_timeout": str(TIMEOUT)})
    processes.append(mix)
    try:
        harness.wait_for_values({0, 1, 2}, since=0.0, timeout=20.0)
        processes[1].kill()
        killed = time.monotonic()
        excluded_by = killed + TIMEOUT + TICK + LATENCY
        # positive first: the live controllers are forwarded after the exclusion; then 100 ticks watched
        harness.wait_for_values({0, 2}, since=excluded_by, timeout=10.0)
        _, watched = harness.ticking(100)
        assert 1 not in harness.values_between(excluded_by, watched), "a stale controller's command was forwarded"
        with harness.lock:
            late = [(p, label) for t, p, label in harness.probabilities if t > excluded_by]
        # renormalised over the fresh ones: (1/2, 0, 1/2); on a loaded machine c0 or c2 may miss its own
        # timeout for a tick, and that tick is renormalised over the one left
        allowed = ([0.5, 0.0, 0.5], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
        assert late and all(label == "c0,c1,c2" and any(np.allclose(p, a, atol=1e-9) for a in allowed)
                            for p, label in late), "the learner must be told the renormalised probabilities used"
        assert sum(np.allclose(p, allowed[0], atol=1e-9) for p, _ in late) >= 0.9 * len(late)
        harness.wait_for(lambda: harness.diagnostic("fresh_c1") == "False", 3.0, "c1 reported stale")
        assert int(harness.diagnostic("stale_c1")) > 0
        harness.wait_for(lambda: "controller c1: no command on /controllers/c1/command" in _log(tmp_path), 6.0,
                         "the mixer's log names the stale controller")
        assert harness.diagnostic("stale_forwarded") == "0"

        (tmp_path / "restarted").mkdir()
        processes[1] = controller("c1", 1, domain, tmp_path / "restarted")
        restarted = time.monotonic()
        harness.wait_for_values({1}, since=restarted, timeout=15.0)
        assert harness.diagnostic("stale_forwarded") == "0"
        harness.wait_for(lambda: "controller c1 answers again" in _log(tmp_path), 3.0,
                         "the mixer's log says the controller is back")
        assert "controller c0: no command" not in _log(tmp_path), "a live controller was called stale"
        assert mix.alive()
    finally:
        for process in reversed(processes):
            process.stop()
        harness.close()


def test_all_controllers_dead_means_silence_not_a_crash(tmp_path: Path) -> None:
    domain = domain_for(1)
    harness = Harness(domain)
    processes = [controller(f"c{i}", i, domain, tmp_path) for i in range(2)]
    mix = mixer(
        domain,
        tmp_path,
        {
            "controllers": "[c0,c1]",
            "command_timeout": str(TIMEOUT),
            "command_type": "''",
            "state_type": "''",
        },
    )
    try:
        harness.wait_for_values({0, 1}, since=0.0, timeout=20.0)
        for process in processes:
            process.kill()
        dead = time.monotonic()
        harness.wait_for(lambda: harness.diagnostic("fresh_c0") == harness.diagnostic("fresh_c1") == "False", 5.0,
                         "diagnostics of the silence")
        # forwarded just before the kill; now a second of ticks, from one /diagnostics to a later one, all
        # silent, both counts from the same two messages (CI once counted 33 silent in >= 50 ticks, the
        # counts read from three messages; the failure now prints every count of the seconds watched)
        counts = ("ticks", "silent_ticks", "forwarded", "stale_forwarded", "masked_ticks", "overridden_ticks")
        since = time.monotonic()

        def silent_second() -> dict[str, int] | None:
            with harness.lock:
                history = [d for t, d in harness.diagnostics_history if t > since]
            for i, before in enumerate(history):
                for after in history[i + 1:]:
                    delta = {key: int(after[key]) - int(before[key]) for key in counts}
                    if delta["ticks"] >= STATE_HZ:
                        if delta["silent_ticks"] == delta["ticks"]:
                            return delta
                        seen.append(delta)
                        break
            return None
        seen: list[dict[str, int]] = []
        try:
            delta = harness.wait_for(silent_second, 15.0, "a second of ticks, all silent")
        except AssertionError as error:
            raise AssertionError(f"{error}; the seconds watched: {seen[-3:]}") from None
        assert delta["forwarded"] == delta["stale_forwarded"] == 0
        _, watched = harness.ticking(int(STATE_HZ))
        assert not harness.values_between(dead + TIMEOUT + TICK + LATENCY, watched), (
            "a dead controller's command was forwarded")
        assert mix.alive(), "the mixer must survive losing every controller"
        assert harness.diagnostic("stale_forwarded") == "0"
    finally:
        mix.stop()
        harness.close()


def test_a_misspelt_controller_is_named_in_the_log_and_the_rest_still_mixed(tmp_path: Path) -> None:
    """`controllers: [c0, nope]` with no `nope` node: a WARN names the topic nothing publishes on,
    and c0 alone is forwarded (the name may still come up later, so it is not refused)."""
    domain = domain_for(2)
    harness = Harness(domain)
    processes = [controller("c0", 0, domain, tmp_path)]
    processes.append(mixer(domain, tmp_path, {"controllers": "[c0,nope]", "command_timeout": str(TIMEOUT)}))
    try:
        harness.wait_for_values({0}, since=0.0, timeout=20.0)
        harness.wait_for(
            lambda: "controller nope: no command on /controllers/nope/command within 0.3 s "
            "(publishers in the graph: 0)" in _log(tmp_path),
            15.0, "the mixer's log names the missing controller's topic",
        )
        assert "controller c0: no command" not in _log(tmp_path)
        assert processes[-1].alive()
    finally:
        for process in reversed(processes):
            process.stop()
        harness.close()
