"""queue_sim's cross-parameter checks: what no single descriptor can say.

The arrival rates must give one rate in [0, 1] per queue of the chosen network (and so must
`rates_after` when `switch_at` starts them); QueueNetwork would otherwise refuse them with a
message about a schedule, naming no parameter.
"""

from __future__ import annotations

from collections.abc import Sequence

from improper_ros.envs.queues import NETWORKS
from improper_ros.nodes.checked_parameters import CheckedParameters


def network_queues(network: str) -> int:
    """How many queues the network's schedules serve."""
    return 1 + max(queue for schedule in NETWORKS[network] for queue in schedule)


def rates_problem(rates: Sequence[float], queues: int) -> str | None:
    """What is wrong with `rates` for `queues` queues, None when nothing is."""
    if len(rates) != queues:
        return f"{len(rates)} rates for {queues} queues"
    bad = [r for r in rates if not 0.0 <= r <= 1.0]
    return f"{bad[0]:g} is not a probability" if bad else None


def check_queue_sim_parameters(node: CheckedParameters) -> None:
    """StartupParameterError naming the parameter, its value and what the network allows."""
    network = node.get_parameter("network").value
    queues = network_queues(network)
    allowed = f"{queues} arrival rates in [0, 1], one per queue of network {network!r}"
    names = ["rates"] + (["rates_after"] if node.get_parameter("switch_at").value >= 0 else [])
    for name in names:
        problem = rates_problem(list(node.get_parameter(name).value), queues)
        if problem:
            raise node.parameter_error(name, problem, allowed)
