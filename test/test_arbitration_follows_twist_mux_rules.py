"""core/arbitration.py against twist_mux 4.x's rules, on a fake clock (seconds as plain floats).

The configuration is twist_mux's test/system_config.yaml: inputs with
priorities 5/1/10 and timeouts 0.7/0/0.3, locks at 255 (timeout 0.5) and 10
(timeout 0). As in twist_mux's launch test, lock_1 (the 255 lock) is fed
"false" unless a case stops it.
"""

from __future__ import annotations

import pytest

from improper_ros.core.arbitration import MIXTURE, Arbiter, Hold, Source

INPUTS = [Source("input1", "vel_1", 0.7, 5), Source("input2", "vel_2", 0.0, 1), Source("input3", "vel_3", 0.3, 10)]
LOCKS = [Source("emergency_255", "lock_1", 0.5, 255), Source("emergency_10", "lock_2", 0.0, 10)]


def twist_mux(zero_on_lock: bool = False, mixture_priority: int | None = None) -> Arbiter:
    arbiter = Arbiter(INPUTS, LOCKS, mixture_priority, zero_on_lock)
    arbiter.on_lock("emergency_255", False, 0.0)
    return arbiter


def test_nothing_is_forwarded_without_input_but_a_timeout_0_input_holds_its_place() -> None:
    arbiter = twist_mux()
    # input2 never expires (timeout 0), so it is the unmasked winner before it ever speaks
    assert arbiter.winner(0.1) == "input2"
    assert not arbiter.masked("input2", 0.1) and arbiter.masked("input1", 0.1), "inputs with a timeout start expired"


def test_one_input_is_forwarded() -> None:
    arbiter = twist_mux()
    assert arbiter.on_input("input1", 0.1)
    assert arbiter.on_input("input1", 0.3)


def test_higher_priority_takes_over_then_falls_back_after_its_timeout() -> None:
    arbiter = twist_mux()
    assert arbiter.on_input("input1", 0.0)
    assert arbiter.on_input("input3", 0.05)
    assert not arbiter.on_input("input1", 0.2), "input3 (10) holds over input1 (5)"
    assert not arbiter.on_input("input1", 0.3), "input3 is 0.25 s old: within its timeout"
    assert arbiter.on_input("input1", 0.4), "input3 silent for more than its 0.3 s: back to input1"


def test_lock_masks_lower_priorities_but_not_its_own() -> None:
    arbiter = twist_mux()
    arbiter.on_lock("emergency_10", True, 0.0)
    assert arbiter.lock_priority(0.0) == 10
    assert not arbiter.on_input("input1", 0.1), "priority 5 < lock 10: masked"
    assert arbiter.on_input("input3", 0.1), "priority 10 == lock 10: not masked"
    arbiter.on_lock("emergency_10", False, 0.2)
    assert arbiter.on_input("input1", 0.5), "released (input3 expired at 0.4)"


def test_expired_lock_masks_everything() -> None:
    arbiter = twist_mux()
    arbiter.on_lock("emergency_255", False, 1.0)
    assert arbiter.on_input("input3", 1.4)
    assert not arbiter.on_input("input3", 1.51), "lock_1 silent for more than 0.5 s: engaged at 255"
    assert arbiter.winner(1.6) is None, "not even the timeout-0 input2 survives"
    never_heard = Arbiter(INPUTS, LOCKS)
    assert never_heard.lock_priority(0.0) == 255, "a lock with a timeout is engaged until its publisher speaks"


def test_zero_on_lock_brakes_once_when_a_lock_masks_the_active_input() -> None:
    arbiter = twist_mux(zero_on_lock=True)
    arbiter.on_input("input1", 0.0)
    assert arbiter.refresh(0.0).current == "input1"
    arbiter.on_lock("emergency_10", True, 0.1)
    change = arbiter.refresh(0.1)
    assert change.previous == "input1" and change.brake
    assert arbiter.refresh(0.15) is None, "one zero, not one per check"
    assert not arbiter.on_input("input1", 0.2)
    assert arbiter.refresh(0.2) is None


def test_no_brake_on_expiry_or_without_zero_on_lock() -> None:
    braking = twist_mux(zero_on_lock=True)
    braking.on_input("input3", 0.0)
    braking.refresh(0.0)
    change = braking.refresh(0.5)  # input3 expired: a fall-back, not a lock
    assert change.previous == "input3" and not change.brake
    plain = twist_mux()
    plain.on_input("input1", 0.0)
    plain.refresh(0.0)
    plain.on_lock("emergency_10", True, 0.1)
    assert not plain.refresh(0.1).brake


def test_priority_0_never_wins_and_equal_priorities_go_to_the_first_name() -> None:
    arbiter = Arbiter([Source("b", "b", 0.0, 7), Source("a", "a", 0.0, 7), Source("z", "z", 0.0, 0)], [])
    assert arbiter.winner(0.0) == "a"
    only_zero = Arbiter([Source("z", "z", 0.5, 0)], [])
    assert not only_zero.on_input("z", 0.0), "twist_mux searches strictly above priority 0"
    assert Source("x", "x", 0.0, 300).clamped_priority == 255 and Source("x", "x", 0.0, -4).clamped_priority == 0


def test_mixture_is_one_input_that_loses_ties_and_says_who_holds_it() -> None:
    arbiter = Arbiter([Source("joy", "joy", 0.5, 100), Source("nav", "nav", 0.5, 10)],
                      [Source("stop", "stop", 0.0, 50)], mixture_priority=10)
    assert arbiter.winner(0.0, mixture_fresh=True) == MIXTURE
    assert arbiter.mixture_hold(0.0, True) is None
    assert arbiter.on_input("nav", 0.0, mixture_fresh=True), "a configured input wins the tie"
    assert arbiter.mixture_hold(0.1, True) == Hold("overridden", "nav")
    assert arbiter.on_input("joy", 0.2, mixture_fresh=True)
    assert str(arbiter.mixture_hold(0.3, True)) == "overridden by joy"
    assert arbiter.mixture_hold(0.8, True) is None, "both expired: back to the mixture"
    arbiter.on_lock("stop", True, 0.9)
    assert str(arbiter.mixture_hold(0.9, True)) == "masked by stop"
    assert arbiter.winner(1.0, mixture_fresh=False) is None


def test_bad_configurations_are_refused() -> None:
    with pytest.raises(ValueError, match="unique"):
        Arbiter([Source("a", "x", 0.0, 1), Source("a", "y", 0.0, 2)], [])
    with pytest.raises(ValueError, match="mixture"):
        Arbiter([Source(MIXTURE, "x", 0.0, 1)], [], mixture_priority=5)
    with pytest.raises(ValueError, match="never wins"):
        Arbiter([], [], mixture_priority=0)


def test_zero_on_lock_brakes_the_mixture_too() -> None:
    arbiter = Arbiter([], [Source("stop", "stop", 0.0, 50)], mixture_priority=10, zero_on_lock=True)
    assert arbiter.refresh(0.0, mixture_fresh=True).current == MIXTURE
    arbiter.on_lock("stop", True, 0.1)
    change = arbiter.refresh(0.1, mixture_fresh=True)
    assert change.previous == MIXTURE and change.current is None and change.brake
