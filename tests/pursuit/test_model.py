"""The pursuit model: invariants on every step, trials, determinism, pickling, bad input."""

from __future__ import annotations

import itertools
import math
import pickle

import numpy as np
import pandas as pd
import pytest

from models.pursuit import PARAMETERS, Predator, Prey, PursuitModel
from seqq.learners import ALGORITHMS
from seqq.learning import action_weights

TOL = 1e-9


def positions(model: PursuitModel) -> np.ndarray:
    return np.column_stack([model.arena.x, model.arena.y])


def check_invariants(model: PursuitModel, before: np.ndarray, caught_before: list[bool]) -> None:
    """Everything that must hold after any step."""
    pos = positions(model)
    n = len(pos)
    # Mesa's view of the positions is the arena's
    np.testing.assert_array_equal(model.space.agent_positions, pos)
    for agent in model.agents:
        np.testing.assert_array_equal(agent.position, pos[agent.index])
    # bounds
    assert (pos[:, 0] >= 0).all() and (pos[:, 0] <= model.arena.width).all()
    assert (pos[:, 1] >= 0).all() and (pos[:, 1] <= model.arena.height).all()
    # minimum distance, brute force over every pair
    if n > 1:
        d = np.hypot(*(pos[:, None, :] - pos[None, :, :]).transpose(2, 0, 1))
        d[np.arange(n), np.arange(n)] = np.inf
        assert d.min() >= model.params["min_distance"] - TOL
    # step lengths (a new trial re-places everyone, so only within a trial)
    if model.trial_step > 1:
        moved = np.hypot(*(pos - before).T)
        k = model.n_predators
        assert moved[:k].max() <= model.max_step + TOL
        assert moved[k:].max() <= model.prey_step + TOL
        # a surrounded prey stays surrounded and does not move
        for prey in model.preys:
            if caught_before[prey.number]:
                assert prey.surrounded
                assert moved[prey.index] == 0.0
    # the rules repository
    rules = model.knowledge.rules
    assert len(rules) <= 2**model.n_sectors
    assert rules.keys[0] == 0 and len(set(rules.keys)) == len(rules)
    for rule in range(len(rules)):
        assert math.isclose(sum(action_weights(rules.q[rule], model.epsilon)), 1.0)
        assert math.isclose(sum(model.rule_weights(rules.keys[rule])), 1.0)
    assert rules.q[0] == [0.0] * model.n_sectors  # R_0 is never learned
    # the reporters
    row = model.datacollector.model_vars
    assert 0 <= row["Searching"][-1] <= row["S0"][-1] <= model.n_predators
    assert row["Rules"][-1] == len(rules)
    assert row["Surrounded"][-1] == sum(p.surrounded for p in model.preys)


def run_checked(model: PursuitModel, steps: int) -> None:
    for _ in range(steps):
        if not model.running:
            break
        before = positions(model)
        caught = [p.surrounded for p in model.preys]
        model.step()
        check_invariants(model, before, caught)


@pytest.mark.parametrize("algorithm", list(ALGORITHMS))
def test_invariants_hold_on_every_step(algorithm: str) -> None:
    model = PursuitModel(algorithm=algorithm, seed=3, n_trials=3, max_trial_steps=60)
    run_checked(model, 200)
    assert model.trials_done >= 2


@pytest.mark.parametrize(
    "params",
    [
        dict(n_predators=7, n_preys=3, width=6.0, height=4.0, surround="hull"),
        dict(n_predators=1, n_preys=1, frame="world"),
        dict(n_predators=3, n_preys=5, sensing_radius=15.0, min_distance=0.3),
        dict(n_sectors=5, max_step=0.4, prey_step=0.0, min_distance=0.0),
        dict(n_sectors=2, body_radius=0.5, target_ttl=3),
        dict(n_predators=16, n_preys=2, guide_limit=2),
    ],
)
def test_invariants_on_asymmetric_settings(params: dict) -> None:
    model = PursuitModel(seed=11, n_trials=2, max_trial_steps=40, **params)
    run_checked(model, 90)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("algorithm", ["improved", "conventional"])
def test_invariants_long_random_runs(algorithm: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    params = dict(
        n_predators=int(rng.integers(5, 30)),
        n_preys=int(rng.integers(1, 6)),
        width=float(rng.uniform(6, 14)),
        height=float(rng.uniform(6, 14)),
        surround=str(rng.choice(["disc", "hull"])),
    )
    model = PursuitModel(algorithm=algorithm, seed=seed, n_trials=6, max_trial_steps=150, **params)
    run_checked(model, 900)


def test_defaults_are_the_papers() -> None:
    model = PursuitModel(seed=0)
    assert (model.n_predators, model.n_preys) == (20, 4)
    assert (model.arena.width, model.arena.height) == (10.0, 10.0)
    assert model.sensing_radius == 1.0 and model.max_step == 1.0
    assert model.params["min_distance"] == 0.6
    s = model.learner.settings
    assert (s.alpha, s.gamma, s.epsilon) == (0.3, 0.95, 0.5)
    assert (model.reward_approach, model.reward_away) == (0.2, -0.2)
    assert model.algorithm == "improved" and model.surround == "disc"
    assert len(model.agents_by_type[Predator]) == 20
    assert len(model.agents_by_type[Prey]) == 4
    assert model.knowledge.rules is model.learner.rules


def test_one_collect_in_init_and_one_per_step() -> None:
    model = PursuitModel(seed=1, n_trials=1, max_trial_steps=10)
    assert len(model.datacollector.model_vars["Searching"]) == 1
    for k in range(1, 6):
        model.step()
        assert len(model.datacollector.model_vars["Searching"]) == k + 1


def test_trials_table_and_running() -> None:
    model = PursuitModel(seed=5, n_trials=3, max_trial_steps=25, algorithm="conventional")
    model.run_model()
    trials = model.trials_frame()
    assert list(trials["trial"]) == [1, 2, 3]
    assert (trials["steps"] <= 25).all()
    assert set(trials.columns) >= {"trial", "steps", "completed", "surrounded"}
    timed_out = trials[~trials["completed"]]
    assert (timed_out["steps"] == 25).all()
    assert not model.running
    # the closing step: one extra step that moves nothing, then running is False
    assert model.steps == trials["steps"].sum() + 1
    frame = model.datacollector.get_model_vars_dataframe()
    last, closing = frame.iloc[-2], frame.iloc[-1]
    pd.testing.assert_series_equal(last, closing, check_names=False)


def test_without_closing_step_running_stops_with_the_last_trial() -> None:
    model = PursuitModel(seed=5, n_trials=2, max_trial_steps=20, closing_step=False)
    model.run_model()
    assert model.steps == model.trials_frame()["steps"].sum()
    assert not model.running


def test_completed_trial_has_every_prey_surrounded() -> None:
    model = PursuitModel(seed=2, n_trials=4, max_trial_steps=400)
    model.run_model()
    trials = model.trials_frame()
    assert trials["completed"].any()
    done = trials[trials["completed"]]
    assert (done["surrounded"] == 4).all()
    assert (trials["trial_epsilon"].diff().dropna() <= 0).all()


def test_new_trial_replaces_robots_and_keeps_rules() -> None:
    model = PursuitModel(seed=4, n_trials=3, max_trial_steps=15)
    while model.trial == 1:
        model.step()
        rules_after_first = len(model.knowledge.rules)
    before = positions(model)
    model.step()  # the first step of trial 2 starts with a new placement
    assert model.trial == 2
    assert len(model.knowledge.rules) >= rules_after_first
    assert not np.allclose(before, positions(model))


def test_same_seed_same_run_different_seed_different_run() -> None:
    def frames(seed: int, algorithm: str) -> tuple[pd.DataFrame, pd.DataFrame]:
        m = PursuitModel(seed=seed, algorithm=algorithm, n_trials=3, max_trial_steps=40)
        m.run_model()
        return m.datacollector.get_model_vars_dataframe(), m.trials_frame()

    for algorithm in ("improved", "conventional"):
        a, b = frames(7, algorithm), frames(7, algorithm)
        pd.testing.assert_frame_equal(a[0], b[0])
        pd.testing.assert_frame_equal(a[1], b[1])
        c = frames(8, algorithm)
        assert not a[0].equals(c[0])


def test_pickle_round_trip_steps_identically() -> None:
    model = PursuitModel(seed=9, n_trials=3, max_trial_steps=30)
    for _ in range(35):
        model.step()
    copy = pickle.loads(pickle.dumps(model))
    for _ in range(40):
        model.step()
        copy.step()
        np.testing.assert_array_equal(positions(model), positions(copy))
        np.testing.assert_array_equal(model.space.agent_positions, copy.space.agent_positions)
    pd.testing.assert_frame_equal(
        model.datacollector.get_model_vars_dataframe(),
        copy.datacollector.get_model_vars_dataframe(),
    )
    assert model.knowledge.rules.q == copy.knowledge.rules.q


def test_improved_shares_knowledge_conventional_does_not() -> None:
    improved = PursuitModel(seed=1, n_trials=2, max_trial_steps=80)
    conventional = PursuitModel(seed=1, n_trials=2, max_trial_steps=80, algorithm="conventional")
    improved.run_model()
    conventional.run_model()
    assert improved.learner.settings.knowledge_base and improved.learner.settings.sequential
    assert not conventional.learner.settings.knowledge_base
    # conventional: the robots' own tables differ; the shared repository only numbers states
    own = [t for t in conventional.learner.tables if t]
    assert len(own) >= 2 and any(a != b for a, b in itertools.pairwise(own))
    assert all(row == [0.0] * 8 for row in conventional.knowledge.rules.q)
    # conventional never uses K, so every predator without a sighting searches at random
    frame = conventional.datacollector.get_model_vars_dataframe()
    assert (frame["Searching"] == frame["S0"]).all()
    assert (frame["Targets"] == 0).all()
    # improved: predators use K, so searching falls below S0 once a prey has been seen
    frame = improved.datacollector.get_model_vars_dataframe()
    assert (frame["Searching"] < frame["S0"]).any()


def test_initial_row_counts_what_predators_sense_at_placement() -> None:
    model = PursuitModel(seed=0)
    row = model.datacollector.get_model_vars_dataframe().iloc[0]
    blind = sum(p.observe() == 0 for p in model.predators)
    assert row["S0"] == row["Searching"] == blind
    assert blind > 10  # at the paper's density most predators see nothing at first
    assert len(model.knowledge.rules) == 1 and len(model.knowledge.targets) == 0


def test_seed_must_be_an_integer() -> None:
    with pytest.raises(TypeError, match=r"seed must be an integer.*actual value: 1\.5"):
        PursuitModel(seed=1.5)
    with pytest.raises(TypeError, match=r"seed must be .*actual value: '42'"):
        PursuitModel(seed="42")


@pytest.mark.parametrize(
    ("kwargs", "error", "pattern"),
    [
        (
            dict(n_predators=0),
            ValueError,
            r"n_predators must be an integer in \[1, .*actual value: 0",
        ),
        (dict(alpha=1.5), ValueError, r"alpha must be a number in \[0, 1\], actual value: 1\.5"),
        (dict(gamma=-0.1), ValueError, r"gamma .*actual value: -0\.1"),
        (dict(width=0), ValueError, r"width must be a number in \(0, .*actual value: 0"),
        (dict(n_trials=0), ValueError, r"n_trials .*actual value: 0"),
        (dict(algorithm="fast"), ValueError, r"algorithm must be one of 'improved'.*'fast'"),
        (dict(surround="box"), ValueError, r"surround must be one of .*'box'"),
        (dict(n_preys=2.0), TypeError, r"n_preys must be an integer.*actual value: 2\.0"),
        (dict(epsilon=True), TypeError, r"epsilon must be a number.*actual value: True"),
        (dict(epsilon=0.1, epsilon_min=0.2), ValueError, r"epsilon_min must be in \[0, epsilon"),
        (
            dict(epsilon=0.005),
            ValueError,
            r"^epsilon must be in \[epsilon_min=0\.01, 1\] "
            r"\(epsilon_min is at its default; give a lower one too\), actual value: 0\.005$",
        ),
        (dict(bogus=1), TypeError, r"unknown parameter 'bogus'"),
        (dict(sensing_radius=float("nan")), ValueError, r"sensing_radius .*nan"),
    ],
)
def test_bad_parameters_are_rejected_clearly(kwargs: dict, error: type, pattern: str) -> None:
    with pytest.raises(error, match=pattern):
        PursuitModel(**kwargs)


def test_impossible_placement_fails_fast() -> None:
    import time

    start = time.perf_counter()
    with pytest.raises(ValueError, match=r"cannot place 600 robots at min_distance 0\.6"):
        PursuitModel(n_predators=500, n_preys=100)
    with pytest.raises(ValueError, match=r"could not place robot|cannot place"):
        PursuitModel(n_predators=150, n_preys=50, seed=0)
    assert time.perf_counter() - start < 10.0


def test_parameter_table_matches_the_constructor_docs() -> None:
    doc = PursuitModel.__doc__
    for name, param in PARAMETERS.items():
        assert f"{name}:" in doc, name
        assert param.help


def test_a_team_that_a_later_trial_could_not_place_is_refused_at_build() -> None:
    # 63 robots (3/4 of the bound, 84) built for most seeds, and some later trial failed
    with pytest.raises(
        ValueError, match=r"cannot place 63 robots .* at most 42 .*actual value: 63"
    ):
        PursuitModel(n_predators=55, n_preys=8, min_distance=1.0)
    model = PursuitModel(n_predators=36, n_preys=6, min_distance=1.0, n_trials=5,
                         max_trial_steps=2, seed=1)  # fmt: skip
    model.run_model()
    assert model.trials_done == 5
