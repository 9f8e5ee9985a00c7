"""The cartpole demo graph for a full ROS 2 install: `ros2 launch improper_ros cartpole_demo.launch.py`.

cartpole_sim (pybullet), two unstable LQR gains k1, k2 and the mixer learning to mix them with
SPGE, as `make demo-cartpole` runs them (without the recorder and the final evaluation).
`--show-args` lists the arguments; each applies to every node. The simulator stops after `steps`
steps (0: never) and then the whole launch shuts down.
"""

from launch import LaunchDescription
from launch.substitutions import LaunchConfiguration

from improper_ros.experiments.demos.launch_files import demo_arguments, demo_description, node

KNOBS = {
    "steps": ("150000", "Simulator steps before the launch ends (make demo-cartpole's default); 0: run until Ctrl-C"),
    "episode_steps": ("201", "Steps after which an episode is cut and reset"),
    "urdf": ("gym", "gym (l = 0.5 m), paper (l = 1 m) or a URDF"),
    "gui": ("false", "Open the pybullet GUI"),
}
# cartpole_sim's parameter for each knob
SIMULATOR = {"stop_after": "steps", "max_steps": "episode_steps", "urdf": "urdf", "gui": "gui"}


def generate_launch_description() -> LaunchDescription:
    arguments = demo_arguments("cartpole_demo.yaml", "cartpole_sim, k1, k2, mixer", "cartpole_sim's /clock", KNOBS)
    nodes = [node("lqr_controller", "k1"), node("lqr_controller", "k2"), node("mixer", "mixer")]
    simulator = {parameter: LaunchConfiguration(knob) for parameter, knob in SIMULATOR.items()}
    return demo_description(arguments, "cartpole_sim", simulator, nodes)
