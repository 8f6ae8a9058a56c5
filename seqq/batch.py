"""Deprecated: sweeps moved to :mod:`seqq.experiments.batch`.

Each name below still imports from here for one release, with a ``DeprecationWarning``.
"""

from seqq.lazy import moved_names

__getattr__ = moved_names(
    __name__,
    {
        name: f"seqq.experiments.batch.{name}"
        for name in (
            "SweepAbortedError",
            "dask_executor",
            "load_results",
            "plan_runs",
            "run_sweep",
        )
    },
)
