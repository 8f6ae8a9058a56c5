"""seqq.lifetime: a finished Mesa model can be garbage-collected."""

from __future__ import annotations

import gc
import weakref

import mesa

from seqq.lifetime import release_model


class _Counted(mesa.Model):
    def __init__(self) -> None:
        super().__init__()
        mesa.Agent.create_agents(self, 3)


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
    from seqq.experiments.batch import _run_task, _Task, plan_runs
    from tests.experiments.toy_model import ToyModel

    gc.collect()
    before = sum(isinstance(o, mesa.Model) for o in gc.get_objects())
    for run in plan_runs(ToyModel, {"rate": [0.5]}, iterations=5):
        assert _run_task(_Task(ToyModel, run, 20, 1, True)).record["status"] == "ok"
    env = parallel_env(max_trial_steps=5)
    for seed in range(5):
        env.reset(seed=seed)
    env.close()
    gc.collect()
    assert sum(isinstance(o, mesa.Model) for o in gc.get_objects()) == before
