"""The cartpole demo: cartpole_sim, two lqr_controllers (K1 = K_opt + Delta,
K2 = K_opt - Delta, the harsh table's seeded Delta), the mixer (SPGE, from
pi(K1) = 0.9) and a recorder as separate ROS processes on a private domain,
then a report from the bag and a check against the in-process twin.

The demo runs the table's harsh operating point (relative Delta, scale 0.7,
seed 11; cartpole_operating_points.py), not the paper point: the paper point's
falls come late in an episode, so its SPGE needs rollouts of lt = 499, and the
mixer takes SPGEConfig.fast()'s lt = 200 (it has no rollout-length parameter).
Under the harsh Delta both gains fall early and fast() learns the mixture.

The twin (experiments.cartpole.learn_continuing) replays what the graph
computes: the same sim seed, the same per-tick sampling draw of the mixer
(default_rng(seed).random() through core.mixture.sample) and the same
continuing SPGE fed done flags. Both use the gains designed here in one
place and handed to the controllers as explicit `gain` parameters, so the
forces are bit-identical.

The sim's episode cap defaults to SPGE's rollout length + 1 (201 steps with
SPGEConfig.fast): every rollout then ends exactly when an episode ends (a
fall or the cap), so each rollout starts from s_0 ~ mu and the continuing
protocol learns what the table's episodic one does; `episode_steps=500`
gives the table's evaluation cap instead (rollouts then start mid-episode,
and learning is slower).

runs/<timestamp>/ gets bag/, report.md, summary.json, cartpole.json, the
report's plots (probabilities.png: the learned mixture softmax(theta_t) with c_t on it;
pole_angle.png, usage.png, reward.png), learned_mixture.png (softmax(theta)
through ROS and in the twin; the perturbed probabilities SPGE sampled with stay
in the bag, mixer/probabilities, for off-policy evaluation), episode_lengths.png (from the bag's done
flags) and logs/; runs/latest points at the newest run.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from improper_ros.experiments.demos.ros_processes import NodeProcess, package_config, stop_all
from improper_ros.experiments.paper.cartpole_operating_points import HARSH_DELTA, Delta

DEMO_TOPICS = [
    "/state", "/reward", "/done", "/command", "/mixer/probabilities", "/mixer/selected", "/mixer/learning",
    "/controllers/k1/command", "/controllers/k2/command", "/diagnostics",
]
CONTROLLERS = ("k1", "k2")
# the harsh table's learned row: at most this many falls in 100 trials of 500 steps (test_cartpole_table_*)
TABLE_LEARNED_FALLS = 2


@dataclass
class CartpoleDemoConfig:
    """The demo's settings; the defaults are the harsh table's (CartpoleExperimentConfig.at("harsh"))."""

    steps: int = 150_000  # simulator steps in total (the table's learning_steps)
    seed: int = 0  # sim's initial states, mixer's sampling and SPGE's directions
    episode_steps: int = 201  # the sim's episode cap; see the module docstring
    initial_probability: float = 0.9  # pi(K1) at the start
    perturbation: str = HARSH_DELTA.perturbation
    perturbation_scale: float = HARSH_DELTA.scale
    perturbation_seed: int = HARSH_DELTA.seed
    urdf: str = "gym"
    trials: int = 100  # evaluation of the learned mixture, in-process, 500-step cap
    evaluation_steps: int = 500
    storage: str = "mcap"
    command_timeout: float = 0.5
    # the mixer's executor (IMPROPER_ROS_EXECUTOR of nodes/node_main.py): under the EventsExecutor
    # the mixer of this graph forwarded nothing and ignored SIGINT when this was written, so "single"
    executor: str = "single"

    def validate(self) -> None:
        if self.steps < 1 or self.episode_steps < 1 or self.trials < 0 or self.evaluation_steps < 1:
            raise ValueError("steps, episode_steps and evaluation_steps must be >= 1, trials >= 0")
        if not 0.0 < self.initial_probability < 1.0:
            raise ValueError("initial_probability must be in (0, 1)")
        if self.storage not in ("mcap", "sqlite3"):
            raise ValueError("storage must be mcap or sqlite3")
        if self.executor not in ("single", "events"):
            raise ValueError("executor must be single or events")


def design(config: CartpoleDemoConfig) -> dict[str, np.ndarray]:
    """K_opt, K1, K2 exactly as the table designs them (from the URDF's own model)."""
    from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
    from improper_ros.experiments.paper.cartpole_table import design_gains

    with CartpoleEnv(CartpoleConfig(urdf=config.urdf)) as env:
        return design_gains(env, Delta(config.perturbation, config.perturbation_scale, config.perturbation_seed))


def demo_config_file() -> Path:
    """config/cartpole_demo.yaml of this source tree when run from one, else the installed one."""
    source = Path(__file__).resolve().parents[3] / "config" / "cartpole_demo.yaml"
    return source if source.is_file() else package_config("cartpole_demo.yaml")


def _floats(values: Any) -> str:
    # repr round-trips a double exactly through the ROS parameter parser
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def _sim_config(config: CartpoleDemoConfig, max_steps: int):
    from improper_ros.envs.cartpole import CartpoleConfig

    return CartpoleConfig(urdf=config.urdf, max_steps=max_steps)


def run_twin(config: CartpoleDemoConfig, gains: dict[str, np.ndarray], progress: bool = False) -> dict[str, Any]:
    """The in-process twin of the graph for `config` (see the module docstring)."""
    from improper_ros.core.learners import make_learner
    from improper_ros.envs.cartpole import CartpoleEnv
    from improper_ros.experiments.paper.cartpole_table import learn_continuing, theta_for

    learner = make_learner("spge", 2, 4, {"theta_init": theta_for(config.initial_probability), "seed": config.seed})
    with CartpoleEnv(_sim_config(config, config.episode_steps), seed=config.seed) as env:
        return learn_continuing(env, [gains["K1"], gains["K2"]], learner, config.steps, config.seed, progress)


def evaluate(config: CartpoleDemoConfig, gains: dict[str, np.ndarray], probabilities: np.ndarray) -> dict[str, Any]:
    """The table's evaluation of a frozen mixture of {K1, K2}: mean steps upright, falls."""
    from improper_ros.envs.cartpole import CartpoleEnv
    from improper_ros.experiments.paper.cartpole_table import evaluate_mixture

    with CartpoleEnv(_sim_config(config, config.evaluation_steps)) as env:
        result = evaluate_mixture(env, [gains["K1"], gains["K2"]], probabilities, config.trials, config.seed,
                                  progress=False)
    return {**result, "trials": config.trials, "max_steps": config.evaluation_steps,
            "probabilities": [float(p) for p in probabilities]}


def read_bag(bag: Path) -> dict[str, Any]:
    """done flags, selections and theta (from mixer/learning) in bag order."""
    from improper_ros.bag.errors import BagError
    from improper_ros.bag.reader import read_messages

    dones: list[bool] = []
    selected: list[int] = []
    thetas: list[list[float]] = []
    labels: list[str] = []
    try:
        for message in read_messages(bag, ["/done", "/mixer/selected", "/mixer/learning"]):
            data = message.message
            if message.topic.endswith("done"):
                dones.append(bool(data.data))
            elif message.topic.endswith("selected"):
                selected.append(int(data.data))
            else:
                if not labels and data.layout.dim:
                    labels = data.layout.dim[0].label.split(",")
                thetas.append([float(v) for n, v in zip(labels, data.data, strict=False) if n.startswith("theta_")])
    except BagError as error:  # a damaged bag: what was salvaged
        print(f"warning: {error}")
    return {"dones": np.array(dones, dtype=bool), "selected": np.array(selected, dtype=np.int64),
            "thetas": np.array(thetas, dtype=float).reshape(-1, len(CONTROLLERS))}


def episode_lengths(dones: np.ndarray) -> np.ndarray:
    """Steps of each finished episode from the per-step done flags."""
    ends = np.flatnonzero(dones) + 1
    return np.diff(np.concatenate([[0], ends])).astype(int)


def softmax_rows(thetas: np.ndarray) -> np.ndarray:
    z = np.exp(thetas - thetas.max(axis=1, keepdims=True))
    return z / z.sum(axis=1, keepdims=True)


def plot_episode_lengths(lengths: np.ndarray, cap: int, path: Path) -> Path:
    from improper_ros.evaluate.plots import _save, plt

    figure, axis = plt.subplots(figsize=(8, 4))
    axis.plot(np.arange(1, len(lengths) + 1), lengths, ".", markersize=3, label="episode length")
    if len(lengths) >= 20:
        window = 20
        smooth = np.convolve(lengths, np.ones(window) / window, mode="valid")
        axis.plot(np.arange(window, len(lengths) + 1), smooth, "k-", linewidth=1, label=f"mean of {window}")
    axis.axhline(cap, color="grey", linestyle="--", linewidth=1, label=f"cap {cap}")
    axis.set(xlabel="episode", ylabel="steps", ylim=(0, cap * 1.05),
             title="Episode lengths (below the cap: the pole fell)")
    axis.legend(loc="best")
    return _save(figure, path)


def plot_learned_mixture(ros: np.ndarray, twin: np.ndarray, path: Path) -> Path:
    from improper_ros.evaluate.plots import _save, _thin, plt

    figure, axis = plt.subplots(figsize=(8, 4))
    if len(ros):
        ticks, values = _thin(ros)
        axis.plot(ticks, values, label="pi(K1) through ROS")
    if len(twin):
        ticks, values = _thin(twin)
        axis.plot(ticks, values, "--", label="pi(K1) in-process twin")
    axis.set(xlabel="step", ylabel="pi(K1) = softmax(theta)[0]", ylim=(-0.02, 1.02),
             title="Learned mixture (unperturbed)")
    axis.legend(loc="best")
    return _save(figure, path)


def first_difference(a: np.ndarray, b: np.ndarray) -> int | None:
    """Index of the first step where two selection sequences differ (None: equal over the shorter)."""
    n = min(len(a), len(b))
    differ = np.flatnonzero(a[:n] != b[:n])
    return int(differ[0]) if len(differ) else None


def compare(config: CartpoleDemoConfig, gains: dict[str, np.ndarray], bag: Path, run: Path) -> dict[str, Any]:
    """ROS vs the twin: final softmax(theta), selections, episodes; evaluation of both; plots."""
    recorded = read_bag(bag)
    twin = run_twin(config, gains)
    ros_theta = recorded["thetas"][-1] if len(recorded["thetas"]) else np.full(2, np.nan)
    ros_mixture = softmax_rows(ros_theta[None, :])[0]
    twin_mixture = np.array(twin["probabilities"])
    lengths = episode_lengths(recorded["dones"])
    twin_lengths = episode_lengths(twin["dones"])
    falls = int(np.sum(lengths < config.episode_steps))
    twin_falls = int(np.sum(twin_lengths < config.episode_steps))
    result: dict[str, Any] = {
        "config": asdict(config),
        "gains": {name: gain.tolist() for name, gain in gains.items()},
        "ros": {
            "steps": int(len(recorded["dones"])),
            "ticks": int(len(recorded["selected"])),
            "final_theta": ros_theta.tolist(),
            "final_mixture": ros_mixture.tolist(),
            "episodes": int(len(lengths)),
            "falls": falls,
        },
        "twin": {
            "steps": int(twin["steps"]),
            "final_theta": twin["thetas"][-1].tolist(),
            "final_mixture": twin_mixture.tolist(),
            "episodes": int(len(twin_lengths)),
            "falls": twin_falls,
        },
        "max_probability_difference": float(np.max(np.abs(ros_mixture - twin_mixture))),
        "first_selection_difference": first_difference(recorded["selected"], twin["selected"]),
        "selections_agree": float(np.mean(recorded["selected"][: twin["steps"]]
                                          == twin["selected"][: len(recorded["selected"])]))
        if len(recorded["selected"]) else 0.0,
        "done_flags_equal": bool(np.array_equal(recorded["dones"], twin["dones"])),
    }
    if config.trials:
        result["evaluation"] = {
            "ros": evaluate(config, gains, ros_mixture),
            "twin": evaluate(config, gains, twin_mixture),
            "table_learned_falls_at_most": TABLE_LEARNED_FALLS,
        }
        result["evaluation"]["ros_within_table"] = result["evaluation"]["ros"]["falls"] <= TABLE_LEARNED_FALLS
    images = [
        plot_episode_lengths(lengths, config.episode_steps, run / "episode_lengths.png"),
        plot_learned_mixture(softmax_rows(recorded["thetas"])[:, 0] if len(recorded["thetas"]) else np.zeros(0),
                             softmax_rows(twin["thetas"])[:, 0], run / "learned_mixture.png"),
    ]
    result["plots"] = [image.name for image in images]
    return result


def _cartpole_section(result: dict[str, Any]) -> str:
    ros, twin = result["ros"], result["twin"]

    def number(value: float | None, digits: int) -> str:
        return "n/a" if value is None else f"{value:.{digits}f}"  # None: not measured (strict JSON's null)

    def pair(values: list[float | None]) -> str:
        return f"({number(values[0], 3)}, {number(values[1], 3)})"

    lines = [
        "",
        "## Cartpole: ROS graph vs the in-process twin",
        "",
        f"- steps: {ros['steps']} through ROS, {twin['steps']} in the twin (same seed {result['config']['seed']}, "
        f"episode cap {result['config']['episode_steps']})",
        f"- Delta: {result['config']['perturbation']}, scale {result['config']['perturbation_scale']:g}, "
        f"seed {result['config']['perturbation_seed']}",
        f"- final softmax(theta) (K1, K2): ROS {pair(ros['final_mixture'])}, twin {pair(twin['final_mixture'])}, "
        f"max difference {number(result['max_probability_difference'], 4)}",
        f"- episodes: ROS {ros['episodes']} ({ros['falls']} falls), twin {twin['episodes']} ({twin['falls']} falls)",
        f"- selections agree on {number(100 * result['selections_agree'], 2)}% of the steps; first difference at step "
        f"{result['first_selection_difference']}",
    ]
    evaluation = result.get("evaluation")
    if evaluation:
        for key in ("ros", "twin"):
            row = evaluation[key]
            lines.append(
                f"- learned mixture {key} {pair(row['probabilities'])}, frozen, {row['trials']} trials of "
                f"{row['max_steps']} steps: {number(row['mean_steps'], 1)} mean steps upright, {row['falls']} falls "
                f"(table: <= {evaluation['table_learned_falls_at_most']})"
            )
    lines += ["", *(f"![{Path(name).stem}]({name})" for name in result["plots"]), ""]
    return "\n".join(lines)


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run_cartpole_demo(config: CartpoleDemoConfig, root: Path, domain_id: int, timeout: float | None = None,
                      progress: bool = True) -> dict[str, Any]:
    """Run the graph for config.steps simulator steps; returns the summary with the twin comparison.

    Ctrl-C stops every process cleanly (SIGINT: the bag is closed) and still
    writes the report of what was recorded; the summary then has
    "interrupted": true.
    """
    # The ROS wheels re-exec python on the first rclpy import: do it before any side effect.
    import rclpy  # noqa: F401

    from improper_ros.evaluate.report import write_report
    from improper_ros.evaluate.strict_json import strict, write_json
    from improper_ros.experiments.demos.graph_monitor import GraphMonitor, recorder_args
    from improper_ros.experiments.demos.queue_demo import new_run_dir
    from improper_ros.experiments.paper.cartpole_table import theta_for

    config.validate()
    os.environ["IMPROPER_ROS_EXECUTOR"] = config.executor  # read by the node processes started below
    gains = design(config)
    run = new_run_dir(root)
    logs = run / "logs"
    logs.mkdir()
    params = ["--params-file", str(demo_config_file())]
    processes: list[NodeProcess] = []
    interrupted = False
    started = time.monotonic()
    monitor = GraphMonitor(domain_id)
    # rclpy.init (in GraphMonitor) took over SIGINT, which then only shuts its context down:
    # Ctrl-C (and SIGTERM) must interrupt this loop so every process is stopped cleanly
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        processes.append(NodeProcess("recorder_node", recorder_args(DEMO_TOPICS, run / "bag", config.storage),
                                     domain_id, logs / "recorder.log", "recorder"))
        for name, key in zip(CONTROLLERS, ("K1", "K2"), strict=True):
            processes.append(NodeProcess("lqr_controller_node", [
                *params, "-r", f"__node:={name}", "-p", f"gain:={_floats(gains[key])}"],
                domain_id, logs / f"{name}.log", name))
        theta_init = _floats(theta_for(config.initial_probability))
        processes.append(NodeProcess("mixer_node", [
            *params, "-p", f"seed:={config.seed}", "-p", f"theta_init:={theta_init}",
            "-p", f"command_timeout:={config.command_timeout}"], domain_id, logs / "mixer.log", "mixer"))
        # paused until the recorder is ready (graph_monitor.py): the bag holds every step
        sim = NodeProcess("cartpole_sim_node", [
            *params, "-p", f"stop_after:={config.steps}", "-p", f"seed:={config.seed}", "-p", "min_subscribers:=4",
            "-p", f"max_steps:={config.episode_steps}", "-p", f"urdf:={config.urdf}", "-p", "paused:=true"],
            domain_id, logs / "cartpole_sim.log", "cartpole_sim")
        processes.append(sim)
        monitor.wait_for_recorder()
        monitor.unpause("/cartpole_sim")
        with tqdm(total=config.steps, desc="cartpole demo", unit="step", mininterval=1.0,
                  disable=not progress) as bar:
            while sim.alive():
                time.sleep(0.5)
                bar.update(max(0, min(monitor.count, config.steps) - bar.n))
                dead = [p.name for p in processes if not p.alive() and p is not sim]
                if dead:
                    raise RuntimeError(f"{', '.join(dead)} exited early; see {logs}")
                if timeout is not None and time.monotonic() - started > timeout:
                    raise TimeoutError(f"the demo did not finish {config.steps} steps in {timeout:.0f} s")
            bar.update(max(0, config.steps - bar.n))
        if sim.process.returncode != 0:
            raise RuntimeError(f"cartpole_sim exited with {sim.process.returncode}; see {logs / 'cartpole_sim.log'}")
        monitor.drain()
    except KeyboardInterrupt:
        interrupted = True
        print("\ninterrupted: stopping the nodes and reporting what was recorded")
    finally:
        monitor.close()
        stop_all(processes)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    ros_seconds = time.monotonic() - started
    summary = write_report(run / "bag", run, progress=progress)
    if interrupted:
        summary.update(interrupted=True, run_dir=str(run), ros_seconds=ros_seconds)
        write_json(run / "summary.json", summary)
        return summary
    result = strict(compare(config, gains, run / "bag", run))
    result["ros_seconds"] = ros_seconds
    result["run_dir"] = str(run)
    write_json(run / "cartpole.json", result)
    with open(run / "report.md", "a", encoding="utf-8") as report:
        report.write(_cartpole_section(result))
    summary["cartpole"] = result
    summary["plots"] = [*summary.get("plots", []), *result["plots"]]
    summary["run_dir"] = str(run)
    write_json(run / "summary.json", summary)
    return summary
