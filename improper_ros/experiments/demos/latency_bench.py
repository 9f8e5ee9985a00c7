"""State -> command latency and lock-step loop rate: bare relays vs the mixer with M = 1, 2, 4, 8, 16.

relay_mM relays one of M answering controllers: the same process load as
mixer_mM, so mixer_mM/relay_mM is the mixer's own cost (see CONFIGS). The
per-M table adds the mixer's own CPU per tick (from /proc, over the paced
phase); TARGETS are checked in the same run.
The override graph is the joystick path: a mixer learning over controller c1
whose twist_mux input on c0's topic (priority 100, timeout 0: it never
expires) pre-empts the mixture, so every command is an override message
forwarded from its own callback; override/relay_m2 is its cost at the same load.

Each graph runs as real processes on its own ROS domain: M queue controllers
(serve:0, one Int32 answer per state) and either `relay_node` (forwards
controller 0) or the mixer (samples among the M, forwards the chosen
answer). This process is the environment: it publishes a stamped JointState,
waits for `command`, and publishes a reward for the step, as a lock-step
simulator does.

All graphs are up at once (an idle graph costs nothing) and are measured in
ROUNDS interleaved turns, so that drift in the machine's load is shared by
all of them (see run_latency). Two phases per graph:
- paced: one state every 1/rate s; the round trip state -> command of each
  gives p50/p99/max; `missed` counts states answered later than the period
  (the slots skipped while waiting are not sent, and not counted);
- flat out: the next state goes out as soon as the command arrives; completed
  round trips per second are the maximum lock-step loop rate.

`add_latency_parser(bench_subparsers)` adds `improper-ros bench latency`;
bench/latency.py is the same as a script. bench/soak.py reuses the graph and
the driver for the long 1 kHz run.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Int32

from improper_ros.experiments.benchmarks.results_file import write_results
from improper_ros.experiments.demos.ros_processes import NodeProcess, parameter_args, stop_all
from improper_ros.nodes.hot_path import HotPathLoop, enable_hot_path

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
REPO_ROOT = Path(__file__).resolve().parents[3]
DOMAIN_BASE = 140  # 140-159 are this bench's (and the soak's) domains
READY_TIMEOUT = 30.0  # seconds for discovery and the first answered state on a loaded machine


@dataclass
class Graph:
    """Processes of one configuration under test; `target` is the process whose RSS the soak watches."""

    processes: list[NodeProcess]
    target: NodeProcess


def start_graph(kind: str, controllers: int, domain_id: int, log_dir: Path) -> Graph:
    """kind "relay" (controller 0 relayed), "mixer" (NAC over all controllers) or "override" (NAC over
    all but controller 0, whose topic is a twist_mux input above the mixture)."""
    # children must import this checkout, not whatever copy is installed in the venv
    os.environ["PYTHONPATH"] = os.pathsep.join([str(REPO_ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])
    names = [f"c{i}" for i in range(controllers)]
    processes = [
        NodeProcess(
            "queue_controller_node",
            ["-r", f"__node:=controller_{name}", "-p", f"name:={name}", "-p", "policy:=serve:0"],
            domain_id,
            log_dir / f"controller_{name}.log",
        )
        for name in names
    ]
    if kind == "relay":
        target = NodeProcess("relay_node", ["-p", f"controller:={names[0]}"], domain_id, log_dir / "relay.log")
    else:
        if kind == "override":
            mixed = names[1:]
            extra = {f"topics.{names[0]}.topic": f"controllers/{names[0]}/command", f"topics.{names[0]}.timeout": 0.0,
                     f"topics.{names[0]}.priority": 100}
        else:
            mixed, extra = names, {}
        parameters = {"controllers": f"[{','.join(mixed)}]", "algorithm": "nac", **extra}
        target = NodeProcess("mixer_node", parameter_args(parameters), domain_id, log_dir / "mixer.log")
    return Graph([*processes, target], target)


@dataclass
class Driver:
    """The environment side: publish a state, wait for its command, publish its reward."""

    domain_id: int
    context: Context = field(init=False)
    node: Node = field(init=False)
    loop: HotPathLoop = field(init=False)
    answered: int = 0

    def __post_init__(self) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id)
        # one driver per graph in this process: distinct names keep rosout publishers apart
        self.node = Node(f"latency_driver_{self.domain_id}", context=self.context)
        self.state_pub = self.node.create_publisher(JointState, "state", QOS)
        self.reward_pub = self.node.create_publisher(Float64, "reward", QOS)
        # the driver waits on its one subscription with the lean loop: an executor's spin_once with a
        # fresh timeout per call builds a generator and a Timer each time, CPU the graphs under test
        # would otherwise share with the harness on a 2-core machine
        group = enable_hot_path(self.node)
        self.node.create_subscription(Int32, "command", self._on_command, QOS, callback_group=group)
        self.loop = HotPathLoop(self.node, group, self.node.callback_lock)
        self.state = JointState(position=[3.0, 2.0])

    def _on_command(self, msg: Int32) -> None:
        self.answered += 1

    def round_trip(self, timeout: float) -> float | None:
        """Seconds from publishing a new state to its command, None if none came within timeout."""
        expected = self.answered + 1
        sent = time.perf_counter()
        # a fresh stamp per state: controllers and the mixer treat a repeated stamp as a re-send
        stamp_ns = time.time_ns()
        self.state.header.stamp.sec, self.state.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        self.state_pub.publish(self.state)
        deadline = sent + timeout
        while self.answered < expected:
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                return None
            self.loop.spin_once(remaining)
        elapsed = time.perf_counter() - sent
        self.reward_pub.publish(Float64(data=-1.0))
        return elapsed

    def wait_ready(self, timeout: float = READY_TIMEOUT) -> None:
        """Until five states in a row are answered: discovery done, every process up."""
        deadline = time.monotonic() + timeout
        in_a_row = 0
        while in_a_row < 5:
            if time.monotonic() > deadline:
                raise TimeoutError(f"no answers on domain {self.domain_id} within {timeout:.0f} s")
            in_a_row = in_a_row + 1 if self.round_trip(0.5) is not None else 0

    def close(self) -> None:
        self.loop.destroy()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@contextmanager
def running(kind: str, controllers: int, domain_id: int, log_dir: Path) -> Iterator[tuple[Graph, Driver]]:
    graph = start_graph(kind, controllers, domain_id, log_dir)
    driver = Driver(domain_id)
    try:
        driver.wait_ready()
        yield graph, driver
    finally:
        driver.close()
        stop_all(graph.processes)


def paced(driver: Driver, rate: float, seconds: float) -> tuple[list[float], int, int]:
    """Round trips at `rate` states/s -> (latencies, missed, states sent); one slower than the period is missed.

    Each state's command is awaited (up to 1 s) even when late, so the
    percentiles include slow answers and a late answer cannot be credited to
    the next state; slots that passed while waiting are skipped, not sent.
    """
    period = 1.0 / rate
    latencies: list[float] = []
    missed = sent = 0
    start = time.perf_counter()
    slot = 0
    while slot < int(rate * seconds):
        pause = start + slot * period - time.perf_counter()
        if pause > 0:
            time.sleep(pause)
        latency = driver.round_trip(1.0)
        sent += 1
        if latency is not None:
            latencies.append(latency)
        if latency is None or latency > period:
            missed += 1
        slot = max(slot + 1, math.ceil((time.perf_counter() - start) / period))
    return latencies, missed, sent


def flat_out(driver: Driver, seconds: float) -> float:
    """Completed lock-step round trips per second, the next state sent as soon as a command arrives."""
    completed = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        if driver.round_trip(1.0) is not None:
            completed += 1
    return completed / (time.perf_counter() - start)


def summarise(latencies: list[float], missed: int, sent: int, loop_hz: float) -> dict[str, float]:
    us = np.asarray(latencies) * 1e6 if latencies else np.asarray([np.nan])
    return {
        "p50_us": float(np.percentile(us, 50)),
        "p99_us": float(np.percentile(us, 99)),
        "max_us": float(us.max()),
        "max_loop_hz": float(loop_hz),
        "states": sent,
        "missed": missed,
    }


# relay_mM relays controller 0 while M - 1 more controllers answer every state too: the mixer_mM
# graph's process load, so mixer_mM/relay_mM is the mixer's own cost. `relay` (one controller) is
# the least a multiplexer in rclpy can do.
PER_M = (1, 2, 4, 8, 16)
CONFIGS = (("relay", "relay", 1), ("relay_m2", "relay", 2), ("relay_m8", "relay", 8),
           *((f"mixer_m{m}", "mixer", m) for m in PER_M), ("override", "override", 2))
# ceilings on p50/p99 and a floor on the loop rate ("max_loop_hz"), per ratio (issue 12)
SAME_LOAD = {"p50_us": 1.10, "p99_us": 1.2, "max_loop_hz": 0.9}
TARGETS = {"mixer_m2/relay_m2": SAME_LOAD, "mixer_m8/relay_m8": SAME_LOAD, "mixer_m8/relay": {"p50_us": 2.0}}
RATIOS = (("mixer_m2", "relay_m2"), ("mixer_m8", "relay_m8"), ("mixer_m8", "relay"), ("mixer_m2", "relay"),
          ("override", "relay"), ("override", "relay_m2"))
ROUNDS = 10  # turns per graph, for the paced and for the flat-out phase
RATIO_KEYS = ("p50_us", "p99_us", "max_us", "max_loop_hz", "cpu_us_per_tick")


def run_latency(
    rate: float, seconds: float, loop_seconds: float, log_dir: Path, rounds: int = ROUNDS
) -> dict[str, dict[str, float]]:
    """Every graph up at once (idle ones cost nothing), then measured in turns of seconds/rounds each.

    One graph after another, a change in the machine's load (these are shared
    2-core VMs) lands on one configuration only; measured sequentially, the
    mixer_m2/relay p50 ratio came out anywhere between 1.13 and 1.73 in
    three runs. Interleaved turns spread such drift over all of them.
    """
    log_dir.mkdir(parents=True, exist_ok=True)
    samples: dict[str, dict[str, Any]] = {
        label: {"latencies": [], "missed": 0, "sent": 0, "loop_hz": [], "cpu": 0.0} for label, _, _ in CONFIGS
    }
    with ExitStack() as graphs:
        drivers, targets = {}, {}
        for i, (label, kind, m) in enumerate(CONFIGS):
            (log_dir / label).mkdir(exist_ok=True)
            graph, drivers[label] = graphs.enter_context(running(kind, m, DOMAIN_BASE + i, log_dir / label))
            targets[label] = graph.target
            paced(drivers[label], rate, min(1.0, seconds))  # warm-up: caches, DDS buffers, first batches
        for _ in range(rounds):
            for label, driver in drivers.items():
                cpu_before = targets[label].cpu_seconds()
                latencies, missed, sent = paced(driver, rate, seconds / rounds)
                got = samples[label]
                got["cpu"] += targets[label].cpu_seconds() - cpu_before
                got["latencies"] += latencies
                got["missed"] += missed
                got["sent"] += sent
        for _ in range(rounds):
            for label, driver in drivers.items():
                samples[label]["loop_hz"].append(flat_out(driver, loop_seconds / rounds))
    # turns of equal length: the mean of their rates is the rate over all of them
    results: dict[str, dict] = {
        label: {**summarise(got["latencies"], got["missed"], got["sent"], float(np.mean(got["loop_hz"]))),
                # the mixer's (or the relay's) own CPU: per state sent in the paced phase
                "cpu_us_per_tick": got["cpu"] / max(got["sent"], 1) * 1e6}
        for label, got in samples.items()
    }
    results["ratios"] = {
        f"{a}/{b}": {key: results[a][key] / results[b][key] for key in RATIO_KEYS} for a, b in RATIOS
    }
    results["per_m"] = per_m_table(results)
    results["targets"] = target_verdicts(results["ratios"])
    results["settings"] = {"rate_hz": rate, "seconds": seconds, "loop_seconds": loop_seconds, "rounds": rounds,
                           "cpus": os.cpu_count()}
    return results


def per_m_table(results: dict) -> list[dict[str, float]]:
    """One row per M: the mixer's own CPU per tick, p50/p99 latency, loop rate, and vs relay_mM where measured."""
    rows = []
    for m in PER_M:
        mixer = results[f"mixer_m{m}"]
        row = {"M": m, **{k: mixer[k] for k in ("cpu_us_per_tick", "p50_us", "p99_us", "max_loop_hz")}}
        relay_name = "relay" if m == 1 else f"relay_m{m}"
        relay = results.get(relay_name)
        if relay is not None:
            row["relay"] = relay_name
            row.update({f"{k}_ratio": mixer[k] / relay[k] for k in ("p50_us", "p99_us", "max_loop_hz")})
        rows.append(row)
    return rows


def target_verdicts(ratios: dict) -> dict[str, dict[str, dict]]:
    """Each target of TARGETS against its measured ratio: a ceiling, or for the loop rate a floor."""
    return {
        name: {key: {"ratio": ratios[name][key], "limit": limit,
                     "met": bool(ratios[name][key] >= limit if key == "max_loop_hz" else ratios[name][key] <= limit)}
               for key, limit in limits.items()}
        for name, limits in TARGETS.items()
    }


def print_table(results: dict) -> None:
    print(f"{'graph':10} {'p50 us':>9} {'p99 us':>9} {'max us':>9} {'loop Hz':>9} {'cpu/tick':>9} {'missed':>8}")
    for label, _, _ in CONFIGS:
        r = results[label]
        print(
            f"{label:10} {r['p50_us']:9.0f} {r['p99_us']:9.0f} {r['max_us']:9.0f} {r['max_loop_hz']:9.0f} "
            f"{r['cpu_us_per_tick']:9.0f} {r['missed']:>4}/{r['states']}"
        )
    print(f"\n{'M':>3} {'mixer cpu/tick us':>18} {'p50 us':>8} {'p99 us':>8} {'loop Hz':>8}  vs relay (p50, p99, loop)")
    for row in results["per_m"]:
        versus = (f"  {row['relay']}: {row['p50_us_ratio']:.2f}x, {row['p99_us_ratio']:.2f}x, "
                  f"{row['max_loop_hz_ratio']:.2f}x" if "relay" in row else "")
        print(f"{row['M']:>3} {row['cpu_us_per_tick']:18.0f} {row['p50_us']:8.0f} {row['p99_us']:8.0f} "
              f"{row['max_loop_hz']:8.0f}{versus}")
    print()
    for name, verdicts in results["targets"].items():
        print(f"{name}: " + ", ".join(
            f"{key} {v['ratio']:.2f}x ({'met' if v['met'] else 'NOT met'} {'>=' if key == 'max_loop_hz' else '<='} "
            f"{v['limit']})" for key, v in verdicts.items()))


def add_latency_parser(bench_subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """`latency` under `improper-ros bench`; sets func like every other subcommand."""
    parser = bench_subparsers.add_parser("latency", help="state->command latency and loop rate: relay vs mixer")
    add_arguments(parser)
    parser.set_defaults(func=main_from_args)
    return parser


# bench_cli.py looks for `register`, the name every other subcommand module uses
register = add_latency_parser


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--rate", type=float, default=500.0, help="paced phase: states per second")
    parser.add_argument("--seconds", type=float, default=20.0, help="paced phase length per graph")
    parser.add_argument("--loop-seconds", type=float, default=5.0, help="flat-out phase length per graph")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    parser.add_argument("--logs", type=Path, default=None, help="node logs (default: a temporary directory)")


def main_from_args(args: argparse.Namespace) -> int:
    log_dir = args.logs or Path(tempfile.mkdtemp(prefix="improper_ros_latency_"))
    results = run_latency(args.rate, args.seconds, args.loop_seconds, log_dir)
    print_table(results)
    write_results(args.json, results, announce=True)
    return 0
