"""Headless runs: trials, worker pools, learning jobs, benchmarks."""
