"""MixerCore without ROS, timer mode: the tick chooses a controller, and that controller's own messages go out.

Two controllers at their own rates (31 Hz and 23 Hz, never in phase with the 20 Hz ticks):

- `forwarding: on_arrival` (default): behind a one-hot mixture the output is the controller's own
  message stream, every message once and in order, from the first tick on (as it reaches the actuator
  alone); behind (0.5, 0.5) every message forwarded between two ticks is the earlier tick's controller's,
  each labelled with that tick, and a tick sends its controller's latest message only after a switch.
  The learner still gets one transition per tick.
- `forwarding: per_tick` (sample-and-hold, the old behaviour): one message per tick, the latest, so a
  31 Hz controller loses about a third of its messages and repeats none.
- An override that takes the mixture over mid-tick stops the arrivals at once; that tick is not learned.
"""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.arbitration import Hold
from improper_ros.core.baselines import FixedMixture
from improper_ros.core.mixer_core import MixerCore

TICK = 0.05
RATES = {"a": 31.0, "b": 23.0}
SECONDS = 20.0


class Recording(FixedMixture):
    def __init__(self, probabilities):
        super().__init__(probabilities, len(probabilities))
        self.ticks: list[int] = []

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False):
        self.ticks.append(int(state[0]))


def events() -> list[tuple[float, int, str, object]]:
    """(time, order at equal times, kind, payload): messages numbered per controller, ticks, a reward per tick."""
    out = [((k + 1) * TICK, 1, "tick", k) for k in range(int(SECONDS / TICK))]
    out += [((k + 1) * TICK + 0.01, 2, "reward", -1.0) for k in range(int(SECONDS / TICK))]
    for name, hz in RATES.items():
        out += [(0.003 + k / hz, 0, "command", (name, f"{name}{k}")) for k in range(int(SECONDS * hz))]
    return sorted(out, key=lambda e: (e[0], e[1]))


def run(probabilities, forwarding="on_arrival", gate=None):
    """Returns the core and every message it put out: (time, command, tick it belongs to, at the tick)."""
    core = MixerCore(list(RATES), Recording(probabilities), seed=4, command_timeout=0.2, lockstep=False,
                     forwarding=forwarding, gate=gate)
    out, decided = [], {}
    for now, _, kind, payload in events():
        if kind == "tick":
            decision = core.on_timer(np.array([float(payload)]), now)
            if decision is not None:
                decided[decision.tick] = decision.controller
        elif kind == "reward":
            core.on_reward(payload)
            continue
        else:
            decision = core.on_command(*payload, now)
        if decision is not None and decision.command is not None:
            out.append((now, decision.command, decision.tick, not decision.arrival))
    return core, out, decided


def test_a_one_hot_mixture_passes_its_controllers_stream_through_unchanged() -> None:
    core, out, _ = run([1.0, 0.0])
    sent = [command for _, command, _, _ in out]
    # the first tick (0.05 s) sends the latest message before it, a1; every later one goes out as it arrives
    first = int((TICK - 0.003) * RATES["a"])
    assert sent == [f"a{k}" for k in range(first, int(SECONDS * RATES["a"]))] and sent[0] == "a1"
    assert sum(at_tick for *_, at_tick in out) == 1
    assert core.counters.messages_forwarded == len(sent) and core.counters.stale_forwarded == 0
    assert core.counters.forwarded == int(SECONDS / TICK), "one decision per tick"


def test_sample_and_hold_is_kept_as_the_per_tick_option() -> None:
    core, out, _ = run([1.0, 0.0], forwarding="per_tick")
    sent = [command for _, command, _, _ in out]
    assert len(sent) == int(SECONDS / TICK) and all(at_tick for *_, at_tick in out)
    assert len(set(sent)) == len(sent), "the latest message of a 31 Hz controller is new at every 20 Hz tick"
    assert len(sent) < 0.7 * SECONDS * RATES["a"], "a third of the controller's messages never go out"


def test_between_two_ticks_only_the_earlier_ticks_controller_is_forwarded() -> None:
    core, out, decided = run([0.5, 0.5])
    learner = core.learner
    assert len(out) > 0.9 * SECONDS * 27, "about the mean of both rates"
    for now, command, tick, _ in out:
        assert int(np.floor(now / TICK + 1e-9)) - 1 == tick, "labelled with the tick it was forwarded in"
        assert command[0] == core.controllers[decided[tick]], f"{command} went out in tick {tick}"
    switches = {t for t in decided if t > 0 and decided[t] != decided[t - 1]}
    assert {tick for _, _, tick, at_tick in out if at_tick} == switches | {0}
    assert switches and len(switches) == core.counters.switches
    assert learner.ticks == list(range(int(SECONDS / TICK) - 1)), "one transition per tick, in order"


def test_an_override_mid_tick_stops_the_arrivals_and_its_tick_is_not_learned() -> None:
    """The joystick holds the mixture from 5.02 s to 6.02 s (its timeout after its last message): in tick 99
    (5.00 s to 5.05 s) and up to tick 119 (6.00 s)."""
    joystick = Hold("overridden", "joystick")
    core, out, decided = run([1.0, 0.0], gate=lambda now: joystick if 5.02 <= now <= 6.02 else None)
    assert any(5.0 <= now < 5.02 for now, *_ in out), "a message went out in tick 99 before the override"
    assert not any(5.02 <= now <= 6.02 for now, *_ in out)
    assert 99 in decided and 99 not in core.learner.ticks and 98 in core.learner.ticks
    assert not any(99 <= t <= 119 for t in core.learner.ticks) and 120 in core.learner.ticks


def test_an_unknown_forwarding_is_refused() -> None:
    with pytest.raises(ValueError, match="forwarding 'sometimes' is not one of on_arrival, per_tick"):
        MixerCore(["a"], FixedMixture([1.0], 1), lockstep=False, forwarding="sometimes")
