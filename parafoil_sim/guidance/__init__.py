"""Guidance: the reference law a stack can start from (pure, no ROS)."""
