"""Thin rclpy adapters: each node turns messages into calls on the core."""
