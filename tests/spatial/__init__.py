"""Tests of `parallel_robots.spatial` (Taghirad Ch. 2)."""
