"""The toolkit: docs/toolkit.md's tutorial runs as written, and its pieces do what they say."""

from __future__ import annotations

import inspect
import math
import random
import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from mesa.discrete_space import OrthogonalMooreGrid

from models.pursuit import PursuitModel
from seqq import sensing
from seqq.toolkit import (
    LEARNING_PARAMETERS,
    MOORE_OFFSETS,
    LearningModel,
    LearningRobot,
    moore_bits,
    moore_direction,
    sector_key,
)

ROOT = Path(__file__).resolve().parents[2]


def tutorial_blocks() -> list[str]:
    text = (ROOT / "docs" / "toolkit.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_tutorial_runs_as_written(capsys: pytest.CaptureFixture) -> None:
    blocks = tutorial_blocks()
    assert len(blocks) >= 6
    space: dict = {"__name__": "toolkit_tutorial"}
    for block in blocks:
        exec(compile(block, "docs/toolkit.md", "exec"), space)
    out = capsys.readouterr().out
    assert "size must be an integer in [6, 200], actual value: 3" in out
    assert "improved" in out and "conventional" in out
    model_cls = space["BeaconModel"]
    assert list(inspect.signature(model_cls).parameters)[:3] == ["n_robots", "size", "n_beacons"]
    # the error cases print their one line
    assert "Greedy.head_for must return an action in [0, 7] (n_actions=8)" in out
    assert "Forgetful.__init__ must end with self.start(robots" in out
    assert "NoTable.PARAMETERS lacks the learning parameters" in out


def test_the_tutorial_uses_no_deprecated_name() -> None:
    import warnings

    space: dict = {"__name__": "toolkit_tutorial"}
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        for block in tutorial_blocks()[:4]:
            exec(compile(block, "docs/toolkit.md", "exec"), space)


def test_the_smallest_model_needs_eight_concepts_in_sixty_lines() -> None:
    smallest = tutorial_blocks()[0]
    assert len(smallest.splitlines()) <= 60
    hooks = set(re.findall(r"^    def (\w+)\(", smallest, flags=re.M)) - {"__init__"}
    assert hooks == {"observe", "perform", "reward", "place", "trial_done"}
    names = set(re.findall(r"\b(LearningModel|LearningRobot|start)\b", smallest))
    assert names == {"LearningModel", "LearningRobot", "start"}  # 5 hooks + 3 = 8 concepts
    text = (ROOT / "docs" / "toolkit.md").read_text()
    table = text.split("## The concepts")[1].split("## The smallest model")[0]
    for concept in [*hooks, *names]:
        assert f"`{concept}" in table, concept


def test_editors_see_every_parameter_of_the_tutorials_model(tmp_path: Path) -> None:
    import jedi

    code = "\n".join(tutorial_blocks()[1:4]) + "\nBeaconModel("
    (signature,) = jedi.Script(code, path=tmp_path / "beacons.py").get_signatures()
    shown = {p.name for p in signature.params}
    assert {"n_robots", "size", "n_beacons", *LEARNING_PARAMETERS} <= shown


def test_moore_directions_match_the_offsets() -> None:
    for k, (dx, dy) in enumerate(MOORE_OFFSETS):
        assert moore_direction(dx, dy) == k
        assert moore_direction(3 * dx, 3 * dy) == k
    assert moore_direction(3, 1) == 0  # 18.4 degrees: within 22.5 of east
    assert moore_direction(2, 1) == 1  # 26.6 degrees: nearer north-east
    assert moore_direction(3, 2) == 1  # 33.7 degrees
    assert moore_direction(-1, -2) == 5 and moore_direction(0, 0) == 0


@given(st.integers(-20, 20), st.integers(-20, 20))
def test_moore_direction_is_the_nearest_of_the_eight(dx: int, dy: int) -> None:
    if dx == 0 and dy == 0:
        return
    bearing = math.atan2(dy, dx)
    k = moore_direction(dx, dy)
    gap = abs((bearing - k * math.pi / 4 + math.pi) % (2 * math.pi) - math.pi)
    assert gap < math.pi / 8 + 1e-12


def test_moore_bits_reads_mesas_neighbourhood() -> None:
    grid = OrthogonalMooreGrid((9, 9), torus=False, random=random.Random(0))
    centre = grid[(4, 4)]
    marked = {(6, 4), (4, 2), (2, 6), (8, 8)}  # east, south, north-west; (8, 8) out of reach
    mask = moore_bits(centre, 2, lambda cell: cell.coordinate in marked)
    assert mask == (1 << 0) | (1 << 6) | (1 << 3)
    assert moore_bits(grid[(0, 0)], 1, lambda cell: True) == (1 << 0) | (1 << 1) | (1 << 2)


def test_sector_key_is_the_papers_state() -> None:
    points = [(1.5, 1.2), (0.4, 1.9), (1.0, 0.2)]
    bits = sensing.sector_bits((1.0, 1.0), 0.3, points, 1.0)
    assert sector_key((1.0, 1.0), 0.3, points, 1.0) == sensing.bits_to_key(bits)
    with pytest.raises(ValueError, match="radius"):
        sector_key((1.0, 1.0), 0.3, points, -1.0)


def test_the_signature_is_the_parameter_table() -> None:
    signature = inspect.signature(PursuitModel)
    assert list(signature.parameters) == list(PursuitModel.PARAMETERS)
    for name, param in signature.parameters.items():
        assert param.kind is inspect.Parameter.KEYWORD_ONLY
        assert param.default == PursuitModel.PARAMETERS[name].default


class _Recorder(LearningRobot):
    """A robot with no world: it records the order of its calls."""

    def __init__(self, model: LearningModel, log: list) -> None:
        self.model = model
        self.log = log
        self.reset()

    def observe(self) -> int:
        self.log.append(("observe", self.learner_index))
        return 1 + self.learner_index

    def perform(self, action: int) -> None:
        self.log.append(("perform", self.learner_index))

    def reward(self) -> float:
        self.log.append(("reward", self.learner_index))
        return 0.5

    def where(self):
        return 0.0, 0.0


class _Toy(LearningModel):
    PARAMETERS = LEARNING_PARAMETERS

    def __init__(self, n_actions: int = 3, **kwargs) -> None:
        super().__init__(**kwargs)
        self.log: list = []
        self.start([_Recorder(self, self.log) for _ in range(2)], 4, n_actions)

    def place(self) -> None:
        pass

    def trial_done(self) -> bool:
        return False


#: A robot's turn: it senses (observe), acts (perform), learns (reward, then the next state).
_TURN = ["observe", "perform", "reward", "observe"]


@pytest.mark.parametrize(
    ("algorithm", "order"),
    [
        ("improved", [(call, 0) for call in _TURN] + [(call, 1) for call in _TURN]),
        (
            "conventional",
            [
                *[("observe", 0), ("observe", 1), ("perform", 0), ("perform", 1)],
                *[("reward", 0), ("observe", 0), ("reward", 1), ("observe", 1)],
            ],
        ),
    ],
)
def test_sequential_and_simultaneous_orders(algorithm: str, order: list) -> None:
    model = _Toy(algorithm=algorithm, seed=1, n_trials=1, max_trial_steps=5)
    model.step()
    assert model.log == order


def test_actions_are_independent_of_the_state_bits() -> None:
    model = _Toy(n_actions=5, seed=2, n_trials=2, max_trial_steps=4)
    model.run_model()
    assert model.knowledge.rules.n_sectors == 4
    assert all(len(row) == 5 for row in model.knowledge.rules.q)
    assert all(len(row) == 5 for table in model.learner.tables for row in table.values())
    assert list(model.trials_frame()["trial"]) == [1, 2]
    assert not model.trials_frame()["completed"].any()


def test_a_model_that_leaves_out_its_task_says_which_method() -> None:
    class Bare(LearningModel):
        def __init__(self, **kwargs) -> None:
            super().__init__(**kwargs)
            self.start([], 2, 2)

    with pytest.raises(
        TypeError,
        match=r"^Bare must define place\(\) \(where each trial starts\), trial_done\(\) \(when a "
        r"trial is done\): docs/toolkit.md$",
    ):
        Bare()

    class Lazy(LearningRobot):
        def observe(self) -> int:
            return 0

    class Half(_Toy):
        def __init__(self, **kwargs) -> None:
            LearningModel.__init__(self, **kwargs)
            lazy = Lazy()
            lazy.model = self
            self.start([lazy], 2, 2)

    with pytest.raises(
        TypeError,
        match=r"^Lazy must define perform\(\) \(what an action does\), reward\(\) \(what an "
        r"action earns\): docs/toolkit.md$",
    ):
        Half()


class _Early(_Toy):
    """Builds the learner before its robots, then ``start(robots)``."""

    def __init__(self, bits: tuple = (), n_robots: int = 2, **kwargs) -> None:
        LearningModel.__init__(self, **kwargs)
        self.log = []
        self.build_learning(4, 3, 2)
        self.tables_seen = len(self.learner.tables)  # the robots may read the learner now
        self.start([_Recorder(self, self.log) for _ in range(n_robots)], *bits)


def test_start_after_build_learning_needs_only_the_robots() -> None:
    early = _Early(seed=5, n_trials=2, max_trial_steps=4)
    early.run_model()
    toy = _Toy(seed=5, n_trials=2, max_trial_steps=4)
    toy.run_model()
    assert early.tables_seen == 2
    assert early.log == toy.log
    assert early.trials_frame().equals(toy.trials_frame())
    _Early(bits=(4, 3))  # the same numbers again are fine


@pytest.mark.parametrize(
    ("kwargs", "error", "pattern"),
    [
        (dict(bits=(5,)), ValueError, r"n_state_bits must be 4, .* actual value: 5"),
        (dict(bits=(4, 2)), ValueError, r"n_actions must be 3, .* actual value: 2"),
        (dict(n_robots=3), ValueError, r"build_learning\(\) was given 2 robots, start\(\) got 3"),
    ],
)
def test_start_checks_what_build_learning_was_given(kwargs, error, pattern) -> None:
    with pytest.raises(error, match=pattern):
        _Early(**kwargs)


def test_start_without_the_numbers_says_what_it_needs() -> None:
    class NoBits(_Toy):
        def __init__(self, **kwargs) -> None:
            LearningModel.__init__(self, **kwargs)
            self.start([_Recorder(self, []) for _ in range(2)])

    with pytest.raises(TypeError, match=r"NoBits\.start\(robots, n_state_bits=\.\.\., n_actions"):
        NoBits()


def test_the_old_names_of_the_start_warn_and_still_work() -> None:
    class OldBegin(_Toy):
        def __init__(self, **kwargs) -> None:
            LearningModel.__init__(self, **kwargs)
            self.log = []
            self.build_learning(4, 3, 2)
            with pytest.warns(DeprecationWarning, match=r"LearningModel\.begin\(robots\) is dep"):
                self.begin([_Recorder(self, self.log) for _ in range(2)])

    old = OldBegin(seed=5, n_trials=2, max_trial_steps=4)
    old.run_model()
    toy = _Toy(seed=5, n_trials=2, max_trial_steps=4)
    toy.run_model()
    assert old.log == toy.log

    with pytest.warns(DeprecationWarning, match=r"overriding OldFirst\.first_trial\(\) is dep"):

        class OldFirst(_Toy):
            def first_trial(self) -> None:
                self.firsts = getattr(self, "firsts", 0) + 1
                super().first_trial()

    with pytest.warns(DeprecationWarning, match=r"LearningModel\.first_trial\(\) is deprecated"):
        model = OldFirst(seed=5, n_trials=2, max_trial_steps=4)
    assert model.firsts == 1 and model.trial == 1  # the override still runs, once


@pytest.mark.filterwarnings("ignore::UserWarning")  # Mesa's SolaraViz's hook check
def test_the_tutorials_app_renders_steps_and_draws_its_grid() -> None:
    solara = pytest.importorskip("solara", reason="the app needs solara")
    import warnings

    import ipyvue
    import ipyvuetify as v

    from seqq.toolkit import viz
    from seqq.toolkit.app import initial_values

    blocks = tutorial_blocks()
    (app_block,) = [b for b in blocks if "model_page" in b]
    space: dict = {"__name__": "toolkit_tutorial"}
    for block in [*blocks[1:4], app_block]:  # the table, the robot, the model, the app
        exec(compile(block, "docs/toolkit.md", "exec"), space)
    inputs = initial_values(space["model_params"](space["PARAMETERS"]))
    model = solara.reactive(space["BeaconAppModel"](**inputs))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, rc = solara.render(
            solara.AppLayout(children=[space["Page"](model=model)]), handle_error=False
        )
    try:
        assert [w.children for w in rc.find(v.Tab).widgets] == [
            ["Grid"],
            ["Knowledge"],
            ["Compare"],
        ]
        for _ in range(2):
            rc.find(v.Btn, children=["Step"]).widget.click()
            viz.live.settle()
        assert model.value.steps == 2
        rc.find(children=["Step: 2"]).assert_single()
        (grid,) = [w.frame for w in rc.find(ipyvue.VueTemplate).widgets if hasattr(w, "frame")]
        assert grid["label"] == "grid at step 2"
        drawn: dict[str, int] = {}
        for mark in grid["agents"] + grid["layers"]:
            points = len(viz.world.decode(grid, mark["xy"]))
            drawn[mark["name"]] = drawn.get(mark["name"], 0) + points
        assert drawn["finder"] == model.value.params["n_robots"]
        assert drawn["beacon"] == model.value.beacons_left > 0
    finally:
        rc.close()
