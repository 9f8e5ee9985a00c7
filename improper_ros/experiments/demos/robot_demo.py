"""The robot demo: diffdrive_sim, three path_followers, the mixer on a 20 Hz sim-time timer and a
recorder as separate ROS processes on a private domain, then a report from the bag.

runs/<timestamp>/ gets bag/, logs/, report.md, summary.json and trajectory.png (top-down, coloured
by the controller in use), cross_track_error.png, probabilities.png and switch_rate.png.

The report's five-policy table (each follower alone, uniform, the best fixed mixture on a grid, the
mixture the run learned) is evaluated on the in-process twin of the graph
(experiments/robot/mixtures.py), every policy over the same sim seconds and controller draws;
the run's own line (through ROS, while learning) is beside it.

A course file (`--course-file`, envs/course_file.py) replaces the built-in course for the simulator,
the followers and the twin alike.

diffdrive_sim starts paused and runs once the recorder is ready; the recorder drains before anything
stops (experiments/demos/graph_monitor.py). The bag holds the run from its first message, the
summary's `recording` compares it per topic with the writers' and the simulator's own counts, and
the report's sim seconds and sim seconds per wall second are the simulator's own. The probabilities
plot and the final probabilities are the learned mixture softmax(theta_t) (mixer/learning); the
probabilities each tick was sampled with (mixer/probabilities) are restricted to the followers fresh
at that tick, which at the start is one follower alone.

summary.json is strict JSON: a value not measured (a lap time with no lap) is null.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from improper_ros.evaluate.strict_json import strict, write_json
from improper_ros.experiments.demos.graph_monitor import GraphMonitor, recorder_args
from improper_ros.experiments.demos.queue_demo import new_run_dir
from improper_ros.experiments.demos.ros_processes import NodeProcess, package_config, stop_all

# mixer/forwarded labels each message on cmd_vel with its tick: off-policy evaluation of the bag stays exact
TOPICS = ["/odom", "/state", "/reward", "/done", "/cmd_vel", "/mixer/probabilities", "/mixer/selected",
          "/mixer/learning", "/mixer/forwarded", "/diagnostics"]
FOLLOWERS = ("short_lookahead", "long_lookahead", "careful")
STATE_RATE_HZ = 60.0


def recorded_topics() -> list[str]:
    return [*TOPICS, *(f"/controllers/{name}/command" for name in FOLLOWERS)]


def start_robot_graph(processes: list[NodeProcess], course: str, sim_seconds: float, real_time_factor: float,
                      bag: Path, logs: Path, domain_id: int, seed: int, monitor: GraphMonitor,
                      course_file: Path | None = None, params_file: Path | None = None) -> NodeProcess:
    """Recorder, the three followers, the mixer and diffdrive_sim (returned), the simulator un-paused
    once the recorder is ready; every process is appended to `processes` at once, so the caller can
    stop them on any failure. A course_file replaces `course` for the simulator and the followers;
    params_file replaces config/robot_demo.yaml."""
    params = ["--params-file", str(params_file or package_config("robot_demo.yaml")), "-p", "use_sim_time:=true"]
    course_args = ["-p", f"course_file:={course_file}"] if course_file is not None else []
    processes.append(NodeProcess("recorder_node", recorder_args(recorded_topics(), bag), domain_id,
                                 logs / "recorder.log", "recorder"))
    for name in FOLLOWERS:
        processes.append(NodeProcess("path_follower_node", [*params, "-r", f"__node:={name}", *course_args],
                                     domain_id, logs / f"{name}.log", name))
    processes.append(NodeProcess("mixer_node", [*params, "-r", "__node:=mixer", "-r", "command:=cmd_vel",
                                                "-p", f"seed:={seed}"], domain_id, logs / "mixer.log", "mixer"))
    sim = NodeProcess("diffdrive_sim_node", [*params, "-p", f"course:={course}", *course_args,
                                             "-p", f"stop_after:={sim_seconds}",
                                             "-p", f"real_time_factor:={real_time_factor}", "-p", "paused:=true"],
                      domain_id, logs / "diffdrive_sim.log", "diffdrive_sim")
    processes.append(sim)
    monitor.wait_for_recorder()
    monitor.unpause("/diffdrive_sim")
    return sim


def read_robot_bag(bag: Path) -> dict[str, Any]:
    """Odometry (sim time, x, y), states, done flags, selections, sampling probabilities and the learned
    mixture softmax(theta_t) from the demo's bag."""
    from improper_ros.bag.reader import read_messages
    from improper_ros.evaluate.run_data import softmax_rows, thetas_of

    odom, states, dones, selected, probabilities, names, thetas = [], [], 0, [], [], [], []
    for item in read_messages(bag, ["odom", "state", "done", "mixer/selected", "mixer/probabilities",
                                    "mixer/learning"]):
        topic, msg = item.topic.lstrip("/"), item.message
        if topic == "odom":
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            odom.append((stamp, msg.pose.pose.position.x, msg.pose.pose.position.y, item.timestamp_ns * 1e-9))
        elif topic == "state":
            states.append(list(msg.data))
        elif topic == "done":
            dones += bool(msg.data)
        elif topic == "mixer/selected":
            selected.append((item.timestamp_ns * 1e-9, int(msg.data)))
        elif topic == "mixer/probabilities":
            probabilities.append(list(msg.data))
            names = msg.layout.dim[0].label.split(",") if msg.layout.dim else names
        elif topic == "mixer/learning":
            thetas.append(thetas_of(msg))
    if not odom or not states or not selected or not probabilities or not thetas:
        raise RuntimeError(f"the bag {bag} lacks odom, state, mixer/selected, mixer/probabilities or mixer/learning "
                           "messages")
    return {"odom": np.asarray(odom), "states": np.asarray(states), "departures": dones,
            "selected": np.asarray(selected), "probabilities": np.asarray(probabilities),
            "learned": softmax_rows(np.asarray(thetas)), "controllers": names}


def _controller_at(odom_wall: np.ndarray, selected: np.ndarray) -> np.ndarray:
    """The controller the mixer last forwarded before each odometry message (-1 before the first)."""
    index = np.searchsorted(selected[:, 0], odom_wall, side="right") - 1
    return np.where(index >= 0, selected[np.maximum(index, 0), 1], -1).astype(int)


def write_plots(run: Path, data: dict[str, Any], course_points: np.ndarray, closed: bool = True) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names, odom = data["controllers"], data["odom"]
    in_use = _controller_at(odom[:, 3], data["selected"])
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    files = []
    figure, axes = plt.subplots(figsize=(8, 5))
    line = np.vstack([course_points, course_points[:1]]) if closed else course_points
    axes.plot(*line.T, color="0.6", lw=6, alpha=0.4, label="course")
    for index, name in enumerate(names):
        mask = in_use == index
        axes.scatter(odom[mask, 1], odom[mask, 2], s=2, color=colours[index % len(colours)], label=name)
    axes.set_aspect("equal")
    axes.set(xlabel="x (m)", ylabel="y (m)", title="trajectory, coloured by the controller in use")
    axes.legend(markerscale=5, fontsize=8)
    files.append(_save(figure, run / "trajectory.png"))
    seconds = np.arange(len(data["states"])) / STATE_RATE_HZ
    figure, axes = plt.subplots(figsize=(8, 3))
    axes.plot(seconds, np.abs(data["states"][:, 0]), lw=0.6)
    axes.set(xlabel="sim seconds (state messages at 60 Hz)", ylabel="|cross-track error| (m)")
    files.append(_save(figure, run / "cross_track_error.png"))
    figure, axes = plt.subplots(figsize=(8, 3))
    for index, name in enumerate(names):
        axes.plot(data["learned"][:, index], label=name)
    axes.set(xlabel="mixer tick", ylabel="learned probability softmax(theta_t)", ylim=(0, 1))
    axes.legend(fontsize=8)
    files.append(_save(figure, run / "probabilities.png"))
    ticks = data["selected"][:, 1]
    window = 200  # ticks: 10 sim seconds at 20 Hz
    switches = np.convolve((np.diff(ticks) != 0).astype(float), np.ones(window) / window, mode="valid") * 20.0
    figure, axes = plt.subplots(figsize=(8, 3))
    axes.plot(np.arange(len(switches)) + window, switches)
    axes.set(xlabel="mixer tick", ylabel="switches per sim second (10 s window)")
    files.append(_save(figure, run / "switch_rate.png"))
    return files


def _save(figure: Any, path: Path) -> str:
    import matplotlib.pyplot as plt

    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path.name


def five_policies(course: str, learned: np.ndarray, seed: int, grid_step: float,
                  eval_seconds: float, course_file: Path | None = None) -> dict[str, dict[str, Any]]:
    """Each follower alone, uniform, the best mixture of a grid_step grid and the learned mixture, on the twin."""
    import yaml

    from improper_ros.core.simplex_grid import simplex_grid
    from improper_ros.experiments.robot.mixtures import evaluate_fixed
    from improper_ros.policies.path_followers import FollowerSpec

    config = yaml.safe_load(package_config("robot_demo.yaml").read_text())
    specs = []
    for name in FOLLOWERS:
        p = config[f"/**/{name}"]["ros__parameters"]
        specs.append(FollowerSpec(name, p["method"], float(p["speed"]), float(p.get("lookahead", 1.0))))
    m = len(specs)
    grid = simplex_grid(m, grid_step)
    rows: dict[str, dict[str, Any]] = {}
    file = str(course_file or "")
    with tqdm(total=m + 2 + len(grid), desc="five policies (twin)", unit="policy") as bar:
        for index, spec in enumerate(specs):
            rows[spec.name] = evaluate_fixed(specs, course, np.eye(m)[index], seed, eval_seconds, file).as_dict()
            bar.update()
        rows["uniform"] = evaluate_fixed(specs, course, [1.0 / m] * m, seed, eval_seconds, file).as_dict()
        bar.update()
        on_grid = []
        for probabilities in grid:
            on_grid.append(evaluate_fixed(specs, course, probabilities, seed, eval_seconds, file).as_dict())
            bar.update()
        fewest = min(r["departures"] for r in on_grid)
        rows["best fixed (grid)"] = min((r for r in on_grid if r["departures"] == fewest),
                                        key=lambda r: r["mean_abs_cte"])
        rows["learned"] = evaluate_fixed(specs, course, learned, seed, eval_seconds, file).as_dict()
        bar.update()
    return rows


def write_report(run: Path, summary: dict[str, Any]) -> None:
    from improper_ros.evaluate.report import recording_line

    def number(value: float | None, digits: int = 3) -> str:
        return "–" if value is None else f"{value:.{digits}f}"  # None: not measured

    lines = [
        f"# Robot demo: {summary['course']}", "",
        f"Command: `{summary['command']}`.", "",
        f"Through ROS: {number(summary['sim_seconds'], 1)} sim s at {number(summary['sim_per_wall'], 2)} sim s per "
        f"wall s (asked: {summary['real_time_factor']}); mean |cte| {number(summary['ros']['mean_abs_cte'])} m, "
        f"max {number(summary['ros']['max_abs_cte'])} m, {summary['ros']['departures']} departures, "
        f"{number(summary['ros']['switches_per_second'], 2)} switches per sim s while learning.", "",
        f"Recording: {recording_line(summary['recording'])}.", "",
        "Final probabilities: " + ", ".join(f"{n} {p:.3f}" for n, p in summary["final_probabilities"].items()), "",
        f"## Five policies (in-process twin, {summary['eval_seconds']} sim s each, draws of seed {summary['seed']}, "
        f"grid step {summary['grid_step']})", "",
        "| policy | probabilities | mean abs cte (m) | max abs cte (m) | departures | lap time (s) |",
        "|---|---|---|---|---|---|",
    ]
    for name, row in summary["policies"].items():
        probs = ", ".join(f"{p:.2f}" for p in row["probabilities"])
        lines.append(f"| {name} | {probs} | {number(row['mean_abs_cte'])} | {number(row['max_abs_cte'])} | "
                     f"{row['departures']} | {number(row['mean_lap_time'], 1)} |")
    lines += ["", *(f"![{f}]({f})" for f in summary["plots"]), ""]
    (run / "report.md").write_text("\n".join(lines))


def run_robot_demo(sim_seconds: float, course: str, real_time_factor: float, root: Path, domain_id: int,
                   seed: int = 0, grid_step: float = 0.5, eval_seconds: float = 30.0,
                   command: str = "improper-ros demo robot", course_file: Path | None = None) -> dict[str, Any]:
    """Run the graph for `sim_seconds` of sim time, then write the report; returns its summary. A
    course_file (envs/courses.py load_course_file) replaces the built-in `course`."""
    import rclpy  # noqa: F401 - the ROS wheels re-exec python on the first rclpy import: before any side effect

    from improper_ros.envs.course_file import load_course
    from improper_ros.evaluate.recording_check import recording_check

    track = load_course(course, course_file)  # a bad file fails here, before any process starts
    run = new_run_dir(root)
    logs = run / "logs"
    logs.mkdir()
    processes: list[NodeProcess] = []
    monitor = GraphMonitor(domain_id)
    try:
        sim = start_robot_graph(processes, course, sim_seconds, real_time_factor, run / "bag", logs, domain_id, seed,
                                monitor, course_file)
        started = time.monotonic()
        with tqdm(desc="robot demo (wall s)", unit="s") as bar:
            while sim.alive():
                time.sleep(1.0)
                bar.update(1)
                if time.monotonic() - started > 60.0 + 10.0 * sim_seconds:
                    raise TimeoutError(f"diffdrive_sim did not finish {sim_seconds} sim s")
        if sim.process.returncode != 0:
            raise RuntimeError(f"diffdrive_sim exited with {sim.process.returncode}; see {logs / 'diffdrive_sim.log'}")
        monitor.drain()
    finally:
        monitor.close()
        stop_all(processes)
    data = read_robot_bag(run / "bag")
    recording = recording_check(run / "bag")
    clock = recording["simulator"] or {}  # the simulator's own sim and wall seconds
    states = data["states"]
    ticks = data["selected"][:, 1]
    learned = data["learned"][-1]
    sim_seconds_run = clock.get("sim_seconds")
    summary: dict[str, Any] = {
        "command": command, "course": track.name, "course_file": str(course_file) if course_file else None,
        "seed": seed, "real_time_factor": real_time_factor,
        "sim_seconds": sim_seconds_run, "sim_per_wall": clock.get("sim_per_wall"),
        "ros": {"mean_abs_cte": float(np.mean(np.abs(states[:, 0]))),
                "max_abs_cte": float(np.max(np.abs(states[:, 0]))),
                "departures": int(data["departures"]),
                "switches_per_second": float(np.count_nonzero(np.diff(ticks)) / sim_seconds_run)
                if sim_seconds_run else None},
        "final_probabilities": dict(zip(data["controllers"], map(float, learned), strict=True)),
        "last_sampling_probabilities": dict(zip(data["controllers"], map(float, data["probabilities"][-1]),
                                                strict=True)),
        "recording": recording,
        "grid_step": grid_step, "eval_seconds": eval_seconds,
        "plots": write_plots(run, data, track.points, track.closed),
    }
    summary["policies"] = five_policies(course, learned, seed, grid_step, eval_seconds, course_file)
    summary["run_dir"] = str(run)
    summary = strict(summary)
    write_json(run / "summary.json", summary, indent=1)
    write_report(run, summary)
    return summary
