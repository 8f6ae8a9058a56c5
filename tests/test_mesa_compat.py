"""seqq.mesa_compat: each private Mesa name seqq uses, checked on the Mesa this runs on."""

from __future__ import annotations

import gc
import pickle
import weakref

import mesa
import numpy as np
import pytest

from models.foraging import ForagingModel
from models.pursuit import PursuitModel
from models.pursuit.agents import Predator, Prey
from seqq import mesa_compat
from seqq.mesa_compat import (
    MESA_VERSION,
    MODEL_HAS_TIME,
    clear_cell_caches,
    count_steps,
    drop_cell_pickles,
    forget_agent_ids,
    relink_positions,
    reporter_columns,
)
from seqq.toolkit.signature import mesa_arguments


class _Counted(mesa.Model):
    def __init__(self) -> None:
        super().__init__(rng=0)
        self.bodies = 0

    def step(self) -> None:
        self.bodies += 1


def test_the_version_and_the_clock_agree() -> None:
    assert MESA_VERSION[:2] >= (3, 3)
    assert (MESA_VERSION[:2] >= (3, 4)) == MODEL_HAS_TIME
    assert (MESA_VERSION[:2] >= (3, 4)) == mesa_compat.BATCH_RUN_TAKES_RNG
    assert (MESA_VERSION[:2] >= (3, 5)) == mesa_compat.MODEL_HAS_EVENTS
    assert mesa_compat.MODEL_HAS_EVENTS == mesa_compat.BATCH_RUN_KEEPS_LAST_ROW


@pytest.mark.parametrize("n", [0, 1, 7, 250])
def test_counted_steps_keep_the_clock_and_the_next_step_right(n: int) -> None:
    model = _Counted()
    model.step()
    count_steps(model, n)
    assert model.steps == 1 + n and model.bodies == 1
    model.step()
    assert model.steps == 2 + n and model.bodies == 2  # exactly one step, not the skipped ones
    if MODEL_HAS_TIME:
        assert model.time == model.steps


@pytest.mark.skipif(not mesa_compat.MODEL_HAS_EVENTS, reason="Mesa 3.3 and 3.4 have no event list")
def test_counted_steps_fire_the_events_scheduled_on_the_way() -> None:
    model = _Counted()
    fired: list[float] = []

    class Note:
        def __call__(self) -> None:
            fired.append(model.time)

    note = Note()
    model.schedule_event(note, at=3.5)
    count_steps(model, 10)
    assert fired == [3.5]
    assert model.steps == 10 and model.time == 10 and model.bodies == 0
    model.step()
    assert model.bodies == 1 and model.steps == 11


def test_the_compiled_engine_files_its_agents_under_the_public_classes() -> None:
    model = PursuitModel(engine="fast", n_predators=5, n_preys=2, seed=1, n_trials=1)
    assert len(model.agents_by_type[Predator]) == 5
    assert len(model.agents_by_type[Prey]) == 2
    assert set(model.agent_types) == {Predator, Prey}
    prey = model.preys[0]
    prey.remove()
    assert len(model.agents_by_type[Prey]) == 1
    assert prey not in model.agents and len(model.agents) == 6


def test_positions_relink_after_unpickling() -> None:
    model = PursuitModel(engine="mesa", n_predators=4, n_preys=1, seed=2, n_trials=2)
    copy = pickle.loads(pickle.dumps(model))
    view = relink_positions(copy.space)
    assert np.shares_memory(view, copy.space._agent_positions)
    assert copy.space.agent_positions is view
    for _ in range(5):
        model.step()
        copy.step()
    assert (model.space.agent_positions == copy.space.agent_positions).all()


def test_the_agent_id_counter_lets_a_model_go() -> None:
    model = _Counted()
    mesa.Agent.create_agents(model, 3)
    alive = weakref.ref(model)
    forget_agent_ids(model)
    del model
    gc.collect()
    assert alive() is None


def test_the_cell_caches_let_a_grid_model_go_and_pickling_survives_them() -> None:
    model = ForagingModel(n_robots=3, width=10, height=10, n_patches=1, n_trials=2, seed=4)
    for _ in range(40):
        model.step()
    drop_cell_pickles(model.grid)
    copy = pickle.loads(pickle.dumps(model))
    for _ in range(10):
        model.step()
        copy.step()
    assert model.trials_frame().equals(copy.trials_frame())
    alive = weakref.ref(model)
    forget_agent_ids(model)
    clear_cell_caches()
    del model
    gc.collect()
    assert alive() is None


def test_reporter_columns_are_the_collected_lists() -> None:
    model = PursuitModel(n_predators=3, n_preys=1, seed=1, n_trials=1, max_trial_steps=4)
    model.step()
    columns = reporter_columns(model.datacollector)
    frame = model.datacollector.get_model_vars_dataframe()
    assert list(columns) == list(frame.columns)
    assert columns["Trial"] == frame["Trial"].tolist()


def _twice(model: mesa.Model) -> int:
    return model.count * 2


class _Reported(mesa.Model):
    """Every kind of reporter Mesa takes, some values that deepcopy copies, and agents."""

    def __init__(self, collector: type, agents: bool) -> None:
        super().__init__(rng=3)
        self.count, self.share, self.label, self.nothing = 0, 0.5, "a", None
        self.flags: list[bool] = []
        self.numbers = np.zeros(2)
        mesa.Agent.create_agents(self, 3)
        self.datacollector = collector(
            model_reporters={
                "Count": "count",
                "Share": "share",
                "Label": "label",
                "Nothing": "nothing",
                "Flags": "flags",  # a list: each row its own copy
                "Numbers": "numbers",
                "Function": _twice,
                "Method": self.doubled,
                "Listed": [pow, [2, 3]],
            },
            agent_reporters={"Id": "unique_id"} if agents else None,  # not picklable
        )

    def doubled(self) -> float:
        return self.share * 2

    def step(self) -> None:
        self.count += 1
        self.share /= 3
        self.label += "b"
        self.flags.append(self.count % 2 == 0)
        self.numbers += 1
        self.datacollector.collect(self)


def _collected(collector: type, agents: bool = False, pickled_at: int = 2) -> mesa.Model:
    model = _Reported(collector, agents)
    model.datacollector.collect(model)
    for k in range(5):
        if k == pickled_at and not agents:
            model = pickle.loads(pickle.dumps(model))
        model.step()
    return model


def test_the_step_collector_collects_what_mesas_does() -> None:
    mine, theirs = _collected(mesa_compat.StepCollector), _collected(mesa.DataCollector)
    for name, column in theirs.datacollector.model_vars.items():
        got = mine.datacollector.model_vars[name]
        assert len(got) == len(column) == 6
        for a, b in zip(got, column, strict=True):
            assert type(a) is type(b)
            assert np.array_equal(a, b) if isinstance(b, np.ndarray) else a == b
    flags = mine.datacollector.model_vars["Flags"]
    assert flags[1] == [False] and flags[-1] == [False, True, False, True, False]
    assert flags[-1] is not mine.flags  # copied, as Mesa copies it
    times = "_collection_steps"  # Mesa 3.5 and later: the rows' times, which batch_run reads
    assert getattr(mine.datacollector, times, None) == getattr(theirs.datacollector, times, None)


def test_the_step_collector_collects_the_agents_as_mesa_does() -> None:
    mine = _collected(mesa_compat.StepCollector, agents=True)
    theirs = _collected(mesa.DataCollector, agents=True)
    frame = mine.datacollector.get_agent_vars_dataframe()
    assert len(frame) == 18 and frame.equals(theirs.datacollector.get_agent_vars_dataframe())
    assert mine.datacollector.model_vars["Count"] == [0, 1, 2, 3, 4, 5]


def test_the_step_collector_keeps_the_times_with_attribute_reporters_only() -> None:
    model = mesa.Model(rng=0)
    model.value = 1
    collector = mesa_compat.StepCollector(model_reporters={"Value": "value"})
    reference = mesa.DataCollector(model_reporters={"Value": "value"})
    for _ in range(3):
        collector.collect(model)
        reference.collect(model)
        model.value += 1
    assert collector.model_vars == reference.model_vars == {"Value": [1, 2, 3]}
    assert getattr(collector, "_collection_steps", None) == getattr(
        reference, "_collection_steps", None
    )


def test_mesa_rng_is_the_seed_and_a_scenario_is_read() -> None:
    a = PursuitModel(seed=5, n_trials=1, max_trial_steps=3)
    b = PursuitModel(rng=5, n_trials=1, max_trial_steps=3)
    assert b.params["seed"] == 5
    a.run_model()
    b.run_model()
    assert a.trials_frame().equals(b.trials_frame())
    assert mesa_arguments({"rng": 3, "n_trials": 2}) == {"seed": 3, "n_trials": 2}
    with pytest.raises(ValueError, match="give seed or rng, not both; actual values: 1, 2"):
        PursuitModel(seed=1, rng=2)
    with pytest.raises(TypeError, match=r"rng must be an integer seed .* actual value: 1\.5"):
        PursuitModel(rng=1.5)


@pytest.mark.skipif(not mesa_compat.MODEL_HAS_EVENTS, reason="Mesa 3.3 and 3.4 have no Scenario")
def test_a_mesa_scenario_sets_the_parameters_and_the_seed() -> None:
    from mesa.experimental.scenarios import Scenario

    model = PursuitModel(scenario=Scenario(rng=7, n_predators=6), n_trials=1)
    assert model.params["seed"] == 7 and model.params["n_predators"] == 6
    PursuitModel(scenario=Scenario(), n_trials=1)  # what Mesa's Reset passes
    with pytest.raises(ValueError, match="n_predators is given twice, 5 and the scenario's 6"):
        PursuitModel(scenario=Scenario(n_predators=6), n_predators=5)
    with pytest.raises(TypeError, match="unknown parameter 'colour'"):
        PursuitModel(scenario=Scenario(colour="red"))


@pytest.mark.parametrize("app", ["models.pursuit.app", "models.foraging.app"])
def test_importing_an_app_prints_no_warning_of_mesas_own_hooks(app: str) -> None:
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-W", "default", "-c", f"import {app}"],
        capture_output=True, text=True, timeout=300, check=True,
    )  # fmt: skip
    assert "use_state" not in done.stderr and "rules-of-hooks" not in done.stderr


def test_the_hidden_hook_warning_is_mesas_alone() -> None:
    import warnings

    import seqq

    text = "{}: ComponentsView: `use_state` found despite early return on line 376"
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("default")
        import importlib

        importlib.reload(seqq)  # the filter again, inside this catch_warnings
        for where, name in (
            ("/x/mesa/visualization/solara_viz.py:399", "ComponentsView"),
            ("/x/mymodel/app.py:12", "ComponentsView"),
            ("/x/mesa/visualization/solara_viz.py:399", "SomethingElse"),
        ):
            warnings.warn_explicit(
                text.format(where).replace("ComponentsView", name), UserWarning,
                "validate_hooks.py", 126, module="solara.validate_hooks",
            )  # fmt: skip
    assert len(seen) == 2  # the user's own components and Mesa's others still warn
