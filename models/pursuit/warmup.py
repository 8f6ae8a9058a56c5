"""Compile the pursuit model's kernels ahead: ``python -m models.pursuit.warmup``.

``make install`` runs it, so that a first run does not wait for the compiler: the model's step
(``engine="fast"``) and, when PettingZoo is installed, the environment's and the vector
environment's steps. numba caches them on disk; with a warm cache this takes a few seconds.
The app starts :func:`warm_up_in_background` when its page first shows on a machine whose
cache does not hold the model's step, and its steps :func:`wait_for_background`.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import time
from collections.abc import Sequence

from models.pursuit.model import PursuitModel

__all__ = ["main", "wait_for_background", "warm_up", "warm_up_in_background", "warm_up_model"]

#: The process of :func:`warm_up_in_background`, once started from this one.
_BACKGROUND: list[subprocess.Popen] = []


def warm_up_model() -> None:
    """Compile the model's step (``engine="fast"``), by stepping a model of each algorithm."""
    for algorithm in ("improved", "conventional"):
        model = PursuitModel(engine="fast", algorithm=algorithm, seed=0, n_trials=1)
        model.advance(3)
        model.step()


def warm_up_in_background() -> subprocess.Popen:
    """``python -m models.pursuit.warmup --model`` in a process of its own, started once.

    A process, not a thread: numba's compiler holds the interpreter's lock through long calls,
    so a thread would stall everything else in this process (an app's page) until it is
    done. The compile lands in numba's cache on disk, where this process finds it.
    """
    if not _BACKGROUND:
        command = [sys.executable, "-m", "models.pursuit.warmup", "--model"]
        _BACKGROUND.append(subprocess.Popen(command, stdin=subprocess.DEVNULL))
    return _BACKGROUND[0]


def wait_for_background() -> None:
    """Wait for the process of :func:`warm_up_in_background`, if one was started.

    A step that waits for it loads the kernel from the cache instead of compiling it a second
    time beside it.
    """
    if _BACKGROUND:
        _BACKGROUND[0].wait()


def warm_up() -> float:
    """Compile the kernels now (numba caches them on disk); returns the seconds it took."""
    start = time.perf_counter()
    warm_up_model()
    if importlib.util.find_spec("pettingzoo") is not None:
        from models.pursuit.env import parallel_env, vector_env

        env = parallel_env(n_predators=2, n_preys=1)
        env.reset(seed=0)
        env.step(dict.fromkeys(env.agents, 0))
        venv = vector_env(2, n_predators=2, n_preys=1)
        venv.reset(seed=0)
        venv.step([0] * venv.num_rows)
    return time.perf_counter() - start


def main(argv: Sequence[str] | None = None) -> int:
    """Compile the kernels ahead and say how long it took."""
    parser = argparse.ArgumentParser(prog="python -m models.pursuit.warmup")
    parser.add_argument("--model", action="store_true", help="only the model's step")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    if args.model:
        warm_up_model()
    else:
        warm_up()
    print(f"seqq: the fast engine's kernels are ready ({time.perf_counter() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
