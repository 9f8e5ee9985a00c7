"""evaluate.convergence.enter_and_hold: credit only an entry into the band that is then held."""

from __future__ import annotations

import numpy as np

from improper_ros.evaluate.convergence import enter_and_hold, median_steps

STEPS = list(range(0, 2100, 100))
TARGET = (0.5, 0.5)


def _mixtures(p: np.ndarray) -> np.ndarray:
    return np.stack([p, 1 - p], axis=1)


def test_a_start_inside_the_band_is_not_credited() -> None:
    still = _mixtures(np.full(len(STEPS), 0.5))
    assert enter_and_hold(STEPS, still, TARGET) == enter_and_hold(STEPS, still, TARGET, window=300)
    assert enter_and_hold(STEPS, still, TARGET).hit is None
    assert enter_and_hold(STEPS, still, TARGET).started_inside


def test_hit_is_the_entry_that_holds_to_the_end_or_for_the_window() -> None:
    p = np.clip(0.9 - 0.05 * np.arange(len(STEPS)), 0.5, 1.0)  # 0.55 at step 700 is not < 0.05 off
    assert enter_and_hold(STEPS, _mixtures(p), TARGET).hit == 800
    blip = p.copy()
    blip[12] = 0.9  # leaves the band at step 1200
    assert enter_and_hold(STEPS, _mixtures(blip), TARGET).hit == 1300  # to the end: after the blip
    assert enter_and_hold(STEPS, _mixtures(blip), TARGET, window=300).hit == 800  # 800..1100 held
    assert enter_and_hold(STEPS, _mixtures(blip), TARGET, window=400).hit == 1300
    assert enter_and_hold(STEPS, _mixtures(p), TARGET, start=0, end=500).hit is None  # the phase ended first
    assert enter_and_hold(STEPS, _mixtures(blip), TARGET, start=1200).hit == 100  # counted from the start


def test_leaving_at_the_last_checkpoint_is_no_convergence() -> None:
    p = np.clip(0.9 - 0.05 * np.arange(len(STEPS)), 0.5, 1.0)
    p[-1] = 0.8
    assert enter_and_hold(STEPS, _mixtures(p), TARGET).hit is None


def test_entering_at_the_last_checkpoint_holds_nothing() -> None:
    p = np.full(len(STEPS), 0.8)
    p[-1] = 0.5
    assert enter_and_hold(STEPS, _mixtures(p), TARGET).hit is None
    assert enter_and_hold(STEPS, _mixtures(p), TARGET, window=500).hit is None
    p[-4:] = 0.5  # from 1,700: before the phase's last tenth (1,800-2,000)
    assert enter_and_hold(STEPS, _mixtures(p), TARGET).hit == 1700


def test_median_counts_a_run_that_never_got_there_as_infinite() -> None:
    assert median_steps([100, None, 300]) == 300
    assert median_steps([100, None, None]) is None
    assert median_steps([]) is None


def test_an_entry_in_the_phase_s_last_tenth_is_not_credited() -> None:
    steps = list(range(0, 10_100, 100))  # a phase of 10,000 steps: entries from 9,000 on are late
    p = np.full(len(steps), 0.8)
    p[91:] = 0.5  # inside from 9,100 to the end: held, but only for the last 900 steps
    assert enter_and_hold(steps, _mixtures(p), TARGET).hit is None
    p[89:] = 0.5  # from 8,900: early enough
    assert enter_and_hold(steps, _mixtures(p), TARGET).hit == 8_900
    assert enter_and_hold(steps, _mixtures(p), TARGET, window=500).hit == 8_900
