"""Every section of BENCHMARKS.md: the bench that measures it, the JSON it writes, the renderer that reads it.

BENCHMARKS.md is regenerated whole from this list (`make bench`, which is `improper-ros bench --run`):
each bench's command writes its JSON under build/, and the section is rendered from that JSON
alone. A section whose JSON is missing says so and names the command that writes it.

To add a bench, add one `Bench` to BENCHES, where its section should stand in the file:

    Bench(title="Guarded switch (`bench/guarded_switch.py`)",
          json="build/guarded_switch.json",
          command="bench/guarded_switch.py --seeds 10 --json build/guarded_switch.json",
          renderer="improper_ros.experiments.robot.guarded_switch_section:guarded_switch_lines")

- title: the section's heading (after "## "), unique in the file.
- json: the file the command writes, relative to the checkout (the folder `make bench` runs in).
- command: what `make bench` runs, from the checkout: `bench/<script>.py ...` (run with this Python)
  or `improper-ros ...`; it names `json` (or the folder it writes `json` into). If the JSON records
  the command that wrote it (a "command" key), the section shows that one instead.
- renderer: "module:function", a function of the loaded JSON (a dict) returning the section's lines
  below its heading and source line (markdown, no heading of level 2). It is imported only when the
  section is rendered, so a bench's heavy imports stay out of everything else.

test/test_benchmarks_registry.py checks that every renderer imports and every command names its JSON,
and that BENCHMARKS.md has every registered section, each naming the command that wrote it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Bench:
    title: str
    json: str
    command: str
    renderer: str


SECTIONS = "improper_ros.experiments.benchmarks.sections"
LATENCY_COMMAND = "bench/latency.py --rate 500 --seconds 20 --json build/latency.json"
# experiments/robot/twin.py GRADIENT_LEARNER, the robot configurations' learner before halving
ROBOT_BLOCKS_COMMAND = (
    "bench/robot_learner.py --seeds 10 --grid-step 0.25 --settings '{\"algorithm\": \"blocks\", "
    "\"blocks_unit\": \"ticks\", "
    "\"blocks_turn\": 300, \"blocks_settle\": 60, \"blocks_turns\": 2, \"blocks_perturbation\": 0.5, "
    "\"blocks_step_size\": 0.3, \"blocks_context\": \"4\"}' --json build/robot_learner_blocks.json")

BENCHES: tuple[Bench, ...] = (
    Bench("ACIL ablation: the robust add-ons one by one, and the paper's ACIL", "build/ablation.json",
          "bench/acil_ablation.py --seeds 10 --json build/ablation.json",
          "improper_ros.experiments.paper.ablation:ablation_lines"),
    Bench("Paper experiments (steps to the end state, default vs paper hyperparameters)", "build/paper/summary.json",
          "improper-ros experiment paper --quick --out build/paper --no-cache",
          "improper_ros.experiments.paper.benchmarks_section:paper_lines"),
    Bench("Paper trials across workers (bench/parallel_trials.py)", "build/parallel_trials.json",
          "bench/parallel_trials.py --json build/parallel_trials.json",
          "improper_ros.experiments.trials.benchmarks_section:parallel_trials_lines"),
    Bench("Paper trials across workers at the full size, one case (bench/parallel_trials.py)",
          "build/parallel_trials_full.json",
          "bench/parallel_trials.py --size full --cases nac_equal_rates --no-tables --full-case none "
          "--json build/parallel_trials_full.json",
          "improper_ros.experiments.trials.benchmarks_section:parallel_trials_lines"),
    Bench("Latency ratios (`improper-ros bench latency`)", "build/latency.json", LATENCY_COMMAND,
          f"{SECTIONS}:latency_lines"),
    Bench("In-process ticks/s (bench/core_ticks_per_second.py)", "build/ticks.json",
          "bench/core_ticks_per_second.py --json build/ticks.json", f"{SECTIONS}:ticks_lines"),
    Bench("Lock-step ROS loop rate", "build/latency.json", LATENCY_COMMAND, f"{SECTIONS}:loop_rate_lines"),
    Bench("Queue demo through ROS (bench/demo_throughput.py: before = a baseline commit, its `settings` below; "
          "after = this tree; same run)", "build/demo_throughput.json",
          "bench/demo_throughput.py --slots 10000 --rounds 2 --json build/demo_throughput.json",
          f"{SECTIONS}:throughput_lines"),
    Bench("Soak (`make soak`: bench/soak.py; its length and rate below)", "build/soak.json",
          "bench/soak.py --minutes 10 --rate-fraction 0.5 --json build/soak.json", f"{SECTIONS}:soak_lines"),
    Bench("Dwell (`bench/dwell_convergence.py`: hold_ticks 1 against 10)", "build/dwell.json",
          "bench/dwell_convergence.py --seeds 30 --ticks 50000 --json build/dwell.json", f"{SECTIONS}:dwell_lines"),
    Bench("Guard safety: the guarded switch with a truly worse and a truly better candidate "
          "(`bench/guard_safety.py`)", "build/guard_safety.json",
          "bench/guard_safety.py --trials 100 --ticks 10000 --json build/guard_safety.json",
          "improper_ros.experiments.guard.safety_section:guard_safety_lines"),
    Bench("Contextual mixtures softmax(Theta f(s)) (`bench/contextual.py`)", "build/contextual.json",
          "bench/contextual.py --seeds 10 --steps 100000 --json build/contextual.json",
          "improper_ros.experiments.contextual.benchmarks_section:contextual_lines"),
    Bench("Robot: three path followers mixed, in steady state (`bench/robot_mixture.py`)", "build/robot.json",
          "bench/robot_mixture.py --seeds 10 --json build/robot.json",
          "improper_ros.experiments.robot.benchmarks_section:robot_lines"),
    Bench("Robot: the shipped learner on both courses, in steady state (`bench/robot_learner.py`)",
          "build/robot_learner.json",
          "bench/robot_learner.py --seeds 10 --grid-step 0.25 --json build/robot_learner.json",
          "improper_ros.experiments.robot.learner_section:learner_lines"),
    Bench("Robot: blocks, the gradient learner halving replaced, judged the same way (`bench/robot_learner.py "
          "--settings`)", "build/robot_learner_blocks.json", ROBOT_BLOCKS_COMMAND,
          "improper_ros.experiments.robot.learner_section:learner_lines"),
    Bench("Gradient check: the learner's update with theta frozen against finite differences "
          "(`bench/gradient_check.py`)", "build/gradient_check.json",
          "bench/gradient_check.py --seeds 0,1,2 --json build/gradient_check.json", f"{SECTIONS}:gradient_lines"),
    Bench("Robot graph through ROS: where the time goes, before and after (`bench/robot_graph_profile.py`)",
          "build/robot_graph_profile.json",
          "bench/robot_graph_profile.py --rounds 3 --json build/robot_graph_profile.json",
          "improper_ros.experiments.robot.graph_profile_section:profile_lines"),
    Bench("Robot: is the mixer transparent? (`bench/robot_transparency.py`)", "build/robot_transparency.json",
          "bench/robot_transparency.py --json build/robot_transparency.json",
          "improper_ros.experiments.robot.transparency_section:transparency_lines"),
    Bench("Robot: the shipped learner through ROS (`bench/robot_learning_ros.py`)", "build/robot_learning_ros.json",
          "bench/robot_learning_ros.py --json build/robot_learning_ros.json",
          "improper_ros.experiments.robot.learning_ros_section:learning_ros_lines"),
    # robot_mixture, generality and the PPO run share build/.trials: each reuses what the one before judged
    Bench("Generality (`bench/generality.py`)", "build/generality.json",
          "bench/generality.py --seeds 10 --learner spge --json build/generality.json",
          "improper_ros.experiments.generality.benchmarks_section:generality_lines"),
    Bench("PPO beside the mixture learners (`bench/generality.py --ppo`)", "build/ppo.json",
          "bench/generality.py --seeds 5 --ppo --learner ctx=nac:policy_features=bias_state --json build/ppo.json",
          "improper_ros.experiments.generality.benchmarks_section:ppo_lines"),
)


def named(names: list[str] | None, benches: tuple[Bench, ...] = BENCHES) -> list[Bench]:
    """The benches called `names` (short_name or title; None: all), in the registry's order."""
    if names is None:
        return list(benches)
    known = {short_name(bench) for bench in benches} | {bench.title for bench in benches}
    unknown = [name for name in names if name not in known]
    if unknown:
        raise ValueError(f"unknown bench(es) {unknown}; registered: {sorted({short_name(b) for b in benches})}")
    return [bench for bench in benches if short_name(bench) in names or bench.title in names]


def short_name(bench: Bench) -> str:
    """A bench's name on the command line: its JSON's path under build/ without .json (sections that read
    the same JSON share it)."""
    return bench.json.removeprefix("build/").removesuffix(".json")
