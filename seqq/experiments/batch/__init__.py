"""Parameter sweeps that stream to disk, resume after a crash and run on any executor.

:func:`run_sweep` runs a Mesa model over the product of parameter values, like
``mesa.batch_run``, and keeps its argument names where they mean the same thing. It adds
what a long study needs: a distinct, reproducible seed for every replicate; results written
to disk as each run finishes (one Parquet part per table per run, plus a JSON record);
resuming an interrupted sweep; failed runs recorded with their traceback while the sweep
goes on; and any :class:`concurrent.futures.Executor`, from local processes to a Dask
cluster. :func:`load_results` reads a sweep folder back, its tables on demand.
docs/sweeps.md is the user guide.

The package follows a sweep's life, one module each:

- :mod:`~seqq.experiments.batch.plan`: the settings, the grid, run ids and seeds
  (:func:`plan_runs`);
- :mod:`~seqq.experiments.batch.store`: the folder's layout, its atomic files, what counts as
  finished;
- :mod:`~seqq.experiments.batch.run`: one run in a worker, the driver (:func:`run_sweep`) and
  the executors (:func:`local_processes`, :func:`dask_executor`);
- :mod:`~seqq.experiments.batch.results`: the folder read back (:func:`load_results`,
  :class:`Results`).
"""

from seqq.experiments.batch.plan import (
    MAX_SEED,
    SEED,
    SEED_MODES,
    SETTINGS,
    RunSpec,
    derive_seed,
    plan_runs,
)
from seqq.experiments.batch.results import Results, Where, load_results, system_allocator
from seqq.experiments.batch.run import (
    MissingExtraError,
    SweepAbortedError,
    SweepSummary,
    dask_executor,
    local_processes,
    run_sweep,
)
from seqq.experiments.batch.store import AGENTS, RUNS, STEPS
from seqq.lazy import moved_names

__all__ = [
    "AGENTS",
    "MAX_SEED",
    "RUNS",
    "SEED",
    "SEED_MODES",
    "SETTINGS",
    "STEPS",
    "MissingExtraError",
    "Results",
    "RunSpec",
    "SweepAbortedError",
    "SweepSummary",
    "Where",
    "dask_executor",
    "derive_seed",
    "load_results",
    "local_processes",
    "plan_runs",
    "run_sweep",
    "system_allocator",
]

# ``load_results`` gives the lazy reader that ``scan_results`` gave, with the same methods.
__getattr__ = moved_names(
    __name__,
    {
        "ResultsScan": "seqq.experiments.batch.Results",
        "scan_results": "seqq.experiments.batch.load_results",
    },
)
