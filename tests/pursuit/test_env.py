"""The pursuit model as a PettingZoo environment, checked by PettingZoo's own tests."""

from __future__ import annotations

import importlib.util
import math
import pickle
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

pettingzoo = pytest.importorskip("pettingzoo", reason="needs the marl extra")

from gymnasium import spaces  # noqa: E402
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test  # noqa: E402

from models.pursuit.env import env, parallel_env  # noqa: E402
from seqq.sensing import sector_of  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")
#: PettingZoo 1.28's parallel_seed_test compares whole episodes and the reset outputs; the
#: environments also run on 1.26 and 1.27, whose API tests the other tests run.
NEEDS_128 = pytest.mark.skipif(
    tuple(int(v) for v in pettingzoo.__version__.split(".")[:2]) < (1, 28),
    reason="parallel_seed_test as PettingZoo 1.28 has it",
)

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-9

PARAMETER_SETS = [
    {},
    {"n_sectors": 6, "frame": "world", "max_trial_steps": 120},
    {"surround": "hull", "n_predators": 12, "n_preys": 3, "observe_target": True},
    {"algorithm": "conventional", "team_reward": 1.0, "n_sectors": 5, "max_trial_steps": 90},
    {"n_predators": 24, "n_preys": 2, "width": 6.0, "height": 6.0, "team_reward": 0.5},
    {"observe_target": True, "target_ttl": 5, "n_preys": 6, "max_trial_steps": 150},
    {"observe_target": True, "guide_limit": 2, "max_trial_steps": 100},
    {"obs_space": "multibinary", "n_preys": 3, "max_trial_steps": 80},
]
IDS = [
    "paper", "six-world", "hull-target", "conventional-team", "small-arena", "target-ttl",
    "guide-limit", "multibinary",
]  # fmt: skip


def random_actions(e, rng: np.random.Generator) -> dict[str, int]:
    n = e.action_space(e.possible_agents[0]).n
    return dict(zip(e.agents, rng.integers(n, size=len(e.agents)).tolist(), strict=True))


@pytest.mark.parametrize("params", PARAMETER_SETS, ids=IDS)
def test_pettingzoo_parallel_api(params: dict) -> None:
    parallel_api_test(parallel_env(**params), num_cycles=1000)


@pytest.mark.parametrize("params", PARAMETER_SETS, ids=IDS)
@NEEDS_128
def test_pettingzoo_seed_test(params: dict) -> None:
    parallel_seed_test(lambda: parallel_env(**params), num_cycles=300)


@pytest.mark.parametrize("params", PARAMETER_SETS[1:4], ids=IDS[1:4])
def test_pettingzoo_aec_api(params: dict) -> None:
    api_test(env(**params), num_cycles=200)


def test_agents_spaces_and_options() -> None:
    e = parallel_env(n_predators=3, n_preys=2, n_sectors=6)
    assert e.possible_agents == ["predator_0", "predator_1", "predator_2"]
    assert e.observation_space("predator_0") is e.observation_space("predator_2")
    assert e.action_space("predator_0") is e.action_space("predator_1")
    assert e.observation_space("predator_0") == spaces.Box(0, 1, (6,), np.int8)
    assert e.action_space("predator_0").n == 6
    assert e.metadata["name"] == "pursuit_v0"
    wide = parallel_env(n_predators=3, observe_target=True)
    assert wide.observation_space("predator_0").shape == (16,)
    multi = parallel_env(n_predators=3, observe_target=True, obs_space="multibinary")
    assert multi.observation_space("predator_0") == spaces.MultiBinary(16)
    a, _ = wide.reset(seed=4)
    b, _ = multi.reset(seed=4)
    assert all(np.array_equal(a[k], b[k]) and b[k] in multi.observation_space(k) for k in a)
    observations, _ = wide.reset(seed=0)
    assert all(obs.shape == (16,) and obs.dtype == np.int8 for obs in observations.values())


def sensed_bits(model, i: int) -> list[int]:
    """Predator i's sector state, by brute force over every free prey."""
    x, y = model.space.agent_positions[i]
    bits = [0] * model.n_sectors
    for prey in model.preys:
        px, py = model.space.agent_positions[prey.index]
        if not prey.surrounded and (px - x) ** 2 + (py - y) ** 2 <= model.sensing_radius**2:
            bits[sector_of(px - x, py - y, model.predators[i].heading, model.n_sectors)] = 1
    return bits


def check_step(e, observations, rewards, before, caught_before) -> None:
    """What must hold after every step of a random episode."""
    m = e.model
    pos = m.space.agent_positions
    n, k = len(pos), m.n_predators
    assert (pos[:, 0] >= 0).all() and (pos[:, 0] <= m.params["width"]).all()
    assert (pos[:, 1] >= 0).all() and (pos[:, 1] <= m.params["height"]).all()
    d = np.hypot(*(pos[:, None, :] - pos[None, :, :]).transpose(2, 0, 1))
    d[np.arange(n), np.arange(n)] = np.inf
    assert d.min() >= m.params["min_distance"] - TOL
    moved = np.hypot(*(pos - before).T)
    assert moved[:k].max() <= m.max_step + TOL and moved[k:].max() <= m.prey_step + TOL
    caught = [prey.surrounded for prey in m.preys]
    for j, was in enumerate(caught_before):
        if was:  # a surrounded prey stays surrounded, and stays put
            assert caught[j] and moved[k + j] == 0.0
    newly = sum(caught) - sum(caught_before)
    team = e.options["team_reward"] * newly
    allowed = {m.reward_approach + team, m.reward_away + team, 0.0 + team}
    assert set(rewards.values()) <= allowed
    s = m.n_sectors
    for i, obs in enumerate(observations.values()):
        assert obs.tolist()[:s] == sensed_bits(m, i)
        if e.options["observe_target"]:
            assert obs[s:].sum() <= 1 and (obs[s:].sum() == 0 or obs[:s].sum() == 0)
    # nothing is learned: every Q value stays 0
    assert not np.any(m.knowledge.rules.q)
    assert all(not any(row for row in t.values()) for t in m.learner.tables)


@pytest.mark.parametrize("params", PARAMETER_SETS, ids=IDS)
def test_random_episodes_keep_the_models_invariants(params: dict) -> None:
    e = parallel_env(**params)
    ends = set()
    for seed in range(2):
        observations, _ = e.reset(seed=seed)
        rng = np.random.default_rng(seed)
        while e.agents:
            before = e.model.space.agent_positions.copy()
            caught_before = [prey.surrounded for prey in e.model.preys]
            observations, rewards, terminations, truncations, _ = e.step(random_actions(e, rng))
            check_step(e, observations, rewards, before, caught_before)
            m = e.model
            assert set(terminations.values()) == {m.n_surrounded == m.n_preys}
            assert set(truncations.values()) == {
                m.n_surrounded < m.n_preys and m.trial_step == m.max_trial_steps
            }
        assert m.trial_step <= m.max_trial_steps
        ends.add("terminated" if all(terminations.values()) else "truncated")
    if params.get("width") == 6.0:
        assert "terminated" in ends  # a small arena gets every prey surrounded


def episode(seed: int, **params) -> list:
    e = parallel_env(**params)
    observations, _ = e.reset(seed=seed)
    rng = np.random.default_rng(seed)
    record = [np.stack(list(observations.values()))]
    while e.agents:
        observations, rewards, terminations, truncations, _ = e.step(random_actions(e, rng))
        record += [
            np.stack(list(observations.values())),
            np.array(list(rewards.values())),
            (list(terminations.values()), list(truncations.values())),
        ]
    return record


def same(a: list, b: list) -> bool:
    return len(a) == len(b) and all(
        np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y
        for x, y in zip(a, b, strict=True)
    )


@pytest.mark.parametrize("params", PARAMETER_SETS, ids=IDS)
def test_both_engines_give_the_same_episodes(params: dict) -> None:
    params = {**params, "max_trial_steps": min(params.get("max_trial_steps", 500), 150)}
    for seed in (3, 11):
        fast = episode(seed, engine="fast", **params)
        mesa = episode(seed, engine="mesa", **params)
        assert same(fast, mesa)
    assert not same(fast, episode(4, engine="fast", **params))  # the seed matters


def test_the_target_option_shows_and_follows_ks_targets() -> None:
    params = {"observe_target": True, "max_trial_steps": 60}
    e = parallel_env(**params)
    e.reset(seed=5)
    rng = np.random.default_rng(5)
    shown = 0
    while e.agents:
        observations, *_ = e.step(random_actions(e, rng))
        m = e.model
        for i, obs in enumerate(observations.values()):
            predator = m.predators[i]
            if obs[8:].any():
                shown += 1
                assert predator.goal in m.knowledge.targets  # it heads for a target of K
            else:
                assert predator.goal == -1
    assert shown > 0
    off = parallel_env(observe_target=True, algorithm="conventional", max_trial_steps=60)
    off.reset(seed=5)
    observations, *_ = off.step(random_actions(off, rng))
    assert not any(obs[8:].any() for obs in observations.values())  # no K, no target


def test_reset_with_a_seed_is_deterministic_and_the_env_pickles() -> None:
    e = parallel_env(observe_target=True)
    first, _ = e.reset(seed=7)
    e.step(dict.fromkeys(e.agents, 0))
    copy = pickle.loads(pickle.dumps(e))
    for _ in range(5):
        a = e.step(dict.fromkeys(e.agents, 3))
        b = copy.step(dict.fromkeys(copy.agents, 3))
        assert all(np.array_equal(a[0][k], b[0][k]) for k in a[0]) and a[1] == b[1]
    again, _ = e.reset(seed=7)
    assert all(np.array_equal(first[k], again[k]) for k in first)


def test_rgb_array_draws_the_arena_and_changes_when_robots_move() -> None:
    e = parallel_env(render_mode="rgb_array")
    e.reset(seed=2)
    image = e.render()
    assert image.dtype == np.uint8 and image.shape == (408, 408, 3)
    blue = np.all(image == (31, 119, 180), axis=2)
    red = np.all(image == (214, 39, 40), axis=2)
    assert blue.sum() > red.sum() > 0  # 20 predators, 4 preys
    e.step(dict.fromkeys(e.agents, 1))
    assert not np.array_equal(image, e.render())
    assert parallel_env().render() is None


def test_bad_input_is_one_clear_error() -> None:
    with pytest.raises(
        TypeError, match=r"unknown parameter 'observe_targets'; known .*team_reward"
    ):
        parallel_env(observe_targets=True)
    with pytest.raises(
        ValueError,
        match=r"^team_reward must be a number in \[-1000000000, 1000000000\], "
        r"actual value: 1000000000000.0$",
    ):
        parallel_env(team_reward=10**12)
    with pytest.raises(TypeError, match=r"observe_target must be True or False, actual value: 1"):
        parallel_env(observe_target=1)
    with pytest.raises(
        ValueError, match=r"^obs_space must be one of 'box', 'multibinary', actual value: 'bits'$"
    ):
        parallel_env(obs_space="bits")
    with pytest.raises(
        ValueError, match=r"n_sectors must be an integer in \[2, 16\], actual value: 1"
    ):
        parallel_env(n_sectors=1)
    with pytest.raises(ValueError, match=r"render_mode must be one of None, 'rgb_array'"):
        parallel_env(render_mode="human")
    with pytest.raises(TypeError, match="n_trials is set by the environment"):
        parallel_env(n_trials=3)
    e = parallel_env(n_predators=2)
    with pytest.raises(RuntimeError, match="before reset"):
        e.step({"predator_0": 0, "predator_1": 0})
    e.reset(seed=1)
    with pytest.raises(ValueError, match=r"action of predator_1 must be an integer in \[0, 7\], "):
        e.step({"predator_0": 0, "predator_1": 8})
    with pytest.raises(ValueError, match=r"missing: 'predator_1'"):
        e.step({"predator_0": 0})
    with pytest.raises(ValueError, match=r"predator_0 .* actual value: -1$"):
        e.step({"predator_0": -1, "predator_1": 0})
    # no action is truncated or converted: each of these once stepped as another action
    for bad, shown in [
        (1.5, r"1\.5 \(float\)"),
        (2.0, r"2\.0 \(float\)"),
        (np.float32(2.7), r"(np\.float32\()?2\.7\)? \(float32\)"),  # numpy 2's repr, or 1's
        ("3", r"'3' \(str\)"),
        (True, r"True \(bool\)"),
        (None, r"None \(NoneType\)"),
        (np.array([1]), r"array\(\[1\]\) \(ndarray\)"),
    ]:
        with pytest.raises(
            TypeError,
            match=rf"^action of predator_1 must be an integer in \[0, 7\], actual value: {shown}$",
        ):
            e.step({"predator_0": 0, "predator_1": bad})
    with pytest.raises(TypeError, match=r"^actions must be a dict of agent name to action"):
        e.step([0, 1])
    with pytest.raises(
        ValueError,
        match=r"^actions must name this environment's agents \(predator_0 \.\. predator_1\), "
        r"actual key: 'prey_0'$",
    ):
        e.step({"predator_0": 0, "predator_1": 0, "prey_0": 1})
    # what policies hand over: numpy integers and 0-d integer arrays
    _, rewards, *_ = e.step({"predator_0": np.int32(3), "predator_1": np.array(7)})
    assert set(rewards) == {"predator_0", "predator_1"}


def pettingzoo_section(title: str) -> str:
    text = (ROOT / "docs" / "pettingzoo.md").read_text()
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end >= 0 else len(text)]


def missing(block: str) -> list[str]:
    """The packages a block's ``# needs:`` line names that are not installed."""
    needs = re.match(r"# needs: (.*)\n", block)
    names = [] if needs is None else [n.strip() for n in needs.group(1).split(",")]
    return [n for n in names if importlib.util.find_spec(n) is None]


def test_the_docs_python_runs_as_written(capsys: pytest.CaptureFixture) -> None:
    text = pettingzoo_section("seqq models as PettingZoo environments") + pettingzoo_section(
        "Training with Stable-Baselines3, SuperSuit and Tianshou"
    )
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 6
    assert sum(bool(re.match("# needs: ", b)) for b in blocks) == 3
    space: dict = {"__name__": "pettingzoo_docs"}
    ran = 0
    for block in blocks:
        if not missing(block):
            exec(compile(block, "docs/pettingzoo.md", "exec"), space)
            ran += 1
    out = capsys.readouterr().out
    assert "predator_0" in out and "Box(0, 1, (8,), int8)" in out
    assert "state (100,) float32" in out
    assert "(5120, 8) int8 (5120,)" in out and "episodes ended" in out
    assert out.count("trained on") == ran - 3 - (importlib.util.find_spec("tianshou") is not None)
    if importlib.util.find_spec("tianshou") is not None:
        assert "['predator_0', 'predator_1'] (8,)" in out


def test_the_benchmark_runs_in_its_quick_mode() -> None:
    pytest.importorskip("pettingzoo.sisl.pursuit_v6", reason="SISL pursuit_v6 (PettingZoo 1.28)")
    from benchmarks import env_bench

    results = env_bench.measure(quick=True)
    assert set(results) == set(env_bench.default_names())
    assert {"sisl-pursuit", "seqq-24", "seqq-vector-1024-1t", "seqq-vector-1024-2t"} <= set(
        results
    )
    assert results["seqq-vector-1024-1t"]["agents"] == 1024 * 20
    assert all(r["us"] > 0 for r in results.values())
    table = env_bench.report(results)
    assert "x" in table and "1 -> 2 threads" in table


def episode_with_states(seed: int, **params) -> tuple[list, list]:
    """:func:`episode`, reading ``state()`` after the reset and after every step."""
    e = parallel_env(**params)
    observations, _ = e.reset(seed=seed)
    rng = np.random.default_rng(seed)
    record = [np.stack(list(observations.values()))]
    states = [e.state()]
    while e.agents:
        observations, rewards, terminations, truncations, _ = e.step(random_actions(e, rng))
        states.append(e.state())
        record += [
            np.stack(list(observations.values())),
            np.array(list(rewards.values())),
            (list(terminations.values()), list(truncations.values())),
        ]
    return record, states


@pytest.mark.parametrize("params", PARAMETER_SETS[:5], ids=IDS[:5])
def test_the_state_is_where_the_robots_are_and_reading_it_changes_nothing(params) -> None:
    params = {**params, "max_trial_steps": min(params.get("max_trial_steps", 500), 120)}
    fast, fast_states = episode_with_states(5, engine="fast", **params)
    mesa, mesa_states = episode_with_states(5, engine="mesa", **params)
    assert same(fast, episode(5, engine="fast", **params))  # the same episode as unread
    assert same(fast, mesa) and same(fast_states, mesa_states)
    e = parallel_env(**params)
    e.reset(seed=5)
    for _ in range(7):
        e.step(random_actions(e, np.random.default_rng(1)))
    state, m = e.state(), e.model
    assert e.state_space.contains(state) and state.dtype == np.float32
    n = m.n_predators + m.n_preys
    ego = m.params["frame"] == "egocentric"
    assert state.shape == ((4 if ego else 2) * n + m.n_preys,)
    where = np.array([[r.pos[0] / m.params["width"], r.pos[1] / m.params["height"]]
                      for r in (*m.predators, *m.preys)])  # fmt: skip
    np.testing.assert_allclose(state[: 2 * n], where.ravel(), rtol=1e-6)
    if ego:
        heading = np.arctan2(state[2 * n + 1 : 4 * n : 2], state[2 * n : 4 * n : 2])
        want = [math.remainder(r.heading, 2 * math.pi) for r in (*m.predators, *m.preys)]
        np.testing.assert_allclose(heading, want, atol=1e-5)
    assert state[-m.n_preys :].tolist() == [float(p.surrounded) for p in m.preys]
    assert len({s.tobytes() for s in fast_states}) > 1  # it follows the episode


def test_the_state_passes_pettingzoos_state_test() -> None:
    from pettingzoo.test import state_test

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning either
        state_test(env(max_trial_steps=100), parallel_env(max_trial_steps=100), num_cycles=50)


def test_the_state_before_reset_or_after_close_is_one_line() -> None:
    e = parallel_env()
    with pytest.raises(RuntimeError, match=r"^state\(\) before reset\(\), or after close\(\)$"):
        e.state()
    e.reset(seed=1)
    assert e.state().shape == e.state_space.shape
    e.close()
    with pytest.raises(RuntimeError, match=r"^state\(\) before reset\(\)"):
        e.state()
