"""The compiled engine gives the same run as the Mesa agents, to the last bit."""

from __future__ import annotations

import logging
import math
import pickle
import re
import subprocess
import sys

import mesa
import numba
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models.pursuit import fast, kernel
from models.pursuit.agents import Predator, Prey
from models.pursuit.model import PursuitModel
from seqq.fpmath import ordered_sum
from seqq.knowledge import RulesRepository
from seqq.learners import ALGORITHMS, TeamLearner, settings_for
from seqq.sharing import team_weights, wss_mix
from seqq.toolkit import LearningRobot
from tests.experiments.test_robustness import FUZZ, valid_parameters


def _robots(model: PursuitModel) -> list[tuple]:
    rows = []
    for p in model.predators:
        rows.append(
            (p.heading, p.state, p.rule, p.action, p.mode, p.prey, p.goal, p.last_reward, p.seen)
        )
    for q in model.preys:
        rows.append((q.heading, q.state, q.surrounded))
    return rows


def _learned(model: PursuitModel) -> tuple:
    k, learner = model.knowledge, model.learner
    targets = [(prey, vars(t)) for prey, t in k.targets.targets.items()]
    return (
        k.rules.keys,
        k.rules.q,
        k.rules.uses,
        [list(t.items()) for t in learner.tables],
        learner.reward_now,
        learner.pos_now,
        learner.neg_now,
        learner.omega.tolist(),
        learner.epsilon,
        targets,
    )


def assert_same(a: PursuitModel, b: PursuitModel) -> None:
    """Every observable of the two models is equal (positions bit for bit)."""
    assert a.steps == b.steps
    assert a.running == b.running
    assert np.array_equal(a.space.agent_positions, b.space.agent_positions)
    assert [r.position.tolist() for r in a.agents] == [r.position.tolist() for r in b.agents]
    assert _robots(a) == _robots(b)
    assert _learned(a) == _learned(b)
    assert a.arena.x == b.arena.x and a.arena.y == b.arena.y
    assert a.arena.cells == b.arena.cells and a.arena.layer == b.arena.layer
    assert a.rng.bit_generator.state == b.rng.bit_generator.state
    pd.testing.assert_frame_equal(
        a.datacollector.get_model_vars_dataframe(), b.datacollector.get_model_vars_dataframe()
    )
    pd.testing.assert_frame_equal(a.trials_frame(), b.trials_frame())


def _pair(**params) -> tuple[PursuitModel, PursuitModel]:
    return PursuitModel(engine="mesa", **params), PursuitModel(engine="fast", **params)


@pytest.mark.parametrize("algorithm", sorted(ALGORITHMS))
@pytest.mark.parametrize("surround", ["disc", "hull"])
def test_step_by_step_equal(algorithm: str, surround: str) -> None:
    a, b = _pair(algorithm=algorithm, surround=surround, seed=7, n_trials=3, max_trial_steps=60)
    while a.running:
        a.step()
        b.step()
        if a.steps % 25 == 0:
            assert_same(a, b)
    assert_same(a, b)
    assert a.trials_done == 3


@pytest.mark.parametrize("algorithm", ["improved", "conventional"])
def test_whole_trials_equal(algorithm: str) -> None:
    """advance() runs whole trials in one kernel call and bulk-adds the same rows."""
    a, b = _pair(algorithm=algorithm, seed=11, n_trials=4, max_trial_steps=120)
    while a.running:
        a.step()
    b.advance()
    assert_same(a, b)


@pytest.mark.parametrize(
    "params",
    [
        dict(frame="world"),
        dict(target_ttl=4),
        dict(guide_limit=3),
        dict(guide_limit=1, n_predators=30, n_preys=2, algorithm="shared_kb"),
        dict(body_radius=0.0),
        dict(n_sectors=4),
        dict(n_sectors=12, algorithm="conventional"),
        dict(min_distance=0.0),
        dict(epsilon=0.0, epsilon_min=0.0, algorithm="shared_kb"),
        dict(epsilon=1.0),
        dict(step_data="last", closing_step=False),
        dict(n_predators=3, n_preys=9, width=4.0, height=4.0),
        dict(width=30.0, height=3.0, sensing_radius=2.5, max_step=0.4, prey_step=0.7),
    ],
    ids=lambda p: ",".join(f"{k}={v}" for k, v in p.items()),
)
def test_other_settings_equal(params: dict) -> None:
    kw = {"algorithm": "improved", "seed": 5, "n_trials": 3, "max_trial_steps": 70, **params}
    a, b = _pair(**kw)
    while a.running:
        a.step()
    b.advance()
    assert_same(a, b)


@settings(FUZZ, max_examples=40)
@given(params=valid_parameters())
def test_any_valid_parameter_set_gives_the_same_run(params: dict) -> None:
    """Across the whole parameter space: step by step, then whole trials."""
    params = {k: v for k, v in params.items() if k != "engine"}
    a, b = _pair(**params)
    for _ in range(20):
        a.step()
        b.step()
    assert_same(a, b)
    while a.running and a.steps < 120:
        a.step()
    b.advance(120)
    assert_same(a, b)


@pytest.mark.parametrize("n", [240, 2400])
@pytest.mark.parametrize("algorithm", ["improved", "conventional"])
def test_larger_teams_equal(n: int, algorithm: str) -> None:
    """Paper density (24 robots per 100 square units) at 10 and 100 times the paper's team."""
    side = 10.0 * math.sqrt(n / 24)
    steps = 40 if n == 240 else 6
    a, b = _pair(
        algorithm=algorithm,
        n_predators=n * 5 // 6,
        n_preys=n // 6,
        width=side,
        height=side,
        seed=3,
        n_trials=2,
        max_trial_steps=steps,
    )
    while a.running:
        a.step()
    b.advance()
    assert_same(a, b)


@pytest.mark.parametrize("rules_per_block", [1, 5])
def test_sharing_in_blocks_equal(rules_per_block: int, monkeypatch) -> None:
    """The sharing step a few rules at a time: the arrays' blocks give the dicts' run."""
    monkeypatch.setattr("seqq.learners.SHARE_BLOCK", rules_per_block * 20 * 8)  # 20 predators
    a, b = _pair(algorithm="improved", seed=8, n_trials=4, max_trial_steps=60)
    a.run_model()
    b.run_model()
    assert_same(a, b)
    assert len(a.knowledge.rules) > 5  # so there were several blocks


def test_mixed_calls_and_limits() -> None:
    """step(), advance(limit) and reading the knowledge in between keep the runs equal."""
    a, b = _pair(seed=21, n_trials=3, max_trial_steps=90)
    for limit in (1, 2, 37, 38, 120, 121, 200):
        while a.running and a.steps < limit:
            a.step()
        b.advance(limit)
        assert b.steps == a.steps
        if limit % 2:
            assert_same(a, b)  # reads model.knowledge: the engine copies back next call
    b.step()
    a.step()
    assert_same(a, b)


def test_changes_between_steps_reach_the_kernel() -> None:
    """An agent moved by hand, and knowledge edited by hand, are what the next step uses."""
    a, b = _pair(seed=4, n_trials=2, max_trial_steps=80)
    for model in (a, b):
        model.advance(30)
        model.predators[0].position = (5.0, 5.0)
        model.preys[0].heading = 1.0
        model.knowledge.rules.q[0] = [0.0] * 8
        model.advance(60)
    assert_same(a, b)


def test_batch_run_and_pickle() -> None:
    from seqq.mesa_compat import batch_run

    params = {"engine": ["mesa", "fast"], "seed": 2, "n_trials": 2, "max_trial_steps": 50}
    rows = batch_run(PursuitModel, params, max_steps=200, number_processes=1)
    frame = pd.DataFrame(rows).drop(columns=["RunId", "iteration", "engine"])
    mesa_rows = frame[[r["engine"] == "mesa" for r in rows]].reset_index(drop=True)
    fast_rows = frame[[r["engine"] == "fast" for r in rows]].reset_index(drop=True)
    pd.testing.assert_frame_equal(mesa_rows, fast_rows)
    b = PursuitModel(engine="fast", seed=9, n_trials=2, max_trial_steps=40)
    b.advance(15)
    c = pickle.loads(pickle.dumps(b))
    b.advance()
    c.advance()
    assert_same(b, c)


def test_saved_knowledge_is_the_same(tmp_path) -> None:
    a, b = _pair(seed=8, n_trials=2, max_trial_steps=60)
    a.run_model()
    b.run_model()
    a.knowledge.save(tmp_path / "a.json")
    b.knowledge.save(tmp_path / "b.json")
    assert (tmp_path / "a.json").read_text() == (tmp_path / "b.json").read_text()
    # and a fast run resumes a mesa checkpoint exactly
    c = PursuitModel.from_checkpoint(tmp_path / "a.json", n_trials=3, engine="fast")
    d = PursuitModel.from_checkpoint(tmp_path / "a.json", n_trials=3)
    c.run_model()
    d.run_model()
    assert_same(c, d)


def test_fast_agents_are_the_public_face() -> None:
    model = PursuitModel(engine="fast", seed=1)
    model.step()
    assert len(model.agents) == 24
    assert {p.mode for p in model.predators} <= {"tracking", "guided", "searching"}
    assert model.engine == "fast"
    # filed under the classes they stand for, as Mesa users look them up
    assert model.agent_types == [Predator, Prey]
    assert len(model.agents_by_type[Predator]) == 20 and len(model.agents_by_type[Prey]) == 4
    collector = mesa.DataCollector(agenttype_reporters={Predator: {"Rule": "rule"}})
    collector.collect(model)
    rules = collector.get_agenttype_vars_dataframe(Predator)["Rule"].tolist()
    assert rules == [p.rule for p in model.predators]
    model.preys[0].remove()
    assert len(model.agents_by_type[Prey]) == 3 and len(model.agents) == 23


def test_fast_seen_room_is_the_packing_bound() -> None:
    # more entries than SEEN_ENTRIES: each row holds as many preys as min_distance lets in
    model = PursuitModel(
        engine="fast", seed=1, n_predators=3000, n_preys=1500, width=100, height=100
    )
    width = fast.seen_width(model)
    assert width == int(4 * 1.0 * 1.6 / 0.36 + 2) == 19
    assert model._fast.seen.shape == (3000, width)
    assert fast.seen_width(PursuitModel(engine="fast", seed=1)) == 4
    # a pile of preys set by hand closer than min_distance: a clear error, never a bad read
    x, y = model.predators[0].position
    for k, prey in enumerate(model.preys[: width + 5]):
        prey.position = (min(max(x + 0.02 * (k - 12), 0.0), 100.0), y)
    model.step()
    assert model._fast.robot_ints[0, kernel.R_SEEN] > width
    with pytest.raises(RuntimeError, match="closer than min_distance"):
        _ = model.predators[0].seen


def test_auto_engine_is_fast_unless_a_step_method_changed(monkeypatch, pytestconfig) -> None:
    # the model's default is auto; the suite's --engine option may have set another
    default = pytestconfig.getoption("--engine")
    assert PursuitModel.PARAMETERS["engine"].default == default
    assert PursuitModel(seed=1).engine == {"auto": "fast"}.get(default, default)
    assert PursuitModel(seed=1, engine="auto").engine == "fast"
    assert PursuitModel(seed=1, engine="mesa").engine == "mesa"

    class Hull(PursuitModel):
        """A user's own surround rule: only the Python step runs it."""

        def _update_surrounded(self) -> None:
            super()._update_surrounded()

    assert Hull(seed=1, engine="auto").engine == "mesa"
    with pytest.raises(ValueError, match=r"Hull\._update_surrounded.*engine='mesa'"):
        Hull(seed=1, engine="fast")
    perform = Predator.perform
    monkeypatch.setattr(Predator, "perform", lambda self, a: perform(self, a))
    assert PursuitModel(seed=1, engine="auto").engine == "mesa"
    with pytest.raises(ValueError, match=r"Predator\.perform"):
        PursuitModel(seed=1, engine="fast")
    monkeypatch.undo()
    act = LearningRobot._act
    monkeypatch.setattr(LearningRobot, "_act", lambda self, u: act(self, u))
    with pytest.raises(ValueError, match=r"Predator\._act"):
        PursuitModel(seed=1, engine="fast")


def test_a_compile_is_announced_with_its_time_and_only_then(monkeypatch, caplog) -> None:
    PursuitModel(engine="fast", seed=1).step()
    assert fast.kernel_cached() is True  # numba's cache layout is still the one we read
    assert fast.kernel_cached(kernel.env_step) in (True, False)
    fresh = numba.njit(lambda x: x + 1)  # not compiled yet
    monkeypatch.setattr(fast, "kernel_cached", lambda function=None: False)
    monkeypatch.setattr(fast, "_LOOKED_AT", set())
    with caplog.at_level(logging.WARNING, logger="seqq"):
        PursuitModel(engine="fast", seed=2).step()  # compiled in this process: nothing said
        for _ in range(2):
            fast.before_first_call(fresh, "test function")
            fresh(1)
            fast.after_call()
    messages = [r.getMessage() for r in caplog.records]
    assert len(messages) == 2
    assert messages[0].startswith("seqq: compiling the fast engine's test function (numba)")
    assert re.fullmatch(
        r"seqq: the fast engine's test function compiled in \d+ s \(cached on disk now\)",
        messages[1],
    )


def test_no_compile_warning_for_an_environment_user_with_its_step_cached() -> None:
    """The environment's step compiles alone: the model's step being uncached says nothing."""
    pytest.importorskip("pettingzoo", reason="needs the marl extra")
    from models.pursuit.env import parallel_env

    e = parallel_env()
    e.reset(seed=1)
    e.step(dict.fromkeys(e.agents, 0))
    assert fast.kernel_cached(kernel.env_step) is True
    script = (
        "import logging; logging.basicConfig()\n"
        "import models.pursuit.fast as fast, models.pursuit.kernel as kernel\n"
        "fast.kernel_cached = lambda f=None: f is kernel.env_step\n"
        "from models.pursuit.env import parallel_env\n"
        "e = parallel_env(); e.reset(seed=1); e.step(dict.fromkeys(e.agents, 0))\n"
        "print('stepped')\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=600, check=True
    )
    assert "stepped" in done.stdout and "compil" not in done.stderr


def test_bad_engine_is_refused() -> None:
    with pytest.raises(ValueError, match="engine"):
        PursuitModel(engine="numba")


_NORMAL = st.floats(allow_nan=False, allow_infinity=True, allow_subnormal=False, width=64)


@settings(max_examples=300, deadline=None)
@given(_NORMAL, _NORMAL)
def test_hypot_is_cpythons(dx: float, dy: float) -> None:
    """Equal for every pair of normal floats (a result below 1e-307 may differ in its last bit;
    positions in an arena never get there)."""
    assert kernel.cpython_hypot(dx, dy) == math.hypot(dx, dy)


def test_hypot_on_many_values() -> None:
    rng = np.random.default_rng(0)
    for scale in (1e-300, 1e-5, 1.0, 20.0, 1e200):
        xs = ((rng.random(20_000) - 0.5) * scale).tolist()
        ys = ((rng.random(20_000) - 0.5) * scale).tolist()
        assert all(
            kernel.cpython_hypot(x, y) == math.hypot(x, y) for x, y in zip(xs, ys, strict=True)
        )


@pytest.mark.parametrize("rules_per_block", [None, 1, 5])
def test_batched_sharing_equals_rule_by_rule(rules_per_block, monkeypatch) -> None:
    """The sharing step mixes a block of rules per wss_mix; it equals mixing each rule alone."""
    if rules_per_block is not None:  # None: every rule in one block
        monkeypatch.setattr("seqq.learners.SHARE_BLOCK", rules_per_block * 12 * 8)
    rng = np.random.default_rng(5)
    rules = RulesRepository(8)
    for key in range(1, 40):
        rules.lookup(key)
    learner = TeamLearner(settings_for("improved"), 12, rules)
    for table in learner.tables:
        for rule in rng.choice(np.arange(1, 40), size=15, replace=False).tolist():
            table[rule] = rng.normal(size=8).tolist()
    e = rng.normal(size=12).round(1)
    learner.reward_now = e.tolist()  # trial 1: the expertise is the trial's reward
    expected = []
    known = sorted({r for t in learner.tables for r in t})
    for rule in known:
        stack = np.array([t.get(rule, [0.0] * 8) for t in learner.tables])
        expected.append(wss_mix(stack, e, 0.5))
    learner.end_trial(1)
    omega = team_weights(e)
    for k, rule in enumerate(known):
        for i, table in enumerate(learner.tables):
            if rule in table:
                assert table[rule] == expected[k][i].tolist()
            else:  # only a robot that had no row and gets none: the team's most expert
                assert not expected[k][i].any()
        assert rules.q[rule] == ordered_sum(omega[:, None] * expected[k]).tolist()


@pytest.mark.parametrize("algorithm", ["improved", "shared_kb"])
def test_the_engine_answers_the_apps_questions_as_the_agents(algorithm: str) -> None:
    a, b = _pair(algorithm=algorithm, seed=5, n_trials=2, max_trial_steps=40)
    rows = np.arange(a.n_predators)
    seen_targets = 0
    for _ in range(40):
        a.step()
        b.step()
        assert b._learning_in_arrays()  # the engine answers without a copy
        assert a.mode_codes(rows).tolist() == b.mode_codes(rows).tolist()
        assert a.mode_codes(rows).tolist() == [fast.MODES.index(p.mode) for p in a.predators]
        assert np.array_equal(a.target_positions(), b.target_positions())
        seen_targets += len(a.target_positions())
    assert seen_targets > 0
