"""Tests of `parallel_robots.differential`."""
