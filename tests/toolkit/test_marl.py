"""seqq.toolkit.marl: seqq's learners acting and learning in someone else's ParallelEnv."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo import ParallelEnv

from seqq.toolkit.marl import EnvLearners, Sighting, heading_action

ROOT = Path(__file__).resolve().parents[2]
#: Why a test of SISL pursuit skips: it needs the sisl extra, PettingZoo 1.28's pursuit_v6.
SISL = 'SISL pursuit_v6: pip install "seqq[sisl]" (PettingZoo 1.28 or later)'
SECTION = "## seqq's learners on other people's environments"


class Corridor(ParallelEnv):
    """Two agents, fixed observations and rewards whatever they do; ``a`` leaves early.

    ``a`` sees 1, 2, 1 and terminates after step 3 (reward 1 per step); ``b`` sees 0 (nothing)
    and then 3, earns 0.5 per step and is truncated after step 4. Actions are logged.
    """

    metadata: dict[str, Any] = {"name": "corridor_v0"}  # noqa: RUF012
    A_SEES = (1, 2, 1)

    def __init__(self, action_space: spaces.Space | None = None) -> None:
        self.possible_agents = ["a", "b"]
        self.agents: list[str] = []
        self._action = action_space or spaces.Discrete(2)
        self.log: list[dict[str, int]] = []

    def observation_space(self, agent: str) -> spaces.Space:
        return spaces.Discrete(4)

    def action_space(self, agent: str) -> spaces.Space:
        return self._action

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self.t = 0
        self.agents = list(self.possible_agents)
        return {"a": 1, "b": 0}, {"a": {}, "b": {}}

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        self.log.append(dict(actions))
        self.t += 1
        obs, rewards, terms, truncs = {}, {}, {}, {}
        for agent in self.agents:
            if agent == "a":
                obs["a"] = self.A_SEES[self.t % 3]
                rewards["a"], terms["a"], truncs["a"] = 1.0, self.t == 3, False
            else:
                obs["b"] = 3
                rewards["b"], terms["b"], truncs["b"] = 0.5, False, self.t == 4
        self.agents = [a for a in self.agents if not (terms[a] or truncs[a])]
        return obs, rewards, terms, truncs, {a: {} for a in obs}


def identity(agent: str, observation: int) -> int:
    return int(observation)


def greedy(env: ParallelEnv, algorithm: str = "conventional", **kw: Any) -> EnvLearners:
    return EnvLearners(
        env,
        identity,
        n_state_bits=2,
        rng=np.random.default_rng(7),
        algorithm=algorithm,
        epsilon=0.0,
        epsilon_min=0.0,
        **kw,
    )


def test_one_episode_is_eq_11_by_hand() -> None:
    env = Corridor()
    team = greedy(env)
    episode = team.run_episode(seed=0)
    rules = team.knowledge.rules
    r1, r2, r3 = rules.index[1], rules.index[2], rules.index[3]
    x1, x2, x3 = (step["a"] for step in env.log[:3])
    assert x3 == x1  # greedy on Q_a(1, x1) = 0.3 > 0
    qa, qb = team.learner.tables
    # a, step 1: Q(1, x1) = 0.3 * 1; step 2: Q(2, x2) = 0.3 * (1 + 0.95 * 0.3);
    # step 3 terminates: Q(1, x1) = 0.7 * 0.3 + 0.3 * (1 + 0.95 * 0)
    assert qa[r2][x2] == pytest.approx(0.3855, abs=1e-12)
    assert qa[r2][1 - x2] == 0.0
    assert qa[r1][x1] == pytest.approx(0.51, abs=1e-12)
    assert qa[r1][1 - x1] == 0.0
    # b: step 1 from S_0 learns nothing; steps 2-4 in state 3, the last one truncated
    # (bootstraps on Q(3, .)): 0.15, then 0.29775, then 0.44328375
    y = env.log[1]["b"]
    assert [step["b"] for step in env.log[1:]] == [y, y, y]
    assert qb[r3][y] == pytest.approx(0.44328375, abs=1e-12)
    assert 0 not in qa and 0 not in qb
    assert episode.steps == 4 and episode.terminated
    assert episode.rewards == {"a": 3.0, "b": 2.0} and episode.reward == 5.0
    assert episode.modes == {"tracking": 6, "guided": 0, "searching": 1}
    assert env.log[3].keys() == {"b"}  # a has left
    # the reward b earned from S_0 is not credited towards its expertise
    assert team.learner.reward_past.tolist() == [3.0, 1.5]
    assert team.episodes == 1


class Vanishing(Corridor):
    """Corridor, but ``a`` leaves after step 3 with no observation and no termination flag."""

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        obs, rewards, terms, truncs, infos = super().step(actions)
        if terms.pop("a", False):
            del obs["a"], infos["a"]
        return obs, rewards, terms, truncs, infos


def test_an_agent_that_leaves_without_an_observation_bootstraps_on_zero() -> None:
    env = Vanishing()
    team = greedy(env)
    episode = team.run_episode()
    rule = team.knowledge.rules.index[1]
    x1 = env.log[0]["a"]
    assert team.learner.tables[0][rule][x1] == pytest.approx(0.51, abs=1e-12)
    assert not episode.terminated and episode.steps == 4


def test_sequential_changes_nothing_in_a_parallel_env() -> None:
    runs = []
    for algorithm in ("improved", "shared_kb_wss"):
        env = Corridor()
        team = EnvLearners(
            env, identity, n_state_bits=2, rng=np.random.default_rng(5), algorithm=algorithm
        )
        episodes = [team.run_episode() for _ in range(3)]
        runs.append((env.log, [e.rewards for e in episodes], team.knowledge.rules.q))
    assert runs[0] == runs[1]


def test_a_shared_table_takes_every_agents_update_in_order() -> None:
    env = Corridor()
    team = greedy(env, "shared_table")
    team.run_episode()
    q = team.knowledge.rules.q
    x2 = env.log[1]["a"]
    assert q[team.knowledge.rules.index[2]][x2] == pytest.approx(0.3855, abs=1e-12)
    assert team.learner.tables == [{}, {}]


def test_an_agent_in_s0_heads_for_a_target_another_sees() -> None:
    def sight(agent: str, observation: int) -> Sighting:
        if agent == "a":
            return Sighting((0.0, 0.0), [(7, 0.0, 5.0)])
        return Sighting((3.0, 5.0))

    env = Corridor()
    team = greedy(env, "improved", sight=sight, moves=[(-1, 0), (1, 0)])
    episode = team.run_episode()
    assert env.log[0]["b"] == 0  # towards x = 0
    assert episode.modes["guided"] == 1 and episode.modes["searching"] == 0
    assert len(team.knowledge.targets) == 0  # K holds one episode's sightings
    plain = greedy(Corridor(), "conventional", sight=sight, moves=[(-1, 0), (1, 0)])
    assert plain.run_episode().modes["guided"] == 0  # no K for conventional


class Noisy(ParallelEnv):
    """Three agents that see and earn random values from the env's own generator."""

    metadata: dict[str, Any] = {"name": "noisy_v0"}  # noqa: RUF012

    def __init__(self) -> None:
        self.possible_agents = ["a", "b", "c"]
        self.agents: list[str] = []

    def observation_space(self, agent: str) -> spaces.Space:
        return spaces.Discrete(16)

    def action_space(self, agent: str) -> spaces.Space:
        return spaces.Discrete(3)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self.rng = np.random.default_rng(seed)
        self.agents, self.t = list(self.possible_agents), 0
        return self._seen(), {a: {} for a in self.agents}

    def _seen(self) -> dict[str, int]:
        return {a: int(self.rng.integers(0, 16)) for a in self.agents}

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        self.t += 1
        rewards = {a: float(self.rng.normal()) + 0.1 * actions[a] for a in self.agents}
        done = self.t >= 15
        observations = self._seen()
        flags = dict.fromkeys(self.agents, done)
        infos = {a: {} for a in self.agents}
        if done:
            self.agents = []
        return observations, rewards, flags, dict.fromkeys(flags, False), infos


@pytest.mark.parametrize("algorithm", ["improved", "conventional", "shared_table"])
def test_the_compiled_learner_learns_what_the_python_one_does(algorithm: str) -> None:
    """EnvLearners' learner runs on its arrays: the same tables, rules and sums, bit for bit."""
    teams = []
    for compiled in (True, False):
        team = EnvLearners(
            Noisy(), lambda agent, obs: obs, n_state_bits=4, rng=np.random.default_rng(5),
            algorithm=algorithm, epsilon=0.3,
        )  # fmt: skip
        if not compiled:
            team.learner._store = team.knowledge.rules._store = None  # the Python objects
        teams.append(team)
        for episode in range(6):
            team.run_episode(seed=episode)
    fast, slow = teams
    assert fast.learner._store is not None and fast.learner._store.ahead
    assert fast.learner.tables == slow.learner.tables and fast.learner.tables
    assert fast.knowledge.rules.keys == slow.knowledge.rules.keys
    assert fast.knowledge.rules.q == slow.knowledge.rules.q
    assert fast.knowledge.rules.uses == slow.knowledge.rules.uses
    assert fast.learner.reward_past.tolist() == slow.learner.reward_past.tolist()
    assert fast.learner.epsilon == slow.learner.epsilon


def test_heading_action_points_along_the_direction() -> None:
    moves = [(-1, 0), (1, 0), (0, 1), (0, -1), (0, 0)]
    assert heading_action(moves, 3, 1, 0.5) == 1
    assert heading_action(moves, 0, -2, 0.5) == 3
    assert heading_action(moves, -5, 4, 0.5) == 0
    assert heading_action(moves, 2, 2, 0.1) == 1 and heading_action(moves, 2, 2, 0.9) == 2


def test_discrete_actions_with_a_start_are_offset() -> None:
    env = Corridor(spaces.Discrete(2, start=5))
    greedy(env).run_episode()
    assert {a for step in env.log for a in step.values()} <= {5, 6}


def test_bad_input_is_one_line_naming_the_parameter() -> None:
    rng = np.random.default_rng(0)
    team = EnvLearners(Corridor(), lambda agent, obs: 4, n_state_bits=2, rng=rng)
    with pytest.raises(ValueError, match=r"^state must return a key in \[0, 3\], actual value: 4"):
        team.run_episode()
    team = EnvLearners(Corridor(), lambda agent, obs: 1.5, n_state_bits=2, rng=rng)
    with pytest.raises(TypeError, match=r"^state must return an int, actual value: 1.5"):
        team.run_episode()
    box = Corridor(spaces.Box(0, 1, (2,)))
    with pytest.raises(TypeError, match=r"^env.action_space\('a'\) must be gymnasium.spaces."):
        EnvLearners(box, identity, n_state_bits=2, rng=rng)
    with pytest.raises(TypeError, match=r"^rng must be a numpy.random.Generator, actual value: 0"):
        EnvLearners(Corridor(), identity, n_state_bits=2, rng=0)
    with pytest.raises(ValueError, match=r"^n_state_bits must be in \[1, 30\], actual value: 0"):
        EnvLearners(Corridor(), identity, n_state_bits=0, rng=rng)
    with pytest.raises(ValueError, match=r"^alpha must be .*actual value: 2"):
        EnvLearners(Corridor(), identity, n_state_bits=2, rng=rng, alpha=2.0)
    with pytest.raises(ValueError, match=r"^algorithm must be one of"):
        EnvLearners(Corridor(), identity, n_state_bits=2, rng=rng, algorithm="nope")
    with pytest.raises(ValueError, match=r"^moves must give .* 2 actions .*actual value: 1 moves"):
        EnvLearners(Corridor(), identity, n_state_bits=2, rng=rng, sight=print, moves=[(1, 0)])
    moves = [(1, 0), (-1, 0)]
    bad_sight = EnvLearners(
        Corridor(), identity, n_state_bits=2, rng=rng, sight=lambda a, o: (0, 0), moves=moves
    )
    with pytest.raises(TypeError, match=r"^sight must return a Sighting, actual value: \(0, 0\)"):
        bad_sight.run_episode()


def test_sisl_pursuit_briefly_and_the_same_seed_twice() -> None:
    pytest.importorskip("pettingzoo.sisl.pursuit_v6", reason=SISL)
    from seqq.experiments.sisl import MOVES, PursuitSight, evader_state, make_env

    def run() -> tuple[list, list, list]:
        env = make_env(8, n_evaders=3)
        team = EnvLearners(
            env,
            evader_state,
            n_state_bits=8,
            rng=np.random.default_rng(3),
            sight=PursuitSight(env),
            moves=MOVES,
        )
        episodes = [team.run_episode(seed=s) for s in (11, 12)]
        return (
            [(e.rewards, e.modes, e.steps) for e in episodes],
            team.knowledge.rules.q,
            team.learner.tables,
        )

    first, second = run(), run()
    assert first == second
    episodes, q, _ = first
    assert [steps for _, _, steps in episodes] == [8, 8]
    assert sum(m["guided"] for _, m, _ in episodes) > 0  # 3 evaders: often none in sight
    assert any(any(v != 0.0 for v in row) for row in q[1:])


def section_blocks() -> list[str]:
    text = (ROOT / "docs" / "pettingzoo.md").read_text()
    start = text.index(SECTION)
    end = text.find("\n## ", start + len(SECTION))
    section = text[start : end if end >= 0 else len(text)]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_the_docs_section_runs_as_written(capsys: pytest.CaptureFixture) -> None:
    pytest.importorskip("pettingzoo.sisl.pursuit_v6", reason=SISL)
    blocks = section_blocks()
    assert len(blocks) == 3
    space: dict = {"__name__": "pettingzoo_docs"}
    for block in blocks:
        exec(compile(block, "docs/pettingzoo.md", "exec"), space)
    out = capsys.readouterr().out
    assert "episode 1: 10 steps" in out and "episode 2: 10 steps" in out
    assert re.search(r"'guided': [1-9]", out)  # 4 evaders: K guides pursuers that see none
    assert "state must return a key in [0, 255], actual value: 256 (agent 'pursuer_0')" in out
