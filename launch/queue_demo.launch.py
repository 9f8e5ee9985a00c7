"""The queue demo graph for a full ROS 2 install: `ros2 launch improper_ros queue_demo.launch.py`.

queue_sim, two queue_controllers (serve:0, serve:1) and the mixer, as `make demo` runs them (without
the recorder). `--show-args` lists the arguments; each applies to every node. The simulator stops
after `max_steps` slots (0: never) and then the whole launch shuts down, instead of leaving the
rest of the graph idle.
"""

from launch import LaunchDescription
from launch.substitutions import LaunchConfiguration

from improper_ros.experiments.demos.launch_files import demo_arguments, demo_description, node

KNOBS = {
    "max_steps": ("20000", "Slots queue_sim runs before the launch ends (make demo's default); 0: run until Ctrl-C"),
    "rates": ("[0.4, 0.4]", "Bernoulli arrival rate of each queue, e.g. [0.4, 0.3]"),
}


def generate_launch_description() -> LaunchDescription:
    arguments = demo_arguments("queue_demo.yaml", "serve0, serve1, mixer, queue_sim", "queue_sim's /clock", KNOBS)
    nodes = [node("queue_controller", "serve0"), node("queue_controller", "serve1"), node("mixer", "mixer")]
    return demo_description(arguments, "queue_sim", {name: LaunchConfiguration(name) for name in KNOBS}, nodes)
