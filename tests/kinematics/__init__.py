"""Tests of `parallel_robots.kinematics`."""
