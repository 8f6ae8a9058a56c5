"""Deprecated: sweep files moved to :mod:`seqq.experiments.sweepfile`.

Each name below still imports from here for one release, with a ``DeprecationWarning``.
"""

from seqq.lazy import moved_names

__getattr__ = moved_names(
    __name__,
    {
        name: f"seqq.experiments.sweepfile.{name}"
        for name in ("SweepFileError", "SweepSpec", "load_sweep")
    },
)
