"""The vector environment: every copy is ``parallel_env``'s episode, bit for bit."""

from __future__ import annotations

import numba
import numpy as np
import pytest

pytest.importorskip("pettingzoo", reason="needs the marl extra")

from models.pursuit import vector_kernel
from models.pursuit.env import parallel_env, vector_env
from seqq.toolkit.vector import ModelVectorEnv

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

#: Short episodes, so that every copy is reset several times within the steps run.
PARAMETER_SETS = [
    {"max_trial_steps": 25},
    {"n_sectors": 6, "frame": "world", "max_trial_steps": 30},
    {"surround": "hull", "n_predators": 12, "n_preys": 3, "observe_target": True,
     "max_trial_steps": 20},
    {"algorithm": "conventional", "team_reward": 1.0, "n_sectors": 5, "max_trial_steps": 35},
    {"n_predators": 24, "n_preys": 2, "width": 6.0, "height": 6.0, "team_reward": 0.5,
     "max_trial_steps": 60},
    {"observe_target": True, "target_ttl": 5, "n_preys": 6, "max_trial_steps": 30},
    {"observe_target": True, "guide_limit": 2, "max_trial_steps": 20, "obs_space": "multibinary"},
]  # fmt: skip
IDS = [
    "paper", "six-world", "hull-target", "conventional-team", "small-arena", "target-ttl",
    "guide-limit-multibinary",
]  # fmt: skip


def run(venv, seed, steps: int, actions_seed: int = 0) -> list:
    """Everything ``venv`` returns over ``steps`` steps of random actions."""
    rng = np.random.default_rng(actions_seed)
    observations, _ = venv.reset(seed=seed)
    record = [observations, venv.states()]
    for _ in range(steps):
        actions = rng.integers(venv.n_actions, size=venv.num_rows)
        observations, rewards, terminations, truncations, infos = venv.step(actions)
        final = [(row, info["terminal_observation"]) for row, info in enumerate(infos) if info]
        record += [observations, rewards, terminations, truncations, final, venv.states()]
    return record


def same(a: list, b: list) -> bool:
    def equal(x, y) -> bool:
        if isinstance(x, list):
            return len(x) == len(y) and all(
                r == s and np.array_equal(u, v) for (r, u), (s, v) in zip(x, y, strict=True)
            )
        return x.dtype == y.dtype and np.array_equal(x, y)

    return len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("params", PARAMETER_SETS, ids=IDS)
def test_every_copy_is_parallel_envs_episode_bit_for_bit(params: dict) -> None:
    compiled = vector_env(3, **params)
    python = ModelVectorEnv(3, lambda: parallel_env(**params))
    a = run(compiled, 40, steps=70)
    b = run(python, 40, steps=70)
    assert same(a, b)
    ends = sum(
        np.count_nonzero(t) + np.count_nonzero(u) for t, u in zip(a[4::6], a[5::6], strict=True)
    )
    assert ends >= 3 * compiled.n_agents  # every copy was reset at least once on the way
    assert not same(a, run(compiled, 41, steps=70))  # the seed matters


def test_the_first_copy_is_parallel_env_with_its_seed() -> None:
    venv = vector_env(2, max_trial_steps=15)
    penv = parallel_env(max_trial_steps=15)
    rows, _ = venv.reset(seed=[9, 4])
    observations, _ = penv.reset(seed=4)
    n = venv.n_agents
    assert np.array_equal(rows[n:], np.stack(list(observations.values())))
    rng = np.random.default_rng(3)
    while penv.agents:
        actions = rng.integers(8, size=venv.num_rows)
        rows, rewards, _, truncations, infos = venv.step(actions)
        step = penv.step(dict(zip(penv.agents, actions[n:].tolist(), strict=True)))
        assert list(step[1].values()) == rewards[n:].tolist()
        last = np.stack(list(step[0].values()))
        if penv.agents:
            assert np.array_equal(rows[n:], last)
    assert truncations[n:].all() and np.array_equal(infos[n]["terminal_observation"], last[0])


def test_the_bits_do_not_depend_on_the_threads() -> None:
    threads = min(numba.config.NUMBA_NUM_THREADS, 4)
    one = run(vector_env(16, num_threads=1, max_trial_steps=20), 5, steps=40)
    many = run(vector_env(16, num_threads=threads, max_trial_steps=20), 5, steps=40)
    assert same(one, many)


def test_numpys_generator_is_stepped_exactly() -> None:
    for seed in (0, 1, 12345, 2**63 - 1):
        state = vector_kernel.pcg64_state(seed)
        mine = [vector_kernel.next_double(state) for _ in range(500)]
        assert mine == np.random.default_rng(seed).random(500).tolist()


def test_the_rows_and_spaces() -> None:
    venv = vector_env(4, n_predators=5, n_preys=2, observe_target=True)
    observations, infos = venv.reset(seed=0)
    assert venv.num_rows == 20 and venv.possible_agents[-1] == "predator_4"
    assert observations.shape == (20, 16) and observations.dtype == np.int8
    assert all(row in venv.observation_space for row in observations)
    assert len(infos) == 20 and not any(infos)
    out = venv.step(np.zeros(20, dtype=np.int64))
    assert [x.shape for x in out[:4]] == [(20, 16), (20,), (20,), (20,)]
    assert out[1].dtype == np.float64 and out[2].dtype == bool


def test_bad_input_is_one_line_before_any_step() -> None:
    with pytest.raises(ValueError, match=r"^num_envs must be an integer >= 1, actual value: 0$"):
        vector_env(0)
    with pytest.raises(TypeError, match=r"^num_envs must be an integer >= 1, actual value: 2.0$"):
        vector_env(2.0)
    with pytest.raises(TypeError, match=r"^unknown parameter 'observe_targets'; known"):
        vector_env(2, observe_targets=True)
    with pytest.raises(ValueError, match=r"^engine must be 'auto' or 'fast'.*'mesa'$"):
        vector_env(2, engine="mesa")
    with pytest.raises(ValueError, match=r"^render_mode must be None in a vector environment"):
        vector_env(2, render_mode="rgb_array")
    with pytest.raises(ValueError, match=r"^num_threads must be an integer in \[1, \d+\]"):
        vector_env(2, num_threads=0)
    venv = vector_env(2, n_predators=3, max_trial_steps=10)
    with pytest.raises(RuntimeError, match="before reset"):
        venv.step(np.zeros(6, dtype=int))
    fresh = run(vector_env(2, n_predators=3, max_trial_steps=10), 8, steps=12)
    venv.reset(seed=8)
    bad = [
        (np.zeros(5, dtype=int), ValueError, r"^actions must have shape \(6,\), .* or \(2, 3\), "
         r"actual shape: \(5,\)$"),
        (np.zeros((3, 2), dtype=int), ValueError, r"actual shape: \(3, 2\)$"),
        (np.ones(6), TypeError, r"^actions .* of an integer dtype \(floats are not truncated\), "
         r"actual dtype: float64$"),
        ([0, 1, 2, 3, -1, 0], ValueError, r"^actions must be integers in \[0, 7\].*-1 \(row 4\)$"),
        ([0, 1, 2, 3, 8, 0], ValueError, r"actual value: 8 \(row 4\)$"),
        ([0, 1, 2.5, 3, 1, 0], TypeError, r"^actions must be integers .*: 2.5 \(row 2"),
        (["a"] * 6, TypeError, r"^actions must be integers"),
    ]  # fmt: skip
    for actions, error, message in bad:
        with pytest.raises(error, match=message):
            venv.step(actions)
    with pytest.raises(
        ValueError, match=r"^seed must hold one seed per copy \(2\), actual length: 3$"
    ):
        venv.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match=r"^seed must give every copy a seed in \[0, "):
        venv.reset(seed=-1)
    # nothing was stepped: the episode goes on as a fresh one
    rng = np.random.default_rng(0)
    record = [fresh[0], venv.states()]
    for _ in range(12):
        out = venv.step(rng.integers(8, size=6))
        final = [(r, i["terminal_observation"]) for r, i in enumerate(out[4]) if i]
        record += [*out[:4], final, venv.states()]
    assert same(fresh, record)


def test_a_seedless_reset_gives_random_copies() -> None:
    venv = vector_env(3)
    a, _ = venv.reset()
    b, _ = venv.reset()
    assert not np.array_equal(a, b)


def test_a_copy_whose_robots_find_no_place_is_named_in_one_line() -> None:
    from models.pursuit.kernel import F_MIN_DIST
    from seqq.arena import PlacementError

    venv = vector_env(3, n_predators=3, n_preys=1, max_trial_steps=10)
    venv.reset(seed=0)
    # no two robots fit 100 apart in 10 x 10: the next episodes cannot be placed
    venv._template["float_params"][F_MIN_DIST] = 100.0
    message = r"^copy 0: a robot found no place in 1000 attempts at min_distance 100.0; lower"
    with pytest.raises(PlacementError, match=message):
        venv.reset(seed=0)
    with pytest.raises(RuntimeError, match="before reset"):
        venv.step(np.zeros(9, dtype=int))


@pytest.mark.parametrize("compiled", [True, False], ids=["vector_env", "ModelVectorEnv"])
def test_a_row_per_copy_steps_as_the_flat_rows_and_close_needs_a_reset(compiled: bool) -> None:
    def make():
        if compiled:
            return vector_env(2, n_predators=3, max_trial_steps=6)
        return ModelVectorEnv(2, lambda: parallel_env(n_predators=3, max_trial_steps=6))

    flat, by_copy = make(), make()
    flat.reset(seed=4)
    by_copy.reset(seed=4)
    actions = np.random.default_rng(2).integers(8, size=(9, 2, 3))
    for step in actions:
        a, b = flat.step(step.ravel()), by_copy.step(step)
        assert all(np.array_equal(x, y) for x, y in zip(a[:4], b[:4], strict=True))
    flat.close()
    with pytest.raises(RuntimeError, match=r"^step\(\) after close\(\), before a reset\(\)$"):
        flat.step(actions[0].ravel())
    assert same(run(flat, 4, steps=9), run(make(), 4, steps=9))  # a reset starts it afresh


def test_states_are_each_copys_state_and_need_a_reset() -> None:
    venv = vector_env(3, frame="world", max_trial_steps=10)
    with pytest.raises(RuntimeError, match=r"^states\(\) before reset\(\)$"):
        venv.states()
    venv.reset(seed=5)
    states = venv.states()
    assert states.shape == (3, *venv.state_space.shape) == (3, 2 * 24 + 4)
    assert states.dtype == np.float32 and all(venv.state_space.contains(s) for s in states)
    penv = parallel_env(frame="world", max_trial_steps=10)
    penv.reset(seed=6)
    assert np.array_equal(states[1], penv.state())
    venv.close()
    with pytest.raises(RuntimeError, match=r"^states\(\) after close\(\), before a reset\(\)$"):
        venv.states()
