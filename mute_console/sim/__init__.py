"""Digital-twin runtime: shared state, clock, agents, logger, playback, replay (no rclpy, no viser)."""
