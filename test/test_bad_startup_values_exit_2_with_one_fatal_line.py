"""Every executable, started as a real process with a bad start-up value, exits with code 2 and prints
exactly one line: `[FATAL] ...` naming the parameter (or ROS argument), the value and what is allowed.
No traceback, whatever the kind of mistake: out of range (rclpy's InvalidParameterValueException),
wrong type (InvalidParameterTypeException), a params file that does not exist (RCLError from
rclpy.init), and values that only the node itself can judge (queue_sim network, cartpole_sim urdf,
replay bag, mixer tick/features/feature_scale, ...).

Also: every executable's node class derives from CheckedParameters, so a parameter or node added
later gets the same treatment.
"""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

import pytest
from requirements import require

require("rclpy")

from fatal_line import bad_startup_failures  # noqa: E402

pytestmark = pytest.mark.ros

MISSING_FILE = "/no/such/params.yaml"
# (executable module, ROS arguments, fragments the one line must contain: parameter, value, what is allowed)
CASES = [
    # out of range
    ("mixer_node", ["-p", "actor_step_size:=-1.0"], ["actor_step_size", "-1.0", "[0, 1e+06]"]),
    ("mixer_node", ["-p", "discount:=0.9999"], ["discount", "0.9999", "[0, 0.999]"]),
    ("mixer_node", ["--params-file", "{discount_file}"], ["discount", "1.0", "[0, 0.999]"]),
    ("queue_sim_node", ["-p", "buffer:=0"], ["buffer", "= 0", "[1, 1000000000]"]),
    ("cartpole_sim_node", ["-p", "dt:=5.0"], ["dt", "5.0", "[0.0001, 1]"]),
    ("lqr_controller_node", ["-p", "perturbation_sign:=0"], ["perturbation_sign", "= 0", "in steps of 2"]),
    ("recorder_node", ["-p", "flush_period:=0.0"], ["flush_period", "0.0", "[0.001, 3600]"]),
    ("replay_node", ["-p", "bag:={existing_dir}", "-p", "rate:=0.0"], ["rate", "0.0", "[1e-06, 1e+06]"]),
    # wrong type
    ("mixer_node", ["-p", "actor_step_size:=abc"], ["actor_step_size", "'abc'", "a number"]),
    ("mixer_node", ["-p", "learning_enabled:=maybe"], ["learning_enabled", "'maybe'", "true or false"]),
    ("mixer_node", ["-p", "use_sim_time:=maybe"], ["use_sim_time", "'maybe'", "true or false"]),
    ("lqr_controller_node", ["-p", "perturbation_scale:=abc"], ["perturbation_scale", "'abc'", "a number"]),
    ("queue_sim_node", ["-p", "slot_seconds:=abc"], ["slot_seconds", "'abc'", "a number"]),
    ("queue_controller_node", ["-p", "seed:=abc"], ["seed", "'abc'", "an integer"]),
    ("cartpole_sim_node", ["-p", "dt:=abc"], ["dt", "'abc'", "a number"]),
    ("recorder_node", ["-p", "storage:=5"], ["storage", "= 5", "mcap"]),
    ("replay_node", ["-p", "bag:={existing_dir}", "-p", "rate:=abc"], ["rate", "'abc'", "a number"]),
    # a params file that does not exist, and a malformed override (RCLError from rclpy.init)
    *[(module, ["--params-file", MISSING_FILE], ["--params-file", MISSING_FILE, "parameter file"])
      for module in ("mixer_node", "queue_sim_node", "queue_controller_node", "cartpole_sim_node",
                     "lqr_controller_node", "recorder_node", "replay_node")],
    ("mixer_node", ["-p", "discount"], ["-p", "discount", "name:=value"]),
    # values only the node can judge
    ("mixer_node", ["-p", "algorithm:=bogus"], ["algorithm", "bogus", "nac, ac, spge, exp3, fixed"]),
    ("mixer_node", ["-p", "tick:=sometimes"], ["tick", "sometimes", "state, timer"]),
    ("mixer_node", ["-p", "features:=bogus"], ["features", "bogus", "scaled, quadratic, bias"]),
    ("mixer_node", ["-p", "feature_scale:=0.0"], ["feature_scale", "0.0", "[1e-09, 1e+09]"]),
    ("mixer_node", ["-p", "policy_features:=bogus"], ["policy_features", "bogus", "bias_state, bias_quadratic"]),
    ("mixer_node", ["-p", "controllers:=[a, b]", "-p", "algorithm:=spge", "-p", "policy_features:=bias_state"],
     ["policy_features", "spge learns a stationary mixture only"]),
    ("mixer_node", ["-p", "controllers:=[a, b]", "-p", "state_size:=2", "-p", "policy_features:=fields:5"],
     ["policy_features", "names field 5, but the state has 2"]),
    ("queue_sim_node", ["-p", "network:=bogus"], ["network", "'bogus'", "two_queue, path4"]),
    ("queue_sim_node", ["-p", "rates:=[1.5, 0.4]"], ["rates", "1.5", "[0, 1]"]),
    ("queue_controller_node", ["-p", "policy:=bogus"], ["policy", "'bogus'", "lqf, max_weight, mer"]),
    ("queue_controller_node", ["-p", "tie_break:=bogus"], ["tie_break", "'bogus'", "random, max_weight, first"]),
    ("cartpole_sim_node", ["-p", "urdf:=bogus"], ["urdf", "'bogus'", "gym, paper or the path of an existing"]),
    ("cartpole_sim_node", ["-p", "q_diag:=[1.0]"], ["q_diag", "[1.0]", "4 non-negative numbers"]),
    ("lqr_controller_node", ["-p", "q_diag:=[1.0]"], ["q_diag", "[1.0]", "4 non-negative"]),
    ("recorder_node", ["-p", "storage:=bogus"], ["storage", "'bogus'", "mcap, sqlite3"]),
    ("recorder_node", ["-p", "output:={existing_dir}"], ["output", "{existing_dir}", "does not exist yet"]),
    ("replay_node", ["-p", "bag:=/no/such/bag"], ["bag", "'/no/such/bag'", "an existing bag"]),
    ("replay_node", ["-p", "bag:={existing_dir}"], ["bag", "{existing_dir}", "a readable rosbag2 bag"]),
    # issue 21: empty lists (rclpy cannot type them), counts below their range, cross-parameter checks
    ("queue_sim_node", ["-p", "rates:=[]"], ["rates", "[]", "an empty list", "one rate in [0, 1] per queue"]),
    ("queue_sim_node", ["-p", "max_steps:=-5"], ["max_steps", "-5", "an integer in [0, "]),
    ("queue_sim_node", ["-p", "max_steps:=[]"], ["max_steps", "[]", "an integer"]),
    ("queue_sim_node", ["-p", "rates:=[0.4]"], ["rates", "[0.4]", "2 arrival rates in [0, 1]", "'two_queue'"]),
    ("queue_sim_node", ["-p", "network:=path4"], ["rates", "[0.4, 0.4]", "4 arrival rates", "'path4'"]),
    ("queue_sim_node", ["-p", "switch_at:=10"], ["rates_after", "[0.0]", "2 arrival rates"]),
    ("queue_sim_node", ["-p", "seed:=-1"], ["seed", "-1", "an integer in [0, "]),
    ("queue_sim_node", ["-p", "network:="], ["network:=", "no value after :=", "''"]),
    # the mixer: message types, and every parameter checked with no controllers as with them
    ("mixer_node", ["-p", "state_type:=std_msgs/msg/String"],
     ["state_type", "'std_msgs/msg/String'", "cannot read", "sensor_msgs/msg/JointState"]),
    ("mixer_node", ["-p", "command_type:=os/path/join"], ["command_type", "'os/path/join'", "package/msg/Type"]),
    ("mixer_node", ["-p", "command_type:=std_msgs/msg/Nope"], ["command_type", "'std_msgs/msg/Nope'", "not installed"]),
    # an attribute of a message module that is no message class: refused by its missing type support
    ("mixer_node", ["-p", "controllers:=[a,b]", "-p", "command_type:=std_msgs/msg/_string"],
     ["command_type", "'std_msgs/msg/_string'", "no rosidl message type support"]),
    ("mixer_node", ["-p", "controllers:=[a,b]", "-p", "state_type:=std_srvs/srv/Trigger"],
     ["state_type", "'std_srvs/srv/Trigger'", "package/msg/Type"]),
    ("mixer_node", ["-p", "variant:=bogus"], ["variant", "'bogus'", "robust, paper"]),
    ("mixer_node", ["-p", "theta_init:=[1.0, 2.0, 3.0]"], ["theta_init", "[1.0, 2.0, 3.0]", "no controllers",
                                                           "one value per controller"]),
    ("mixer_node", ["-p", "fixed_probabilities:=[0.9, 0.9]"], ["fixed_probabilities", "[0.9, 0.9]", "sum to 1.8"]),
    ("mixer_node", ["-p", "controllers:=[a,b]", "-p", "algorithm:=fixed", "-p", "fixed_probabilities:=[0.9, 0.9]"],
     ["fixed_probabilities", "[0.9, 0.9]", "sum to 1.8", "2 non-negative numbers summing to 1"]),
    ("mixer_node", ["-p", "controllers:=[a,b]", "-p", "theta_init:=[1.0, 2.0, 3.0]"],
     ["theta_init", "needs 2 finite values", "[1.0, 2.0, 3.0]"]),
    ("mixer_node", ["-p", "controllers:=[a,b]", "-p", "critic_batch:=100000", "-p", "critic_iterations:=100000"],
     ["critic_batch", "10000000050 transitions", "whole_cycle", "max_cycle_rows = 100000"]),
    ("mixer_node", ["-p", "max_cycle_rows:=0"], ["max_cycle_rows", "= 0", "[1, 100000000]"]),
    ("mixer_node", ["-p", "controllers:=[a,b]", "-p", "truncated_topic:=truncated"],
     ["truncated_topic", "'truncated' needs done_topic"]),
    # an explicit twist type against use_stamped, with nothing to convert; no twist at all for a twist_mux
    ("mixer_node", ["-p", "command_type:=geometry_msgs/msg/Twist", "-p", "use_stamped:=true"],
     ["use_stamped", "true", "geometry_msgs/msg/Twist", "use_stamped: false"]),
    ("mixer_node", ["-p", "command_type:=std_msgs/msg/Int32"],
     ["command_type", "'std_msgs/msg/Int32'", "twist_mux", "geometry_msgs/msg/Twist or"]),
    # the same problems found in the other parameters of every executable (a sweep of [], -5, '')
    ("mixer_node", ["-p", "variant:=''"], ["variant", "''", "robust, paper"]),
    ("mixer_node", ["-p", "state_size:=-5"], ["state_size", "-5", "an integer in [0, 1000000]"]),
    ("mixer_node", ["-p", "controllers:=[a,b]", "-p", "seed:=-5"], ["seed", "-5", "an integer in [0, "]),
    ("mixer_node", ["-p", "checkpoint_period:=[]"], ["checkpoint_period", "[]", "an empty list", "an integer"]),
    ("queue_controller_node", ["-p", "name:=''"], ["name", "''", "letters, digits and _"]),
    ("lqr_controller_node", ["-p", "controller_name:=''"], ["controller_name", "''", "letters, digits and _"]),
    ("cartpole_sim_node", ["-p", "dt:=[]"], ["dt", "[]", "an empty list", "a number in [0.0001, 1]"]),
]
EXECUTABLE_MODULES = ("mixer_node", "queue_sim_node", "queue_controller_node", "cartpole_sim_node",
                      "lqr_controller_node", "recorder_node", "replay_node")


def test_every_bad_startup_value_is_one_fatal_line_and_exit_2(ros_domain_id: int, tmp_path: Path) -> None:
    discount_file = tmp_path / "discount.yaml"
    discount_file.write_text("mixer:\n  ros__parameters:\n    discount: 1.0\n")
    existing_dir = tmp_path / "not_a_bag"
    existing_dir.mkdir()
    fill = {"discount_file": str(discount_file), "existing_dir": str(existing_dir)}
    cases = [(m, [a.format(**fill) for a in args], [f.format(**fill) for f in frags]) for m, args, frags in CASES]
    assert {module for module, _, _ in cases} == set(EXECUTABLE_MODULES)
    failures = bad_startup_failures(cases, ros_domain_id)
    assert not failures, "\n".join(failures)


def test_every_executable_node_gets_the_checked_parameters() -> None:
    from rclpy.node import Node

    from improper_ros.nodes.checked_parameters import CheckedParameters

    for module_name in EXECUTABLE_MODULES:
        module = importlib.import_module(f"improper_ros.nodes.{module_name}")
        nodes = [cls for _, cls in inspect.getmembers(module, inspect.isclass)
                 if issubclass(cls, Node) and cls.__module__ == module.__name__]
        assert nodes, f"{module_name} defines no node class"
        for cls in nodes:
            assert issubclass(cls, CheckedParameters), f"{cls.__name__} does not derive from CheckedParameters"
            assert cls.__mro__.index(CheckedParameters) < cls.__mro__.index(Node), (
                f"{cls.__name__}: CheckedParameters must come before Node among its bases"
            )
