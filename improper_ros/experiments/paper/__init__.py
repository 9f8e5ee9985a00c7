"""The paper's reproduction, in process (no ROS): its cases, runner, trial tasks, tables, sweeps and report,
and the queue and cartpole experiments of `improper-ros experiment`. Nothing here imports rclpy."""
