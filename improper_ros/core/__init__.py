"""Pure numpy algorithms. Nothing below this package may import rclpy."""
