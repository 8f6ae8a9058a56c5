"""seqq's learners on other people's environments: :class:`EnvLearners` drives a ParallelEnv.

Any PettingZoo ``ParallelEnv`` whose agents have ``Discrete`` action spaces will do. You
supply what the paper's robots have and the environment does not say:

- ``state(agent, observation) -> key``: the agent's state bits, an int in
  ``[0, 2 ** n_state_bits - 1]``; 0 is ``S_0``, nothing sensed (eqs. 4-6).
- optionally ``sight(agent, observation) -> Sighting``: where the agent is and the targets it
  sees, as ``(key, x, y)`` in one frame of coordinates shared by the team; with ``moves``,
  each action's displacement in that frame. These feed the knowledge base K (eq. 1).

Each step of an episode, for the agents alive (``env.agents``), in ``possible_agents``
order:

1. when some agent is in ``S_0``, K is refilled with the sightings every agent reports
   from this step's observations (only agents in ``S_0`` read K);
2. an agent whose state is not ``S_0`` chooses by its rule (eq. 3, epsilon-greedy, from one
   uniform number of the :class:`numpy.random.Generator` you pass); one in ``S_0`` heads for
   the least-claimed target of K, the nearest on ties (:func:`seqq.toolkit.robot.choose`),
   when the algorithm uses K and K has one; otherwise it picks an action at random;
3. ``env.step`` moves everyone at once; each agent's reward and next state feed eq. (11)
   through :meth:`seqq.learners.TeamLearner.learn` (an agent that terminates, or leaves
   ``env.agents`` without an observation, bootstraps on 0). As in the toolkit's robots,
   ``R_0`` is not learned and a reward earned from ``S_0`` is not credited.

At the end of an episode the learner's end of trial runs: expertise (eq. 12), WSS
(eqs. 13-15) and epsilon's decay.

The order (algorithm.md gap 5). A ParallelEnv gives every agent its observation from one
snapshot and moves them together, so no agent can sense after another has moved: here every
algorithm decides simultaneously, and the ``sequential`` switch changes nothing
(``improved`` behaves as ``shared_kb_wss``). Every agent's update of the last step is in its
table before anyone chooses, in agent order.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

try:
    from gymnasium import spaces
except ImportError:  # pragma: no cover - depends on the environment
    raise ImportError(
        'seqq.toolkit.marl needs PettingZoo 1.28 or later: pip install "seqq[marl]"'
    ) from None

from seqq.guidance import TargetPicker
from seqq.knowledge import SharedKnowledge, Target
from seqq.learners import TeamLearner, check_epsilons, settings_for
from seqq.params import check_values
from seqq.toolkit.model import LEARNING_PARAMETERS
from seqq.toolkit.robot import choose

__all__ = ["EnvLearners", "Episode", "Sighting", "heading_action"]

#: The learning parameters :class:`EnvLearners` takes, with the ranges the models check.
SETTINGS = (
    "algorithm", "alpha", "gamma", "epsilon", "epsilon_decay", "epsilon_min", "share_every",
    "impressibility", "expertise",
)  # fmt: skip
_TABLE = {name: LEARNING_PARAMETERS[name] for name in SETTINGS}


@dataclass(frozen=True)
class Sighting:
    """What one agent tells K in a step."""

    position: tuple[float, float]
    """Where the agent is, in the team's frame."""
    targets: Sequence[tuple[int, float, float]] = ()
    """The targets it sees: ``(key, x, y)``; one key names one target."""


@dataclass(frozen=True)
class Episode:
    """What happened in one episode."""

    episode: int
    """Its number, from 1."""
    steps: int
    """Calls of ``env.step``."""
    rewards: dict[str, float]
    """Each agent's summed reward."""
    terminated: bool
    """Whether some agent terminated (rather than every one being truncated)."""
    epsilon: float
    """The exploration probability the episode ran with."""
    modes: dict[str, int] = field(default_factory=dict)
    """Agent-steps by how the action was chosen: tracking (a rule), guided (K), searching."""

    @property
    def reward(self) -> float:
        """The team's reward: the agents' rewards summed."""
        return math.fsum(self.rewards.values())


def heading_action(moves: Sequence[tuple[float, float]], dx: float, dy: float, u: float) -> int:
    """The action whose move points most nearly along ``(dx, dy)``, ties broken by ``u``.

    The score of a move is its cosine with the direction (0 for a move of length 0, such as
    "stay"); among the best, ``u`` in [0, 1) picks evenly.
    """
    norm = math.hypot(dx, dy)
    scores = []
    for mx, my in moves:
        length = math.hypot(mx, my)
        scores.append(0.0 if length == 0.0 or norm == 0.0 else (mx * dx + my * dy) / length)
    best = max(scores)
    ties = [k for k, s in enumerate(scores) if s >= best - 1e-12 * max(1.0, abs(best))]
    return ties[min(int(u * len(ties)), len(ties) - 1)]


class EnvLearners:
    """The agents of a PettingZoo ParallelEnv acting and learning as a seqq team.

    Args:
        env: A ``pettingzoo.ParallelEnv``; every agent's action space is ``Discrete`` of the
            same size. Agent ``possible_agents[i]`` learns into table ``i``.
        state: ``state(agent, observation) -> int``, the state key (see the module doc).
        n_state_bits: How many bits a state has, 1 to 30.
        rng: Where every random number comes from.
        algorithm: A name of :data:`seqq.learners.ALGORITHMS`; default ``"improved"``.
        sight: ``sight(agent, observation) -> Sighting`` for K; None leaves K empty, so
            agents in ``S_0`` search at random under every algorithm.
        moves: With ``sight``: the ``(dx, dy)`` of each action in the sighting's frame, so
            that an agent can head for a target (:func:`heading_action`).
        **settings: Learning settings (``alpha``, ``gamma``, ``epsilon``, ``epsilon_decay``,
            ``epsilon_min``, ``share_every``, ``impressibility``, ``expertise``), checked
            against the toolkit's table; defaults as in the models.

    Attributes:
        knowledge: The team's rules R and targets K.
        learner: The team's :class:`~seqq.learners.TeamLearner`.
        episodes: Episodes run so far.
    """

    def __init__(
        self,
        env: Any,
        state: Callable[[str, Any], int],
        *,
        n_state_bits: int,
        rng: np.random.Generator,
        algorithm: str = "improved",
        sight: Callable[[str, Any], Sighting] | None = None,
        moves: Sequence[tuple[float, float]] | None = None,
        **settings: Any,
    ) -> None:
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, actual value: {rng!r}")
        if not callable(state):
            raise TypeError(f"state must be callable, actual value: {state!r}")
        if isinstance(n_state_bits, bool) or not isinstance(n_state_bits, numbers.Integral):
            raise TypeError(f"n_state_bits must be an integer, actual value: {n_state_bits!r}")
        if not 1 <= n_state_bits <= 30:
            raise ValueError(f"n_state_bits must be in [1, 30], actual value: {n_state_bits}")
        p = check_values(_TABLE, {"algorithm": algorithm, **settings})
        check_epsilons(p, _TABLE["epsilon_min"].default)
        self.env = env
        self.agents = list(env.possible_agents)
        self.index = {agent: i for i, agent in enumerate(self.agents)}
        self.n_actions, self.action_start = _discrete_actions(env, self.agents)
        if sight is not None:
            if not callable(sight):
                raise TypeError(f"sight must be callable or None, actual value: {sight!r}")
            moves = _check_moves(moves, self.n_actions)
        self.state = state
        self.sight = sight
        self.moves = moves
        self.rng = rng
        self.n_state_bits = int(n_state_bits)
        self.max_key = (1 << self.n_state_bits) - 1
        self.params = p
        self.knowledge = SharedKnowledge(self.n_state_bits, None, self.n_actions)
        learner_settings = settings_for(
            p["algorithm"], **{k: v for k, v in p.items() if k != "algorithm"}
        )
        self.learner = TeamLearner(learner_settings, len(self.agents), self.knowledge.rules)
        self.learner.use_store()  # eqs. (3) and (11) compiled, as in the toolkit's models
        self._picker = TargetPicker(self.knowledge.targets)
        self.episodes = 0

    def key(self, agent: str, observation: Any) -> int:
        """The user's state key for ``agent``, checked."""
        key = self.state(agent, observation)
        if isinstance(key, bool) or not isinstance(key, numbers.Integral):
            raise TypeError(f"state must return an int, actual value: {key!r} (agent {agent!r})")
        if not 0 <= key <= self.max_key:
            raise ValueError(
                f"state must return a key in [0, {self.max_key}], actual value: {key} "
                f"(agent {agent!r})"
            )
        return int(key)

    def run_episode(self, seed: int | None = None) -> Episode:
        """Reset the env (with ``seed``), play one episode, learning, and end the trial."""
        env = self.env
        learner = self.learner
        rules = self.knowledge.rules
        self.episodes += 1
        epsilon = learner.epsilon
        observations, _ = env.reset(seed=seed)
        states = {a: self.key(a, o) for a, o in observations.items()}
        totals = dict.fromkeys(self.agents, 0.0)
        modes = {"tracking": 0, "guided": 0, "searching": 0}
        steps = 0
        terminated = False
        while env.agents:
            alive = [a for a in self.agents if a in env.agents]
            for agent in alive:  # an agent that joins mid-episode
                if agent not in states:
                    states[agent] = self.key(agent, observations[agent])
            u = self.rng.random(len(self.agents)).tolist()
            where: dict[str, tuple[float, float]] = {}
            if any(states[a] == 0 for a in alive):  # only agents in S_0 read K
                where = self._fill_knowledge(alive, observations, steps)
            self._picker.reset({})
            chosen: dict[str, tuple[int, int]] = {}
            for agent in alive:
                i = self.index[agent]
                rule = rules.lookup(states[agent])
                action, mode = self._choose(i, rule, states[agent], u[i], where.get(agent))
                modes[mode] += 1
                chosen[agent] = (rule, action)
            observations, rewards, terms, _, _ = env.step(
                {a: self.action_start + action for a, (_, action) in chosen.items()}
            )
            steps += 1
            for agent, (rule, action) in chosen.items():
                reward = float(rewards.get(agent, 0.0))
                totals[agent] += reward
                ended = terms.get(agent, False) or agent not in observations
                terminated = terminated or bool(terms.get(agent, False))
                nxt = 0 if ended else self.key(agent, observations[agent])
                if states[agent] != 0:
                    learner.learn(self.index[agent], rule, action, reward, rules.lookup(nxt))
                states[agent] = nxt
        learner.end_trial(self.episodes)
        self.knowledge.targets.clear()
        return Episode(self.episodes, steps, totals, terminated, epsilon, modes)

    def _fill_knowledge(
        self, alive: list[str], observations: Mapping[str, Any], step: int
    ) -> dict[str, tuple[float, float]]:
        """K becomes this step's sightings; returns where each agent is."""
        where: dict[str, tuple[float, float]] = {}
        if self.sight is None or not self.learner.settings.knowledge_base:
            return where
        targets = self.knowledge.targets
        targets.clear()
        for agent in alive:
            seen = self.sight(agent, observations[agent])
            if not isinstance(seen, Sighting):
                raise TypeError(
                    f"sight must return a Sighting, actual value: {seen!r} (agent {agent!r})"
                )
            where[agent] = seen.position
            for key, x, y in seen.targets:
                targets.observe(key, x, y, step)
        return where

    def _choose(
        self, i: int, rule: int, state: int, u: float, position: tuple[float, float] | None
    ) -> tuple[int, str]:
        """Step (3.4) for agent ``i`` (:func:`seqq.toolkit.robot.choose`)."""

        def head_for(target: Target) -> int:
            x, y = position
            return heading_action(self.moves, target.x - x, target.y - y, u)

        action, mode, _ = choose(
            self.learner, self._picker, i, rule, state, u, lambda: position, head_for
        )
        return action, mode


def _discrete_actions(env: Any, agents: list[str]) -> tuple[int, int]:
    """``(n, start)`` of the agents' ``Discrete`` action spaces, all the same."""
    if not agents:
        raise ValueError("env.possible_agents must not be empty, actual value: []")
    sizes = set()
    for agent in agents:
        space = env.action_space(agent)
        if not isinstance(space, spaces.Discrete):
            raise TypeError(
                f"env.action_space({agent!r}) must be gymnasium.spaces.Discrete, "
                f"actual value: {space!r}"
            )
        sizes.add((int(space.n), int(space.start)))
    if len(sizes) != 1:
        raise ValueError(
            f"every agent's action space must be the same Discrete(n), actual values: "
            f"{sorted(sizes)}"
        )
    return sizes.pop()


def _check_moves(
    moves: Sequence[tuple[float, float]] | None, n_actions: int
) -> list[tuple[float, float]]:
    """The ``(dx, dy)`` of each action, one per action."""
    if moves is None or len(moves) != n_actions:
        got = None if moves is None else f"{len(moves)} moves"
        raise ValueError(
            f"moves must give the (dx, dy) of each of the {n_actions} actions when sight is "
            f"given, actual value: {got}"
        )
    return [(float(dx), float(dy)) for dx, dy in moves]
