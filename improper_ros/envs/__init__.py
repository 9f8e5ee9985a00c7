"""Pure python simulators (no ROS): queueing networks, pybullet cartpole."""
