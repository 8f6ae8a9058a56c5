"""Sweep files moved to :mod:`seqq.experiments.sweepfile`; ``load_sweep`` still imports here."""

from seqq.experiments.sweepfile import SweepFileError, SweepSpec, load_sweep

__all__ = ["SweepFileError", "SweepSpec", "load_sweep"]
