"""Tests of `parallel_robots.model`."""
