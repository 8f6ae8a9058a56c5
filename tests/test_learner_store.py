"""The learner's arrays (seqq.learner_store) give the Python learner's results, bit for bit."""

from __future__ import annotations

import json
import pickle
from typing import Any

import numpy as np
import pytest

from models.foraging import ForagingModel
from models.pursuit import PursuitModel
from seqq import learner_store
from seqq.learners import ALGORITHMS
from seqq.toolkit import LEARNING_PARAMETERS, LearningModel, LearningRobot


class _Noisy(LearningRobot):
    """A robot without a world: random states of ``bits`` bits and random rewards."""

    def __init__(self, model: _Dice) -> None:
        self.model = model
        self.reset()

    def observe(self) -> int:
        model = self.model
        if model.reader:  # a hook that reads the learning state in the middle of a step
            model.seen += len(model.learner.tables[0]) + len(model.knowledge.rules.q)
        return model.random.getrandbits(model.bits) if model.random.random() < 0.9 else 0

    def perform(self, action: int) -> None:
        self.model.actions.append(action)

    def reward(self) -> float:
        return self.model.random.choice((-0.2, 0.0, 0.2, 1.0))

    def where(self) -> tuple[float, float]:
        return self.model.random.random(), self.model.random.random()

    def head_for(self, target: Any) -> int:
        return 0

    def sight(self):
        return [(self.model.random.randrange(3), 0.5, 0.5)] if self.state & 1 else ()


class _Dice(LearningModel):
    PARAMETERS = LEARNING_PARAMETERS

    def __init__(self, bits: int = 10, reader: bool = False, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.bits, self.reader, self.seen, self.actions = bits, reader, 0, []
        self.start([_Noisy(self) for _ in range(5)], n_state_bits=bits, n_actions=4)

    def place(self) -> None:
        pass

    def trial_done(self) -> bool:
        return self.random.random() < 0.01


def python_twin(cls: type) -> type:
    """``cls`` with the learning state kept in the Python objects."""
    return type(f"Python{cls.__name__}", (cls,), {"compiled_learner": False})


def learning_state(model: LearningModel) -> tuple:
    """Everything the learner holds, as plain values (the tables' order included)."""
    learner, rules = model.learner, model.knowledge.rules
    tables = [list(table.items()) for table in learner.tables]
    sums = (learner.reward_now, learner.pos_now, learner.neg_now)
    past = (learner.reward_past.tolist(), learner.pos_past.tolist(), learner.neg_past.tolist())
    return (
        tables, rules.keys, rules.q, rules.uses, sums, past, learner.omega.tolist(),
        learner.epsilon, model.trials_frame().to_dict("list"),
        model.datacollector.get_model_vars_dataframe().to_dict("list"),
    )  # fmt: skip


MODELS = [
    (_Dice, {"n_trials": 6, "max_trial_steps": 60}),
    (ForagingModel, {"n_trials": 3, "max_trial_steps": 80}),
    (PursuitModel, {"engine": "mesa", "n_trials": 2, "max_trial_steps": 100}),
]


@pytest.mark.parametrize("algorithm", list(ALGORITHMS))
@pytest.mark.parametrize(("cls", "params"), MODELS, ids=["dice", "foraging", "pursuit"])
def test_the_arrays_give_the_python_learners_bits(cls, params, algorithm) -> None:
    compiled = cls(algorithm=algorithm, seed=3, **params)
    python = python_twin(cls)(algorithm=algorithm, seed=3, **params)
    for model in (compiled, python):
        for _ in range(220):
            model.step()
    assert python.learner._store is None
    assert compiled.learner._store is not None and compiled.learner._store.ahead
    assert learning_state(compiled) == learning_state(python)
    if cls is _Dice:  # R outgrew the arrays' first room (64 rules) several times
        assert len(compiled.knowledge.rules) > 256


def test_a_hook_that_reads_the_learning_state_mid_step_changes_nothing() -> None:
    compiled = _Dice(reader=True, seed=4, n_trials=4, max_trial_steps=50)
    python = python_twin(_Dice)(reader=True, seed=4, n_trials=4, max_trial_steps=50)
    plain = _Dice(seed=4, n_trials=4, max_trial_steps=50)
    for model in (compiled, python, plain):
        for _ in range(120):
            model.step()
    assert compiled.seen == python.seen > 0
    assert learning_state(compiled) == learning_state(python) == learning_state(plain)


def test_a_write_through_the_objects_reaches_the_next_step() -> None:
    params = {"seed": 5, "n_trials": 3, "max_trial_steps": 80}
    models = [_Dice(**params), python_twin(_Dice)(**params)]
    for model in models:
        for _ in range(40):
            model.step()
        table = model.learner.tables[2]
        rule = next(iter(table))
        table[rule][1] += 3.0  # robot 2 now prefers action 1 in that rule
        model.knowledge.rules.q[rule][2] = 5.0  # and the team action 2
        model.learner.tables[3] = {}  # robot 3 forgets everything
        for _ in range(40):
            model.step()
    assert learning_state(models[0]) == learning_state(models[1])


def test_a_reference_kept_across_a_step_is_a_snapshot() -> None:
    model = _Dice(seed=6)
    model.step()
    before = model.learner.tables
    copy = [dict(t) for t in before]
    for _ in range(5):
        model.step()
    assert [dict(t) for t in before] == copy  # not updated behind the reader's back
    assert model.learner.tables is not before and model.learner.tables != copy


def test_a_team_too_large_for_dense_tables_keeps_the_python_objects(monkeypatch) -> None:
    monkeypatch.setattr(learner_store, "MAX_BYTES", 1000)
    model = _Dice(seed=7)
    python = python_twin(_Dice)(seed=7)
    for m in (model, python):
        for _ in range(60):
            m.step()
    assert model.learner._store is None
    assert learning_state(model) == learning_state(python)


def test_a_model_pickled_mid_run_goes_on_with_the_same_bits() -> None:
    model = _Dice(seed=8, n_trials=5, max_trial_steps=40)
    for _ in range(70):
        model.step()
    copy = pickle.loads(pickle.dumps(model))
    assert copy.learner._store is not None and not copy.learner._store.ahead
    for m in (model, copy):
        for _ in range(70):
            m.step()
    assert copy.learner._store.ahead
    assert learning_state(copy) == learning_state(model)


def test_knowledge_saved_mid_run_is_the_python_learners(tmp_path) -> None:
    compiled = PursuitModel(engine="mesa", seed=9, n_trials=2, max_trial_steps=60)
    python = python_twin(PursuitModel)(engine="mesa", seed=9, n_trials=2, max_trial_steps=60)
    for model, name in ((compiled, "compiled"), (python, "python")):
        for _ in range(90):
            model.step()
        model.knowledge.save(tmp_path / f"{name}.json")
    a, b = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("compiled", "python"))
    assert a.pop("model") == ["models.pursuit.model:PursuitModel"]  # the twin is a subclass
    assert b.pop("model")[-1] == "models.pursuit.model:PursuitModel"
    assert a == b and a["rules"]["q"] and a["robots"]


def test_the_entry_points_are_the_compiled_functions() -> None:
    choose, learn = learner_store._entry_points()
    floats = np.zeros(learner_store.HEADER + 4 + 2 * 64)
    ints = np.zeros(learner_store.HEADER + 2 * 64, dtype=np.int64)
    ints[:3] = 64, 1, 1
    ints[learner_store.HEADER + 64 :] = -1
    assert choose(floats, ints, 0, 3, 0.5) == 0
    assert ints[learner_store.HEADER + 3] == 1  # the rule's use, counted
    learn(floats, ints, 0, 3, 0, 1.0, 0)
    assert floats[learner_store.HEADER] == 1.0  # the trial's reward sum


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize(
    ("value", "error"), [(7, ValueError), (-1, ValueError), (1.5, TypeError), (True, TypeError)]
)
def test_an_action_changed_to_no_action_by_perform_is_one_line(compiled, value, error) -> None:
    class Changer(_Noisy):
        def perform(self, action: int) -> None:
            self.action = value  # what the step learns from

    class Changed(_Dice):
        compiled_learner = compiled

        def __init__(self, **kwargs: Any) -> None:
            LearningModel.__init__(self, **kwargs)
            self.bits, self.reader, self.seen, self.actions = 6, False, 0, []
            self.start([Changer(self) for _ in range(2)], n_state_bits=6, n_actions=4)

    model = Changed(seed=2)
    with pytest.raises(error, match=r"^the learner's action must be an integer in \[0, 3\], "):
        for _ in range(5):
            model.step()
    assert not any(model.learner.tables[0].values())  # nothing of it was learned
