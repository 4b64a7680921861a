"""Digital-twin runtime: shared state, clock, agents, recording, replay (no rclpy, no viser)."""
