"""Sweeps moved to :mod:`seqq.experiments.batch`; the names documented here still import."""

from seqq.experiments.batch import (
    SweepAbortedError,
    dask_executor,
    load_results,
    plan_runs,
    run_sweep,
)

__all__ = ["SweepAbortedError", "dask_executor", "load_results", "plan_runs", "run_sweep"]
