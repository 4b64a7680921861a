"""ROS 2 bridge of the twin (rclpy, Fast DDS): ship, whales, planner and scheduler nodes.

Optional: only ``mute simulate --ros`` imports this package, and nothing in the
core imports it, so the core runs without rclpy. Import :class:`RosBridge`
from :mod:`mute_console.ros.bridge`.
"""
