"""In-process experiments (no ROS): the paper's cases, runner, tables and report, and the queue and
cartpole experiments of `improper-ros experiment`. Nothing here imports rclpy."""
