"""The robots' behaviours database: the knowledge base K and the rules repository R (section 3).

- :class:`KnowledgeBase` is eq. (1), ``K = {T_i(x_i, y_i), m_i}``: the targets the team has found,
  with their last seen position and a moving flag. It is shared by the whole team.
- :class:`RulesRepository` is eqs. (2)-(6): one rule per sensed state, ``R_i: if S = S_i then
  P(a_k | S_i)``, appended the first time any robot meets the state. Each rule holds the action
  values ``Q(S_i, .)`` of the team table and how often it was used; its weight vector ``W_i``
  (eq. 3) is derived from them by :func:`seqq.learning.action_weights`. ``R_0`` (nothing sensed)
  is always present, first, and is never learned: its weights stay uniform, ``W_0 = [1/N ...]``
  (eq. 5), which is the random search.
- :class:`SharedKnowledge` bundles the two: the model-level object ``model.knowledge``.

Forgetting targets (algorithm.md gap 6). Targets move, so an entry of K is refreshed on every
sighting and dropped when it can no longer be right:

1. the task is done with it (the pursuit: its prey is surrounded, so it needs no following);
2. a robot that was heading for it arrives at the stored position and does not sense the
   target there (it has moved on);
3. optionally, it has not been refreshed for ``ttl`` steps;
4. at the start of every trial, since every robot is placed at random again.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from seqq import knowledge_file

if TYPE_CHECKING:
    from seqq.knowledge_file import FileContents, RunState, SavedKnowledge
    from seqq.learner_store import Store
    from seqq.learners import TeamLearner

__all__ = ["KnowledgeBase", "RulesRepository", "SharedKnowledge", "Target"]


@dataclass
class Target:
    """One entry ``T_i(x_i, y_i), m_i`` of the knowledge base (eq. 1).

    Attributes:
        key: Which target it is, in the task's own numbering (the pursuit model's prey, the
            foraging model's patch): robots recognise the target they see.
        x: Last seen x.
        y: Last seen y.
        moving: ``m_i``: 1 if the target had moved between its last two sightings, else 0.
        seen_at: Model step of the last sighting.
    """

    key: int
    x: float
    y: float
    moving: int
    seen_at: int

    @property
    def prey(self) -> int:
        """Deprecated name of :attr:`key`."""
        warnings.warn(
            "Target.prey is deprecated: use Target.key", DeprecationWarning, stacklevel=2
        )
        return self.key


class KnowledgeBase:
    """The shared knowledge base K of eq. (1).

    Args:
        ttl: Drop a target that has not been seen for more than this many steps; None keeps
            it until one of the other forgetting rules applies (see the module docstring).
    """

    def __init__(self, ttl: int | None = None) -> None:
        self.ttl = ttl
        self.targets: dict[int, Target] = {}

    def __len__(self) -> int:
        return len(self.targets)

    def __contains__(self, key: int) -> bool:
        return key in self.targets

    def observe(self, key: int, x: float, y: float, step: int) -> None:
        """Record a sighting of target ``key`` at ``(x, y)``: store it or refresh it."""
        target = self.targets.get(key)
        if target is None:
            self.targets[key] = Target(key, x, y, 0, step)
        else:
            target.moving = int(target.x != x or target.y != y)
            target.x = x
            target.y = y
            target.seen_at = step

    def forget(self, key: int) -> None:
        """Drop the entry of target ``key`` if there is one."""
        self.targets.pop(key, None)

    def expire(self, step: int) -> None:
        """Drop the targets not seen for more than ``ttl`` steps (no-op when ttl is None)."""
        if self.ttl is None:
            return
        stale = [p for p, t in self.targets.items() if step - t.seen_at > self.ttl]
        for key in stale:
            del self.targets[key]

    def clear(self) -> None:
        """Forget every target."""
        self.targets.clear()

    def records(self) -> list[dict]:
        """The targets as rows ``{key, x, y, moving, seen_at}``, ordered by key."""
        return [vars(self.targets[p]).copy() for p in sorted(self.targets)]


class RulesRepository:
    """The rules repository R of eqs. (2)-(6), one rule per state met.

    Rules are numbered in the order their states were first met; rule 0 is ``R_0`` for the
    state ``S_0 = 0`` (nothing sensed). There are at most ``2 ** n_sectors`` rules (eq. 6).

    Args:
        n_sectors: Number of state bits (the paper's sensing sectors).
        n_actions: Number N of actions, the length of each rule's weight vector; by default
            ``n_sectors``, as in the paper, where a robot moves into one of its sectors.

    Attributes:
        keys: The state key of each rule (see :func:`seqq.sensing.bits_to_key`).
        index: Map from state key to rule number.
        q: The team's action values ``Q(S_i, .)``, one list of N floats per rule. Under a
            private-table algorithm they stay zero and each robot's own table holds its values.
        uses: How many times each rule chose an action.
    """

    def __init__(self, n_sectors: int = 8, n_actions: int | None = None) -> None:
        self.n_sectors = int(n_sectors)
        self.n_actions = self.n_sectors if n_actions is None else int(n_actions)
        self.max_rules = 2**self.n_sectors
        self.keys: list[int] = []
        self.index: dict[int, int] = {}
        self._q: list[list[float]] = []
        self._uses: list[int] = []
        #: The learner's arrays while a model steps (:mod:`seqq.learner_store`), or None.
        self._store: Store | None = None
        self.lookup(0)

    def __len__(self) -> int:
        return len(self.keys)

    def _pulled(self) -> None:
        store = self._store
        if store is not None and store.ahead:
            store.pull()

    @property
    def q(self) -> list[list[float]]:
        """The team's action values, one list of N floats per rule (see the class)."""
        self._pulled()
        return self._q

    @q.setter
    def q(self, value: list[list[float]]) -> None:
        self._pulled()
        self._q = value

    @property
    def uses(self) -> list[int]:
        """How many times each rule chose an action."""
        self._pulled()
        return self._uses

    @uses.setter
    def uses(self, value: list[int]) -> None:
        self._pulled()
        self._uses = value

    def lookup(self, key: int) -> int:
        """Steps (3.2)-(3.3): return the rule of state ``key``, appending it if it is new.

        A new rule starts with all action values 0, so its weights are uniform like ``R_0``.
        """
        rule = self.index.get(key)
        if rule is None:
            rule = len(self.keys)
            self.index[key] = rule
            self.keys.append(key)
            store = self._store
            if store is not None and store.ahead:
                store.add_rule(rule)
            else:
                self._q.append([0.0] * self.n_actions)
                self._uses.append(0)
        return rule

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the Python objects, up to date, without the learner's store."""
        self._pulled()
        state = self.__dict__.copy()
        state["_store"] = None
        return state

    def get(self, key: int) -> int | None:
        """The rule number of state ``key``, or None if no robot has met it yet."""
        return self.index.get(key)


class SharedKnowledge:
    """The behaviours database shared by the team: rules R and targets K.

    Args:
        n_sectors: Number of state bits (the paper's sensing sectors).
        target_ttl: See :class:`KnowledgeBase`.
        n_actions: Number of actions; by default ``n_sectors`` (see :class:`RulesRepository`).

    Saving (:mod:`seqq.knowledge_file`, docs/knowledge-format.md). R and K are the team's;
    each robot's own table and expertise live in its learner. A model links them with
    :meth:`attach`, so that :meth:`save` writes the whole of what the team learned.

    Attributes:
        rules: The :class:`RulesRepository`.
        targets: The :class:`KnowledgeBase`.
        learner: The team's learner (robot tables, expertise), when attached.
        params: The parameters the knowledge is learned under, when attached.
        run_state: Returns the run's state at a trial boundary (else None), when attached.
        model: The attached model's class and its task's classes (``module:Name``), or [].
        saved: What :meth:`load` read besides R and K; None for knowledge built in memory.
    """

    def __init__(
        self, n_sectors: int = 8, target_ttl: int | None = None, n_actions: int | None = None
    ) -> None:
        self.rules = RulesRepository(n_sectors, n_actions)
        self.targets = KnowledgeBase(target_ttl)
        self.learner: TeamLearner | None = None
        self.params: dict[str, Any] | None = None
        self.run_state: Callable[[], RunState | None] | None = None
        self.model: list[str] = []
        self.saved: SavedKnowledge | None = None

    def attach(
        self,
        learner: TeamLearner | None,
        params: Mapping[str, Any],
        run_state: Callable[[], RunState | None] | None = None,
        model: Sequence[str] = (),
    ) -> None:
        """Link the team's learner, its parameters and its run state, so save() writes them.

        ``model``: the model's class and its task's classes, as ``module:Name`` (the file's
        ``model``; :func:`seqq.persist.read_knowledge` refuses it to another model's).
        """
        self.learner = learner
        self.params = dict(params)
        self.run_state = run_state
        self.model = list(model)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the knowledge to ``path`` atomically (JSON; gzip when it ends in ``.gz``).

        See :func:`seqq.knowledge_file.save`.
        """
        return knowledge_file.save(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> SharedKnowledge:
        """Read a knowledge file; raises :class:`~seqq.knowledge_file.KnowledgeFileError` if bad.

        The whole file is validated (:func:`seqq.knowledge_file.read`) before anything is built.
        """
        return cls.from_contents(knowledge_file.read(path))

    @classmethod
    def from_contents(cls, contents: FileContents) -> SharedKnowledge:
        """The knowledge of a checked file: its R and K, and ``saved`` holding the rest."""
        knowledge = cls(contents.n_sectors, contents.target_ttl, contents.n_actions)
        rules = knowledge.rules
        rules.keys = list(contents.keys)
        rules.index = {key: rule for rule, key in enumerate(rules.keys)}
        rules.q = [list(row) for row in contents.q]
        rules.uses = list(contents.uses)
        knowledge.targets.targets = {
            t["prey"]: Target(t["prey"], t["x"], t["y"], t["moving"], t["seen_at"])
            for t in contents.targets
        }
        knowledge.saved = contents.saved
        return knowledge
