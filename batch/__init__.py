"""Experiment definitions (sweep files) that reproduce the paper and sweep its parameters."""
