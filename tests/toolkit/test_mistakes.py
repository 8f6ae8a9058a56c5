"""A user's mistakes in a toolkit model give one line that says what to do."""

from __future__ import annotations

import numpy as np
import pytest

from models.foraging import ForagingModel
from models.foraging.agents import Forager
from models.pursuit import PursuitModel
from seqq.params import Param
from seqq.toolkit import LEARNING_PARAMETERS, LearningModel, LearningRobot


class _Blind(LearningRobot):
    """A robot whose state key is whatever the test sets."""

    def __init__(self, model: LearningModel, key: int) -> None:
        self.model = model
        self.key = key
        self.reset()

    def observe(self) -> int:
        return self.key

    def perform(self, action: int) -> None:
        pass

    def reward(self) -> float:
        return 0.0

    def where(self) -> tuple[float, float]:
        return 0.0, 0.0


class _Keys(LearningModel):
    PARAMETERS = LEARNING_PARAMETERS

    def __init__(self, key: int = 1, bits: int = 8, **kwargs) -> None:
        super().__init__(**kwargs)
        self.start([_Blind(self, key)], n_state_bits=bits, n_actions=9)

    def place(self) -> None:
        pass

    def trial_done(self) -> bool:
        return False


def test_forgetting_start_is_one_line() -> None:
    class NoStart(LearningModel):
        PARAMETERS = LEARNING_PARAMETERS

        def __init__(self, **kwargs) -> None:
            super().__init__(**kwargs)

    with pytest.raises(TypeError, match=r"^NoStart.__init__ must end with self\.start\("):
        NoStart()


def test_a_subclass_of_a_started_model_is_not_refused() -> None:
    class Sub(ForagingModel):
        pass

    assert len(Sub(seed=1).robots) == 10


def test_a_subclass_that_starts_again_with_other_robots_replaces_its_parents() -> None:
    class Tired(Forager):
        pass

    class Swapped(ForagingModel):
        def __init__(self, **kwargs) -> None:
            super().__init__(**kwargs)
            first = self.robots
            self.start([Tired(self) for _ in range(3)], n_state_bits=8, n_actions=8)
            self.first = first

    model = Swapped(seed=1)
    robots = [a for a in model.agents if isinstance(a, Forager)]
    assert len(robots) == 3 and all(type(a) is Tired for a in robots)
    assert all(robot.cell is None for robot in model.first)  # off the grid too
    assert all(robot.cell is not None for robot in model.robots)
    assert model.trial == 1  # the second start begins trial 1 again
    model.step()
    assert model.trial == 1 and model.trial_step == 1


def test_a_state_key_beyond_n_state_bits_is_one_line() -> None:
    model = _Keys(key=1 << 8, bits=8, seed=1)
    with pytest.raises(ValueError, match=r"in \[0, 255\] \(n_state_bits=8\), actual value: 256;"):
        model.step()
    with pytest.raises(TypeError, match=r"_Blind.observe must return an int state key"):
        _Keys(key=1.5, seed=1).step()
    _Keys(key=255, bits=8, seed=1).step()  # the largest key is fine


@pytest.mark.parametrize(("bits", "error"), [(0, ValueError), (31, ValueError), (2.0, TypeError)])
def test_n_state_bits_out_of_range_is_refused(bits, error) -> None:
    with pytest.raises(error, match="n_state_bits must be"):
        _Keys(bits=bits, seed=1)


def test_head_for_out_of_the_actions_is_one_line(monkeypatch) -> None:
    monkeypatch.setattr(Forager, "head_for", lambda self, target: 12)
    model = ForagingModel(seed=1, max_trial_steps=200)
    with pytest.raises(
        ValueError, match=r"^Forager.head_for must return an action in \[0, 7\].*: 12$"
    ):
        while model.running:
            model.step()


def test_warm_starting_another_kind_of_table_says_which_algorithms_can(tmp_path) -> None:
    model = ForagingModel(seed=1, n_trials=1, max_trial_steps=20)
    model.run_model()
    path = model.knowledge.save(tmp_path / "improved.json")
    with pytest.raises(ValueError, match=r"warm-start algorithm='improved' or 'shared_kb_wss'"):
        ForagingModel(algorithm="conventional", knowledge=path)


def test_the_pursuit_model_still_starts_in_two_halves() -> None:
    assert PursuitModel(seed=1, engine="mesa").trial == 1


def test_the_environment_drops_no_bit_silently() -> None:
    from seqq.toolkit.env import ModelParallelEnv

    class Wide(_Keys):
        def __init__(self, **kwargs) -> None:
            super().__init__(key=1 << 8, bits=8, **kwargs)

    env = ModelParallelEnv(Wide)
    with pytest.raises(ValueError, match=r"in \[0, 255\] \(n_state_bits=8\), actual value: 256$"):
        env.reset(seed=1)


def test_old_names_still_work_and_name_the_new_ones() -> None:
    from seqq.knowledge import Target

    with pytest.warns(DeprecationWarning, match=r"Target.prey is deprecated: use Target.key"):
        assert Target(3, 0.0, 0.0, 0, 0).prey == 3
    model = _Keys(key=1, seed=1)
    (robot,) = model.robots
    model.picker.reset({})
    with pytest.warns(DeprecationWarning, match=r"LearningRobot.sense\(\) is deprecated"):
        robot.sense()
    with pytest.warns(DeprecationWarning, match=r"LearningRobot.act\(\) is deprecated"):
        robot.act(0.5)
    with pytest.warns(DeprecationWarning, match=r"LearningRobot.learn\(\) is deprecated"):
        robot.learn()
    assert robot.state == 1 and 0 <= robot.action < 9
    with pytest.warns(DeprecationWarning, match=r"Old.head_for\(target, u\) is deprecated"):

        class Old(_Blind):
            def head_for(self, target, u):
                return 0


class _Rewarded(_Blind):
    """A robot whose reward and sightings are whatever the test sets."""

    given_reward: object = 0.0
    given_sight: object = ()

    def reward(self) -> float:
        return self.given_reward

    def sight(self):
        return self.given_sight


class _Rewards(LearningModel):
    PARAMETERS = LEARNING_PARAMETERS

    def __init__(self, reward: object = 0.0, sight: object = (), **kwargs) -> None:
        super().__init__(**kwargs)
        robot = _Rewarded(self, 1)
        robot.given_reward, robot.given_sight = reward, sight
        self.start([robot], n_state_bits=8, n_actions=9)

    def place(self) -> None:
        pass

    def trial_done(self) -> bool:
        return False


@pytest.mark.parametrize(
    ("reward", "error", "shown"),
    [
        (None, TypeError, "a number, actual value: None"),
        ("1", TypeError, "a number, actual value: '1'"),
        (True, TypeError, "a number, actual value: True"),
        (float("nan"), ValueError, "a finite number, actual value: nan"),
        (float("-inf"), ValueError, "a finite number, actual value: -inf"),
    ],
)
def test_a_reward_that_is_no_finite_number_is_one_line(reward, error, shown) -> None:
    model = _Rewards(reward=reward, seed=1)
    with pytest.raises(error, match=rf"^_Rewarded\.reward must return {shown}$"):
        model.step()
    assert all(
        value == 0.0 for table in model.learner.tables for row in table.values() for value in row
    )


@pytest.mark.parametrize("reward", [1, 2.5, -3])
def test_an_int_or_float_reward_is_learned(reward) -> None:
    model = _Rewards(reward=reward, seed=1)
    model.step()
    assert model.robots[0].last_reward == reward


@pytest.mark.parametrize(
    "entry",
    [(3, 4), 3, (1, 2.0, 3.0, 4.0), None, ("a", 1.0, 2.0), (1, "x", 2.0), (True, 1.0, 2.0)],
)
def test_sightings_that_are_not_key_x_y_are_one_line(entry) -> None:
    model = _Rewards(sight=[(0, 1.0, 1.0), entry], seed=1)
    with pytest.raises(TypeError, match=r"^_Rewarded\.sight must return \(key, x, y\) tuples, "):
        model.step()
    assert not model.knowledge.targets  # nothing of the bad step went into K
    model = _Rewards(sight=[(0, 1.0, 1.0), (1, 2.0, 2.5)], seed=1)
    model.step()
    assert len(model.knowledge.targets) == 2


@pytest.mark.parametrize("x", [float("nan"), float("inf"), np.float64("-inf")])
def test_a_sighting_at_no_finite_position_is_one_line(x) -> None:
    model = _Rewards(sight=[(0, x, 1.0)], seed=1)
    with pytest.raises(ValueError, match=r"^_Rewarded\.sight must give finite positions, "):
        model.step()
    assert not model.knowledge.targets


@pytest.mark.parametrize(
    "sight",
    [
        [(np.int64(0), np.float32(1.0), 2)],  # numpy's numbers, an int position
        [[0, 1.0, 2.0]],  # a list for a tuple
        iter([(0, 1.0, 2.0)]),  # an iterator, read once
    ],
)
def test_other_sightings_of_numbers_go_into_k(sight) -> None:
    model = _Rewards(sight=sight, seed=1)
    model.step()
    assert list(model.knowledge.targets.targets) == [0]


def test_a_sight_that_is_no_sequence_is_one_line() -> None:
    model = _Rewards(sight=5, seed=1)
    with pytest.raises(TypeError, match=r"^_Rewarded\.sight must return a sequence of "):
        model.step()


@pytest.mark.parametrize(
    ("param", "error", "shown"),
    [
        (Param("wind", float, "0.1", "wind", low=0, high=1), TypeError, r"'0\.1'"),
        (Param("wind", float, 1.5, "wind", low=0, high=1), ValueError, r"1\.5"),
        (Param("size", int, 10.0, "size", low=1), TypeError, r"10\.0"),
    ],
)
def test_a_table_default_that_fails_its_own_check_is_refused_at_class_definition(
    param, error, shown
) -> None:
    table = {**LEARNING_PARAMETERS, param.name: param}
    message = rf"^Windy\.PARAMETERS\['{param.name}'\]'s default: .*{shown}$"
    with pytest.raises(error, match=message):

        class Windy(LearningModel):
            PARAMETERS = table

    # the same table with a good default is fine
    good = {**LEARNING_PARAMETERS, "wind": Param("wind", float, 0.1, "wind", low=0)}

    class Calm(LearningModel):
        PARAMETERS = good


def test_a_model_without_a_table_of_its_own_says_so_for_its_parameters() -> None:
    with pytest.raises(
        TypeError, match=r"^unknown parameter 'goal': _Keys declares no PARAMETERS"
    ):
        _Keys(goal=3)
    with pytest.raises(
        TypeError, match=r"^unknown parameter 'goal'; known parameters: n_robots, "
    ):
        ForagingModel(goal=3)  # a table of its own: the usual line
    assert _Keys(rng=4).params["seed"] == 4  # Mesa's names are no unknown parameters
