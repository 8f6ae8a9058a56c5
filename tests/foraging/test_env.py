"""The foraging model as a PettingZoo environment, checked by PettingZoo's own tests."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

pettingzoo = pytest.importorskip("pettingzoo", reason="needs the marl extra")

from gymnasium import spaces  # noqa: E402
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test  # noqa: E402

from models.foraging.env import env, parallel_env  # noqa: E402
from tests.foraging.test_model import check_invariants  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")
#: PettingZoo 1.28's parallel_seed_test compares whole episodes and the reset outputs; the
#: environments also run on 1.26 and 1.27, whose API tests the other tests run.
NEEDS_128 = pytest.mark.skipif(
    tuple(int(v) for v in pettingzoo.__version__.split(".")[:2]) < (1, 28),
    reason="parallel_seed_test as PettingZoo 1.28 has it",
)

PARAMETER_SETS = [
    {},
    {"n_robots": 3, "width": 12, "height": 12, "n_patches": 1, "max_trial_steps": 80},
    {"n_robots": 25, "sensing_radius": 1, "patch_radius": 0, "max_trial_steps": 60},
]


@pytest.mark.parametrize("params", PARAMETER_SETS)
def test_pettingzoo_parallel_api(params: dict) -> None:
    parallel_api_test(parallel_env(**params), num_cycles=1000)


@pytest.mark.parametrize("params", PARAMETER_SETS)
@NEEDS_128
def test_pettingzoo_seed_test(params: dict) -> None:
    parallel_seed_test(lambda: parallel_env(**params), num_cycles=500)


@pytest.mark.parametrize("params", PARAMETER_SETS[:2])
def test_pettingzoo_aec_api(params: dict) -> None:
    api_test(env(**params), num_cycles=300)


def test_spaces_are_cached_and_sized_by_the_model() -> None:
    e = parallel_env(n_robots=4)
    assert e.possible_agents == ["robot_0", "robot_1", "robot_2", "robot_3"]
    assert e.observation_space("robot_0") is e.observation_space("robot_0")
    assert e.observation_space("robot_0") == spaces.Box(0, 1, (9,), np.int8)
    assert e.action_space("robot_3").n == 8
    multi = parallel_env(n_robots=4, obs_space="multibinary")
    assert multi.observation_space("robot_0") == spaces.MultiBinary(9)


def test_random_episodes_keep_the_models_invariants() -> None:
    e = parallel_env(n_robots=8, max_trial_steps=150)
    for seed in range(3):
        observations, _ = e.reset(seed=seed)
        rng = np.random.default_rng(seed)
        terminations, truncations = {}, {}
        while e.agents:
            actions = {agent: int(rng.integers(8)) for agent in e.agents}
            observations, rewards, terminations, truncations, _ = e.step(actions)
            m = e.model
            allowed = {0.0, m.reward_approach, m.reward_away, m.reward_pickup, m.reward_deliver}
            assert set(rewards.values()) <= allowed
            check_invariants(e.model)
            carrying = [bool(obs[8]) for obs in observations.values()]
            assert carrying == [robot.carrying for robot in e.model.robots]
            assert set(terminations.values()) == {e.model.trial_done()}
        assert all(truncations.values()) != all(terminations.values())  # one ended it
        assert e.model.trial_step <= 150


def test_reset_with_a_seed_is_deterministic_and_the_env_pickles() -> None:
    e = parallel_env(n_robots=5)
    first, _ = e.reset(seed=7)
    e.step({agent: 0 for agent in e.agents})
    copy = pickle.loads(pickle.dumps(e))
    a = e.step({agent: 3 for agent in e.agents})
    b = copy.step({agent: 3 for agent in copy.agents})
    assert all(np.array_equal(a[0][k], b[0][k]) for k in a[0]) and a[1] == b[1]
    again, _ = e.reset(seed=7)
    assert all(np.array_equal(first[k], again[k]) for k in first)


def test_bad_input_is_one_clear_error() -> None:
    with pytest.raises(ValueError, match=r"n_robots must be an integer in \[1, 100000\]"):
        parallel_env(n_robots=0)
    with pytest.raises(TypeError, match="seed is set by the environment"):
        parallel_env(seed=3)
    e = parallel_env(n_robots=2)
    with pytest.raises(RuntimeError, match="before reset"):
        e.step({"robot_0": 0, "robot_1": 0})
    e.reset(seed=1)
    with pytest.raises(ValueError, match=r"action of robot_1 must be an integer in \[0, 7\]"):
        e.step({"robot_0": 0, "robot_1": 9})


def test_the_readmes_python_runs_as_written() -> None:
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "models" / "foraging" / "Readme.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 2
    space: dict = {}
    for block in blocks:
        exec(compile(block, "models/foraging/Readme.md", "exec"), space)
    assert not space["env"].agents  # the episode ran to its end
    assert len(space["model"].trials_frame()) == 20


@pytest.mark.parametrize("obs_space", ["box", "multibinary"])
def test_the_default_state_is_every_agents_last_observation_side_by_side(obs_space) -> None:
    e = parallel_env(n_robots=5, max_trial_steps=40, obs_space=obs_space)
    assert e.state_space == spaces.Box(0, 1, (5 * 9,), np.int8)
    observations, _ = e.reset(seed=2)
    rng = np.random.default_rng(2)
    while True:
        state = e.state()
        assert state.dtype == np.int8 and e.state_space.contains(state)
        assert np.array_equal(state, np.concatenate([observations[a] for a in e.possible_agents]))
        state[:] = 1  # a copy: the next state does not see this
        if not e.agents:
            break
        actions = {a: int(rng.integers(8)) for a in e.agents}
        observations, *_ = e.step(actions)
    unread = parallel_env(n_robots=5, max_trial_steps=40, obs_space=obs_space)
    unread.reset(seed=2)
    rng = np.random.default_rng(2)
    while unread.agents:  # the same episode without reading the state
        last, *_ = unread.step({a: int(rng.integers(8)) for a in unread.agents})
    assert all(np.array_equal(last[a], observations[a]) for a in e.possible_agents)


def test_the_state_passes_pettingzoos_state_test() -> None:
    from pettingzoo.test import state_test

    state_test(env(max_trial_steps=60), parallel_env(max_trial_steps=60), num_cycles=40)


def test_the_vector_environments_states_are_its_copies_states() -> None:
    from models.foraging.env import vector_env

    venv = vector_env(2, n_robots=3, max_trial_steps=5)
    assert venv.state_space == spaces.Box(0, 1, (3 * 9,), np.int8)
    observations, _ = venv.reset(seed=4)
    assert np.array_equal(venv.states(), observations.reshape(2, -1))
    rng = np.random.default_rng(4)
    for _ in range(7):  # past the end of the first episodes: the next ones' states
        observations, *_ = venv.step(rng.integers(8, size=venv.num_rows))
        assert np.array_equal(venv.states(), observations.reshape(2, -1))
