"""Helpers for tests and benchmarks (untrained policies of the trained architecture); never imported by nodes."""
