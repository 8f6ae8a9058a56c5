"""Compile the pursuit model's kernels ahead: ``python -m models.pursuit.warmup``.

``make install`` runs it, so that a first run does not wait for the compiler: the model's step
(``engine="fast"``) and, when PettingZoo is installed, the environment's and the vector
environment's steps. numba caches them on disk; with a warm cache this takes a few seconds.
"""

from __future__ import annotations

import importlib.util
import time

from models.pursuit.model import PursuitModel

__all__ = ["warm_up"]


def warm_up() -> float:
    """Compile the kernels now (numba caches them on disk); returns the seconds it took."""
    start = time.perf_counter()
    for algorithm in ("improved", "conventional"):
        model = PursuitModel(engine="fast", algorithm=algorithm, seed=0, n_trials=1)
        model.advance(3)
        model.step()
    if importlib.util.find_spec("pettingzoo") is not None:
        from models.pursuit.env import parallel_env, vector_env

        env = parallel_env(n_predators=2, n_preys=1)
        env.reset(seed=0)
        env.step(dict.fromkeys(env.agents, 0))
        venv = vector_env(2, n_predators=2, n_preys=1)
        venv.reset(seed=0)
        venv.step([0] * venv.num_rows)
    return time.perf_counter() - start


if __name__ == "__main__":
    print(f"seqq: the fast engine's kernels are ready ({warm_up():.1f} s)")
