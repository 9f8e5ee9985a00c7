"""In-process reproductions of the paper's experiments (no ROS)."""
