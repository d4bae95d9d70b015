"""Tests of `parallel_robots.statics`."""
