"""Kept for callers of the old module (e.g. sim_node): the process main loop now lives in
stream.py and uses the stock MultiThreadedExecutor (public rclpy APIs only)."""
from .stream import spin_until_stopped  # noqa: F401
