"""Experiments, by job: paper/ runs in-process (no ROS), demos/ start ROS graphs, cli/ is `improper-ros`."""
