"""Tests of the calibration subpackage (issue 18)."""
