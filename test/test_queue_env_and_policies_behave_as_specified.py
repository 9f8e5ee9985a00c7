"""Queue network dynamics and the base schedulers on hand-checkable cases."""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.envs.queues import PATH4_SCHEDULES, QueueNetwork, QueueNetworkConfig, RatePhase, path_graph_schedules
from improper_ros.policies.queue_policies import make_queue_policy


def test_bernoulli_arrival_rate():
    env = QueueNetwork(QueueNetworkConfig(rates=(0.3, 0.0), buffer=10**6), seed=1)
    n = 40_000
    for _ in range(n):
        env.step(2)  # serve nothing: queue length counts arrivals
    assert env.queues[1] == 0
    assert env.queues[0] / n == pytest.approx(0.3, abs=4 * np.sqrt(0.3 * 0.7 / n))


def test_service_drains_one_packet_and_never_goes_negative():
    env = QueueNetwork(QueueNetworkConfig(rates=(0.0, 0.0)), seed=0)
    env.queues = [2, 1]
    assert env.step(0) == (-2.0, [1, 1])
    assert env.step(0) == (-1.0, [0, 1])
    assert env.step(0) == (-1.0, [0, 1])  # serving an empty queue does nothing
    assert env.step(1) == (0.0, [0, 0])


def test_buffer_caps_queues():
    env = QueueNetwork(QueueNetworkConfig(rates=(1.0, 1.0), buffer=3), seed=0)
    for _ in range(10):
        reward, queues = env.step(2)
    assert queues == [3, 3] and reward == -6.0
    with pytest.raises(ValueError, match="buffer"):
        QueueNetwork(QueueNetworkConfig(rates=(0.5, 0.5), buffer=0))


def test_bad_schedule_index_and_bad_configs_are_errors():
    env = QueueNetwork(QueueNetworkConfig(rates=(0.1, 0.1)))
    for action in (-1, 3):
        with pytest.raises(ValueError, match="schedule index"):
            env.step(action)
    with pytest.raises(ValueError, match="outside"):
        QueueNetwork(QueueNetworkConfig(rates=(0.1, 0.1), schedules=((0,), (2,))))
    with pytest.raises(ValueError, match="rates"):
        QueueNetwork(QueueNetworkConfig(rates=(0.1, 1.5)))


def test_rate_switch_takes_effect_at_its_slot():
    config = QueueNetworkConfig(rates=(1.0, 0.0), buffer=10**6, rate_changes=(RatePhase(5, (0.0, 1.0)),))
    env = QueueNetwork(config)
    for _ in range(5):
        env.step(2)
    assert env.queues == [5, 0] and env.rates == (1.0, 0.0)
    env.step(2)
    assert env.queues == [5, 1] and env.rates == (0.0, 1.0)


def test_arrivals_depend_only_on_the_seed():
    def arrivals(actions):
        env = QueueNetwork(QueueNetworkConfig(rates=(0.4, 0.4), buffer=10**6), seed=9)
        served = []
        for a in actions:
            before = list(env.queues)
            _, after = env.step(a)
            served.append([after[i] - max(before[i] - (i in env.schedules[a]), 0) for i in range(2)])
        return served
    assert arrivals([0] * 500) == arrivals([1, 2] * 250)


def test_path4_schedules_are_the_papers_independent_sets():
    paper = {(), (0,), (1,), (2,), (3,), (0, 2), (1, 3), (0, 3)}  # {}, {1},{2},{3},{4},{1,3},{2,4},{1,4}
    assert set(PATH4_SCHEDULES) == paper and len(PATH4_SCHEDULES) == len(paper)
    assert set(path_graph_schedules(4)) == paper


SCHEDULES = PATH4_SCHEDULES


def _index(members):
    return SCHEDULES.index(members)


def test_serve_policies_ignore_the_state():
    assert make_queue_policy("serve:1", SCHEDULES)([0, 0, 0, 0]) == _index((1,))
    assert make_queue_policy("serve:0+2", SCHEDULES)([0, 9, 0, 9]) == _index((0, 2))
    with pytest.raises(ValueError, match="independent set"):
        make_queue_policy("serve:0+1", SCHEDULES)
    with pytest.raises(ValueError):
        make_queue_policy("serve:x", SCHEDULES)
    with pytest.raises(ValueError):
        make_queue_policy("fifo", SCHEDULES)


def test_max_weight_picks_largest_backlog_set():
    policy = make_queue_policy("max_weight", SCHEDULES, tie_break="first")
    assert policy([5, 1, 1, 5]) == _index((0, 3))  # 10 beats {0,2}=6, {1,3}=6
    assert policy([1, 6, 1, 1]) == _index((1, 3))  # 7
    assert policy([0, 0, 3, 0]) == _index((2,))  # first of the tied {2}, {0,2}


def test_lqf_serves_longest_then_compatible_longest():
    policy = make_queue_policy("lqf", SCHEDULES, tie_break="first")
    assert policy([1, 6, 5, 2]) == _index((1, 3))  # longest is 1, then 3 is the only compatible
    assert policy([4, 0, 3, 0]) == _index((0, 2))
    assert policy([0, 0, 0, 0]) == _index(())
    two = make_queue_policy("lqf", ((0,), (1,), ()), tie_break="first")
    assert two([2, 5]) == 1 and two([5, 2]) == 0 and two([0, 0]) == 2


def test_mer_counts_non_empty_queues_with_tie_breaks():
    queues = [1, 7, 0, 1]  # {0,3} and {1,3} both have two non-empty queues
    assert make_queue_policy("mer", SCHEDULES, tie_break="first")(queues) == _index((1, 3))
    assert make_queue_policy("mer", SCHEDULES, tie_break="max_weight")(queues) == _index((1, 3))
    queues = [7, 1, 0, 1]  # ties {0,3} (8) and {1,3} (2): first-listed is {1,3}, max_weight takes {0,3}
    assert make_queue_policy("mer", SCHEDULES, tie_break="first")(queues) == _index((1, 3))
    assert make_queue_policy("mer", SCHEDULES, tie_break="max_weight")(queues) == _index((0, 3))
    rand = make_queue_policy("mer", SCHEDULES, tie_break="random", seed=0)
    picks = {rand(queues) for _ in range(200)}
    assert picks == {_index((1, 3)), _index((0, 3))}
    with pytest.raises(ValueError, match="tie_break"):
        make_queue_policy("mer", SCHEDULES, tie_break="coin")
