"""The foraging model: invariants on every step, determinism, pickling, sweeps, knowledge files,
and that it is built on the public toolkit only."""

from __future__ import annotations

import ast
import hashlib
import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from models.foraging import ForagingModel
from models.foraging.agents import CARRYING
from seqq.learners import ALGORITHMS
from seqq.mesa_compat import batch_run

ROOT = Path(__file__).resolve().parents[2]
SMALL = dict(n_trials=3, max_trial_steps=120)


def check_invariants(model: ForagingModel) -> None:
    cells = [robot.cell.coordinate for robot in model.robots]
    assert len(set(cells)) == len(cells), "two robots share a cell"
    for x, y in cells:
        assert 0 <= x < model.width and 0 <= y < model.height
    assert (model.food >= 0).all()
    assert model.food_left == int(model.food.sum())
    carrying = sum(robot.carrying for robot in model.robots)
    assert model.food_left + model.delivered + carrying == model.food_total
    assert len(model.knowledge.rules) <= 2**9
    assert all(v == 0.0 for v in model.knowledge.rules.q[0]), "R_0 is never learned"
    for patch in model.knowledge.targets.targets:
        assert model.patch_food[patch] > 0, "K holds an emptied patch"
    assert 0 <= model.searching <= model.s0 <= model.n_robots
    for robot in model.robots:
        assert 0 <= robot.state < 2**9
        assert robot.mode in ("tracking", "guided", "searching")
        if model.trial_step > 0:
            assert 0 <= robot.action < 8
        if robot.state & CARRYING:  # carrying, it senses the nest: exactly one direction
            assert bin(robot.state & 0xFF).count("1") == 1


def positions(model: ForagingModel) -> list[tuple[int, int]]:
    return [robot.cell.coordinate for robot in model.robots]


@pytest.mark.parametrize("algorithm", sorted(ALGORITHMS))
def test_every_algorithm_keeps_the_invariants(algorithm: str) -> None:
    model = ForagingModel(algorithm=algorithm, seed=3, **SMALL)
    check_invariants(model)
    while model.running:
        model.step()
        check_invariants(model)
    trials = model.trials_frame()
    assert list(trials["trial"]) == [1, 2, 3]
    assert (trials["delivered"] <= trials["food_total"]).all()
    assert (trials["completed"] == (trials["delivered"] == trials["food_total"])).all()


def test_same_seed_same_run_different_seed_different_run() -> None:
    runs = []
    for seed in (5, 5, 6):
        model = ForagingModel(seed=seed, **SMALL)
        trace = []
        while model.running:
            model.step()
            trace.append(positions(model))
        runs.append((trace, model.knowledge.rules.q, model.trials_frame()))
    assert runs[0][0] == runs[1][0] and runs[0][1] == runs[1][1]
    assert runs[0][2].equals(runs[1][2])
    assert runs[0][0] != runs[2][0]


def test_pickle_after_many_steps_continues_identically() -> None:
    """Mesa's grid caches neighbourhoods on its cells, which made deep pickles; not here."""
    model = ForagingModel(seed=8, n_trials=4, max_trial_steps=200)
    for _ in range(350):
        model.step()
    copy = pickle.loads(pickle.dumps(model))
    while model.running:
        model.step()
        copy.step()
        assert positions(model) == positions(copy)
    assert model.knowledge.rules.q == copy.knowledge.rules.q
    assert model.trials_frame().equals(copy.trials_frame())


def test_the_knowledge_base_shares_patches_and_guides_robots() -> None:
    model = ForagingModel(algorithm="improved", seed=1, n_trials=1, max_trial_steps=300)
    guided = 0
    seen_targets = 0
    while model.running:
        model.step()
        guided += sum(robot.mode == "guided" for robot in model.robots)
        seen_targets = max(seen_targets, model.n_targets)
    assert seen_targets >= 1 and guided > 0
    conventional = ForagingModel(algorithm="conventional", seed=1, n_trials=1, max_trial_steps=300)
    while conventional.running:
        conventional.step()
        assert conventional.n_targets == 0
        assert all(robot.mode != "guided" for robot in conventional.robots)


def test_the_knowledge_base_helps_on_this_task_too() -> None:
    """Over 10 trials and 4 seeds, improved finishes in fewer steps than conventional."""
    steps = {}
    for algorithm in ("improved", "conventional"):
        total = 0
        for seed in range(4):
            model = ForagingModel(algorithm=algorithm, seed=seed, n_trials=10, max_trial_steps=400)
            model.run_model()
            total += model.trials_frame()["steps"].sum()
        steps[algorithm] = total
    assert steps["improved"] < 0.8 * steps["conventional"]


def test_a_saved_team_warm_starts_and_a_pursuit_team_is_refused(tmp_path: Path) -> None:
    trained = ForagingModel(seed=2, **SMALL)
    trained.run_model()
    path = trained.knowledge.save(tmp_path / "team.json")
    warm = ForagingModel(seed=3, knowledge=path, **SMALL)
    assert warm.knowledge.rules.keys == trained.knowledge.rules.keys
    assert warm.knowledge.rules.q == trained.knowledge.rules.q
    assert warm.learner.tables == trained.learner.tables
    assert warm.knowledge.rules.n_actions == 8 and warm.knowledge.rules.n_sectors == 9
    from models.pursuit import PursuitModel

    pursuit = PursuitModel(seed=1, n_trials=1, max_trial_steps=20)
    pursuit.run_model()
    other = pursuit.knowledge.save(tmp_path / "pursuit.json")
    with pytest.raises(ValueError, match=r"PursuitModel \(models.pursuit.model\) saved it"):
        ForagingModel(knowledge=other, **SMALL)
    import json

    doc = json.loads(other.read_text())
    del doc["model"]  # a file that does not say which model saved it: its bits still differ
    other.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="n_state_bits was 8 when it was saved, this model has 9"):
        ForagingModel(knowledge=other, **SMALL)


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("n_robots", 0, r"n_robots must be an integer in \[1, 100000\], actual value: 0"),
        ("sensing_radius", 1.5, r"sensing_radius must be an integer in \[1, 20\], actual"),
        ("algorithm", "best", r"algorithm must be one of .*actual value: 'best'"),
        ("width", 4, r"width must be an integer in \[5, 2000\], actual value: 4"),
    ],
)
def test_bad_parameters_are_one_clear_error(name: str, value, message: str) -> None:
    with pytest.raises((TypeError, ValueError), match=message):
        ForagingModel(**{name: value})


def test_a_crowded_grid_is_refused_before_anything_is_built() -> None:
    with pytest.raises(ValueError, match="need 284 cells"):
        ForagingModel(width=10, height=10, n_robots=50, n_patches=25)


def built_unless_crowded(**params) -> ForagingModel:
    """The model, or (through ``assume``) none when the build refuses a crowded grid.

    A crowded grid is refused with one clear message; any other failure fails the test.
    """
    try:
        return ForagingModel(**params)
    except ValueError as exc:
        assume(not any(w in str(exc) for w in ("cells", "must fit", "no room", "may not fit")))
        raise


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n_robots=st.integers(1, 25),
    width=st.integers(8, 30),
    height=st.integers(8, 30),
    n_patches=st.integers(1, 4),
    patch_radius=st.integers(0, 2),
    food_per_cell=st.integers(1, 3),
    sensing_radius=st.integers(1, 3),
    nest_radius=st.integers(0, 2),
    algorithm=st.sampled_from(sorted(ALGORITHMS)),
    seed=st.integers(0, 2**32),
)
def test_any_valid_parameter_set_runs_with_the_invariants(**params) -> None:
    model = built_unless_crowded(n_trials=2, max_trial_steps=30, **params)
    while model.running:
        model.step()
        check_invariants(model)


def test_patches_that_a_later_trial_could_not_place_are_refused_at_build() -> None:
    """Found by a sweep: this set built, then failed to place its patches in trial 2."""
    params = dict(
        n_robots=1, width=19, height=10, n_patches=3, patch_radius=2, food_per_cell=1,
        sensing_radius=1, nest_radius=1, algorithm="conventional", seed=1,
    )  # fmt: skip
    with pytest.raises(ValueError, match=r"n_patches=3 .* at most 1 always fit"):
        ForagingModel(n_trials=2, max_trial_steps=30, **params)
    model = ForagingModel(n_trials=2, max_trial_steps=30, **{**params, "n_patches": 1})
    model.run_model()
    assert model.trials_done == 2


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    width=st.integers(5, 24),
    height=st.integers(5, 24),
    n_patches=st.integers(1, 6),
    patch_radius=st.integers(0, 3),
    nest_radius=st.integers(0, 2),
    seed=st.integers(0, 2**32),
)
def test_an_accepted_grid_places_its_patches_in_every_trial(**params) -> None:
    """The room check's promise, tried on many placements rather than one run's few."""
    model = built_unless_crowded(n_robots=1, n_trials=1, **params)
    for _ in range(60):
        model.place()
        assert len(model.patch_centres) == params["n_patches"]


def test_mesa_batch_run_keeps_every_trial() -> None:
    results = batch_run(
        ForagingModel,
        parameters={"algorithm": ["improved", "conventional"], "seed": [1], **SMALL},
        max_steps=10_000,
        number_processes=1,
        data_collection_period=-1,
        display_progress=False,
    )
    assert len(results) == 2
    for row in results:
        assert row["TrialsDone"] == SMALL["n_trials"]


def test_it_uses_the_public_toolkit_only() -> None:
    for path in sorted((ROOT / "models" / "foraging").glob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                module = node.module
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.Import):
                module, names = node.names[0].name, []
            else:
                continue
            assert not module.startswith("models.pursuit"), f"{path.name} imports {module}"
            if module.startswith("seqq"):  # the toolkit, or one of its public modules
                parts = module.split(".")
                # the experiment (experiment.py) also uses the experiment tooling
                allowed = (["seqq", "toolkit"], ["seqq", "experiments"])
                assert parts[:2] in allowed, f"{path.name} imports {module}"
                assert not any(p.startswith("_") for p in parts), f"{path.name}: {module}"
                assert not any(n.startswith("_") for n in names), f"{path.name}: {names}"


def test_food_is_counted_once_across_a_trial() -> None:
    model = ForagingModel(seed=4, n_trials=1, max_trial_steps=400)
    total = model.food_total
    assert total == model.n_patches * (2 * model.patch_radius + 1) ** 2 * model.food_per_cell
    model.run_model()
    row = model.trials_frame().iloc[-1]
    assert row["food_total"] == total
    assert np.isin(
        model.datacollector.get_model_vars_dataframe()["FoodLeft"], range(total + 1)
    ).all()


#: A run on Mesa's grid, whose cells, neighbourhoods and their order come from Mesa: the same
#: rows and trials on every Mesa version. (Changed once, deliberately, when the toolkit began
#: to record a robot's sightings in K only before it acts, as the pursuit model always did;
#: the foraging robot had recorded them after its move too.)
GOLDEN_RUN = "96d1251afbb7ac66"


def test_a_grid_run_is_the_same_on_every_mesa_version() -> None:
    model = ForagingModel(algorithm="improved", n_robots=6, n_trials=3, max_trial_steps=80, seed=9)
    model.run_model()
    text = model.trials_frame().to_csv(index=False)
    text += model.datacollector.get_model_vars_dataframe().to_csv(float_format="%.17g")
    assert hashlib.sha256(text.encode()).hexdigest()[:16] == GOLDEN_RUN
