"""Tests of `parallel_robots.stiffness`."""
