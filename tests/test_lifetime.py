"""seqq.lifetime: a finished Mesa model can be garbage-collected."""

from __future__ import annotations

import gc
import tracemalloc
import weakref

import mesa
import pytest

from seqq.lifetime import release_model


class _Counted(mesa.Model):
    def __init__(self) -> None:
        super().__init__()
        mesa.Agent.create_agents(self, 3)


def _models_alive() -> int:
    # type(), not isinstance(): Mesa 3.5 keeps weak proxies, and a dead one raises there
    return sum(issubclass(type(o), mesa.Model) for o in gc.get_objects())


def test_a_released_model_is_collected() -> None:
    model = _Counted()
    alive = weakref.ref(model)
    release_model(model)
    del model
    gc.collect()
    assert alive() is None


def test_release_is_harmless_for_anything_else() -> None:
    release_model(object())
    release_model(_Counted())


def test_sweep_runs_and_environment_episodes_leave_no_model_alive() -> None:
    from models.pursuit.env import parallel_env
    from seqq.experiments.batch import plan_runs
    from seqq.experiments.batch.run import _run_task, _Task
    from tests.experiments.toy_model import ToyModel

    gc.collect()
    before = _models_alive()
    for run in plan_runs(ToyModel, {"rate": [0.5]}, iterations=5):
        assert _run_task(_Task(ToyModel, run, 20, 1, True)).record["status"] == "ok"
    env = parallel_env(max_trial_steps=5)
    for seed in range(5):
        env.reset(seed=seed)
    env.close()
    gc.collect()
    assert _models_alive() == before


def _short_foraging_run(seed: int) -> None:
    from models.foraging import ForagingModel

    model = ForagingModel(
        n_robots=3, width=10, height=10, n_patches=1, sensing_radius=2, n_trials=2,
        max_trial_steps=15, seed=seed,
    )  # fmt: skip
    model.run_model()
    release_model(model)


def test_a_released_grid_model_is_collected() -> None:
    """Mesa's class-wide cache of Cell.get_neighborhood would keep the grid's cells alive."""
    from models.foraging import ForagingModel

    model = ForagingModel(n_robots=3, width=10, height=10, n_patches=1, n_trials=1, seed=1)
    model.run_model()
    alive = weakref.ref(model)
    release_model(model)
    del model
    gc.collect()
    assert alive() is None


@pytest.mark.slow
def test_three_hundred_foraging_runs_keep_memory_flat() -> None:
    for seed in range(20):  # the imports' and caches' first allocations
        _short_foraging_run(seed)
    gc.collect()
    tracemalloc.start()
    try:
        start = tracemalloc.get_traced_memory()[0]
        for seed in range(20, 320):
            _short_foraging_run(seed)
        gc.collect()
        growth = tracemalloc.get_traced_memory()[0] - start
    finally:
        tracemalloc.stop()
    assert growth < 20 * 2**20, f"{growth / 2**20:.1f} MB after 300 runs"
