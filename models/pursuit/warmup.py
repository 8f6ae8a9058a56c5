"""Compile the pursuit model's kernel ahead: ``python -m models.pursuit.warmup``.

``make install`` runs it, so that the first run of the fast engine does not wait 20-40 s for
the compiler; numba caches the result on disk, and with a warm cache this takes a second.
"""

from __future__ import annotations

import time

from models.pursuit.model import PursuitModel

__all__ = ["warm_up"]


def warm_up() -> float:
    """Compile the kernel now (numba caches it on disk); returns the seconds it took."""
    start = time.perf_counter()
    for algorithm in ("improved", "conventional"):
        model = PursuitModel(engine="fast", algorithm=algorithm, seed=0, n_trials=1)
        model.advance(3)
        model.step()
    return time.perf_counter() - start


if __name__ == "__main__":
    print(f"seqq: the fast engine's kernel is ready ({warm_up():.1f} s)")
