"""The team's learner: whose table a robot acts on and learns into, and when the team shares.

Four independent switches, held in :class:`LearnerSettings`, make up every algorithm:

``table``
    ``"private"``: each robot acts on, and learns into, its own table (independent learners).
    ``"shared"``: the team has one table, the rules repository R; every robot's eq. (11) update
    goes straight into it, so the next robot already acts on it (Tan 1993's shared policy).
    ``"team"``: each robot learns into its own table (eq. 11) and acts on the shared rules of R,
    whose values are the expertise-weighted mean of the robots' tables
    (:func:`seqq.sharing.team_weights`): "any robot will choose the same action to respond to
    the same state", and "the behavior weight vector will be refined on the basis of the
    weighted sum of teammate expertness".
``knowledge_base``
    A predator that senses nothing heads for a target of the shared knowledge base K instead of
    searching at random.
``wss``
    At the end of every ``share_every`` trials, weighted strategy sharing mixes the robots' own
    tables, ``Q_i <- sum_j W_ij Q_j`` (eqs. 13-15). Needs robots' own tables, so not
    ``table="shared"``.
``sequential``
    Robots sense, act and learn one at a time in a fixed order, each after the previous one has
    moved and learned (section 4.3). Otherwise every predator senses first, then each acts in
    order, then all learn: decisions are simultaneous, from the same snapshot.

:data:`ALGORITHMS` names the paper's two algorithms and the steps in between that the ablation
compares. A new variant is one more entry there.

:class:`TeamLearner` is the reference, in Python lists and dicts. A model's learner also
holds its state in arrays while the model steps (:meth:`TeamLearner.use_store`,
:mod:`seqq.learner_store`), where eqs. (3) and (11) run compiled with the same results; its
attributes read and write as before.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from itertools import chain
from typing import TYPE_CHECKING, Any

import numpy as np

from seqq.fpmath import ordered_sum
from seqq.knowledge import RulesRepository
from seqq.lazy import moved_names
from seqq.learning import epsilon_at, q_update, sample_action
from seqq.sharing import expertise as expertise_values
from seqq.sharing import team_weights, wss_mix

if TYPE_CHECKING:
    from seqq.learner_store import Store

__all__ = [
    "ALGORITHMS",
    "DictTables",
    "LearnerSettings",
    "TeamLearner",
    "check_epsilons",
    "settings_for",
]

TABLES = ("private", "shared", "team")


def _pulled_attribute(name: str, doc: str) -> property:
    """An attribute of the Python objects, brought up to date with the store when read."""

    def get(self: TeamLearner) -> Any:
        self._pulled()
        return getattr(self, name)

    def put(self: TeamLearner, value: Any) -> None:
        self._pulled()
        setattr(self, name, value)

    return property(get, put, doc=doc)


@dataclass(frozen=True)
class LearnerSettings:
    """How the team learns; the model builds it from its flat keyword parameters."""

    alpha: float = 0.3
    """Learning rate of eq. (11)."""
    gamma: float = 0.95
    """Discount factor of eq. (11)."""
    epsilon: float = 0.5
    """Exploration probability in the first trial."""
    epsilon_decay: float = 0.95
    """Factor applied to epsilon after every trial."""
    epsilon_min: float = 0.01
    """Epsilon never decays below this."""
    table: str = "team"
    """Whose table robots act on and learn into: private, shared or team."""
    knowledge_base: bool = True
    """Predators that sense nothing head for targets of the shared knowledge base K."""
    wss: bool = True
    """Weighted strategy sharing between the robots' own tables at the end of trials."""
    sequential: bool = True
    """Robots sense, act and learn one after another (True) or from one snapshot (False)."""
    share_every: int = 1
    """The sharing step runs at the end of every this many trials."""
    impressibility: float = 0.5
    """Share of its own table a robot gives up to learn from more expert robots."""
    expertise: str = "paper"
    """Expertise measure: paper (eq. 12), normal, absolute, positive or negative."""


#: The algorithms by name: the paper's two, and the ablation steps between them.
ALGORITHMS: dict[str, dict] = {
    "improved": dict(table="team", knowledge_base=True, wss=True, sequential=True),
    "conventional": dict(table="private", knowledge_base=False, wss=False, sequential=False),
    "shared_table": dict(table="shared", knowledge_base=False, wss=False, sequential=False),
    "shared_kb": dict(table="shared", knowledge_base=True, wss=False, sequential=False),
    "shared_kb_wss": dict(table="team", knowledge_base=True, wss=True, sequential=False),
}


def check_epsilons(values: dict[str, Any], default_min: float) -> None:
    """Refuse ``epsilon_min > epsilon`` in one line, naming the one that was set.

    Args:
        values: The checked parameters, defaults filled in (``epsilon``, ``epsilon_min``).
        default_min: ``epsilon_min``'s default: while it is there, ``epsilon`` is what was
            set too low, and the message names it.
    """
    epsilon, floor = values["epsilon"], values["epsilon_min"]
    if floor <= epsilon:
        return
    if floor == default_min:
        raise ValueError(
            f"epsilon must be in [epsilon_min={floor}, 1] (epsilon_min is at its default; "
            f"give a lower one too), actual value: {epsilon}"
        )
    raise ValueError(f"epsilon_min must be in [0, epsilon={epsilon}], actual value: {floor}")


def settings_for(algorithm: str, **values: float | int | str) -> LearnerSettings:
    """Build the settings of a named algorithm, with the numeric settings given.

    Args:
        algorithm: A key of :data:`ALGORITHMS`.
        **values: Any other :class:`LearnerSettings` field.

    Returns:
        The frozen settings.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(
            f"algorithm must be one of {', '.join(ALGORITHMS)}, actual value: {algorithm!r}"
        )
    fixed = sorted(set(values) & set(ALGORITHMS[algorithm]))
    if fixed:
        raise TypeError(
            f"{fixed[0]} is set by the algorithm {algorithm!r}; build LearnerSettings "
            "directly, or add an entry to ALGORITHMS, for another combination"
        )
    return replace(LearnerSettings(**values), **ALGORITHMS[algorithm])


class TeamLearner:
    """The tables of ``n`` robots and the learning steps on them.

    Args:
        settings: How the team learns.
        n: Number of learning robots (predators).
        rules: The shared rules repository R; it also numbers the states of private tables.

    Attributes:
        tables: Each robot's own table, ``{rule: [Q(s, a) for a]}``; states a robot never met
            cost nothing. Empty dicts under ``table="shared"``.
        omega: Weight of each robot's table in the shared rules (``table="team"``).
        epsilon: Exploration probability of the current trial.
    """

    def __init__(self, settings: LearnerSettings, n: int, rules: RulesRepository) -> None:
        self.settings = settings
        self.n = n
        self.rules = rules
        self.n_actions = rules.n_actions
        self.own = settings.table in ("private", "team")
        self._private = settings.table == "private"
        self._tables: list[dict[int, list[float]]] = [{} for _ in range(n)]
        self.omega = np.full(n, 1.0 / n) if n else np.zeros(0)
        self._omega = self.omega.tolist()
        self.reward_past = np.zeros(n)
        self._reward_now = [0.0] * n
        self.pos_past = np.zeros(n)
        self.neg_past = np.zeros(n)
        self._pos_now = [0.0] * n
        self._neg_now = [0.0] * n
        self._store: Store | None = None
        self._epsilon = epsilon_at(
            1, settings.epsilon, settings.epsilon_decay, settings.epsilon_min
        )

    # -- where the state is held ---------------------------------------------------------------
    def use_store(self) -> Store | None:
        """Hold the learning state in arrays while the model steps (:mod:`seqq.learner_store`).

        The tables, R's values and the sums read and write as before; only faster. Nothing
        changes when the dense tables would not fit (:meth:`~seqq.learner_store.Store.fits`).

        Returns:
            The store, or None when the state stays in the Python objects.
        """
        from seqq.learner_store import Store  # numba, only for a model that steps

        if self._store is None and Store.fits(self):
            self._store = self.rules._store = Store(self)
        return self._store

    def _pulled(self) -> None:
        """Bring the Python objects up to date with the store, if it is ahead."""
        store = self._store
        if store is not None and store.ahead:
            store.pull()

    tables = _pulled_attribute(
        "_tables",
        "Each robot's own table, ``{rule: [Q(s, a) for a]}`` (empty under ``table='shared'``).",
    )
    reward_now = _pulled_attribute("_reward_now", "Each robot's reward sum in this trial.")
    pos_now = _pulled_attribute("_pos_now", "Each robot's positive rewards in this trial.")
    neg_now = _pulled_attribute("_neg_now", "Each robot's negative rewards (as > 0), this trial.")

    @property
    def epsilon(self) -> float:
        """The exploration probability of the current trial."""
        return self._epsilon

    @epsilon.setter
    def epsilon(self, value: float) -> None:
        self._epsilon = value
        store = self._store
        if store is not None and store.ahead:
            store.set_epsilon(value)

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the Python objects (up to date), without the store; unpickling makes one."""
        self._pulled()
        state = self.__dict__.copy()
        state["_store"] = None
        state["_stored"] = self._store is not None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        stored = state.pop("_stored", False)
        self.__dict__.update(state)
        if stored:
            self.use_store()

    # -- acting ------------------------------------------------------------------------------
    def values(self, i: int, rule: int) -> list[float]:
        """The action values robot ``i`` acts on in state ``rule``."""
        self._pulled()
        if self._private:
            row = self._tables[i].get(rule)
            return row if row is not None else self.rules.q[0]
        return self.rules.q[rule]

    def choose(self, i: int, rule: int, u: float) -> int:
        """Step (3.4): robot ``i`` picks an action for ``rule`` with eq. (3), from ``u``."""
        store = self._store
        if store is not None:
            if not store.ahead:
                store.push()
            action = store.choose(store.floats, store.ints, i, rule, u)
            if action < 0:
                store.outside(i, rule)
            return action
        self.rules._uses[rule] += 1
        return sample_action(self.values(i, rule), self._epsilon, u)

    # -- learning ----------------------------------------------------------------------------
    def learn(self, i: int, rule: int, action: int, reward: float, next_rule: int) -> None:
        """Step (3.5): eq. (11) for robot ``i``'s transition ``(s, a, r, s')``.

        ``R_0`` is never learned: nothing sensed means random search (eq. 5). Its values stay
        0, so a transition into ``S_0`` bootstraps on ``V*(S_0) = 0``.
        """
        store = self._store
        if store is not None:
            if not store.ahead:
                store.push()
            if store.learn(store.floats, store.ints, i, rule, action, reward, next_rule):
                store.outside(i, rule, action, next_rule)
            return
        self._reward_now[i] += reward
        if reward > 0.0:
            self._pos_now[i] += reward
        elif reward < 0.0:
            self._neg_now[i] -= reward
        if rule == 0:
            return
        s = self.settings
        q = self.rules._q
        if not self.own:
            row = q[rule]
            row[action] = q_update(row[action], reward, max(q[next_rule]), s.alpha, s.gamma)
            return
        table = self._tables[i]
        row = table.get(rule)
        if row is None:
            row = table[rule] = [0.0] * self.n_actions
        nxt = table.get(next_rule)
        next_max = max(nxt) if nxt is not None else 0.0
        old = row[action]
        row[action] = new = q_update(old, reward, next_max, s.alpha, s.gamma)
        if s.table == "team":
            q[rule][action] += self._omega[i] * (new - old)

    # -- between trials ----------------------------------------------------------------------
    def expertise(self, trial: int) -> np.ndarray:
        """Eq. (12) for every robot during ``trial``."""
        return self._expertise(trial, *self._sums())

    def _sums(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The trial's reward sums ``(all, positive, negative)``, from wherever they are held."""
        store = self._store
        if store is not None and store.ahead:
            return store.sums[:, 0].copy(), store.sums[:, 1].copy(), store.sums[:, 2].copy()
        return np.asarray(self._reward_now), np.asarray(self._pos_now), np.asarray(self._neg_now)

    def _expertise(
        self, trial: int, now: np.ndarray, pos: np.ndarray, neg: np.ndarray
    ) -> np.ndarray:
        return expertise_values(
            self.reward_past,
            now,
            trial,
            self.settings.expertise,
            past_pos=self.pos_past,
            past_neg=self.neg_past,
            current_pos=pos,
            current_neg=neg,
        )

    def end_trial(self, trial: int, tables: DictTables | None = None) -> None:
        """After ``trial`` (1-based): share on schedule, refresh team weights, decay epsilon.

        Args:
            trial: The trial that ended.
            tables: Where the robots' own tables and the rules' values are read and written;
                by default :attr:`tables` and R (:class:`DictTables`), or the store's arrays
                while it is ahead (:class:`~seqq.learner_store.StoreTables`).
                ``engine="fast"`` passes its arrays (:class:`models.pursuit.fast.ArrayTables`).
        """
        s = self.settings
        store = self._store if self._store is not None and self._store.ahead else None
        now, pos, neg = self._sums()
        if self.own and self.n:
            e = self._expertise(trial, now, pos, neg)
            mix = s.wss and trial % s.share_every == 0
            if s.table == "team":
                self.omega = team_weights(e)
                self._omega = self.omega.tolist()
                if store is not None:
                    store.omega[:] = self.omega
            if mix or s.table == "team":
                if tables is None:
                    tables = DictTables(self) if store is None else store.tables()
                self._share(e, mix, tables)
        self.reward_past += now
        self.pos_past += pos
        self.neg_past += neg
        if store is not None:
            store.sums[:] = 0.0
        else:
            self._reward_now = [0.0] * self.n
            self._pos_now = [0.0] * self.n
            self._neg_now = [0.0] * self.n
        self.epsilon = epsilon_at(trial + 1, s.epsilon, s.epsilon_decay, s.epsilon_min)

    def _share(self, e: np.ndarray, mix: bool, tables: DictTables) -> None:
        """Eqs. (13)-(15) when ``mix``, then (``table="team"``) ``Q_R = sum_j omega_j Q_j``.

        The sharing step mixes every rule any robot has with :func:`~seqq.sharing.wss_mix`,
        a block of rules at a time (:data:`SHARE_BLOCK`); it works column by column, so this
        is the same, bit for bit, as mixing each rule's table on its own, and its memory stays
        bounded however large the team. A robot gets a mixed row when it had the rule or the
        row is not all zeros. The shared rules' values are then recomputed exactly from the
        tables as they are after the mixing.
        """
        team = self.settings.table == "team"
        n_rules = tables.n_rules
        size = max(1, SHARE_BLOCK // max(1, self.n * self.n_actions))
        done = set()
        rules = tables.known() if mix else list(range(1, n_rules))
        for block, stack, has in tables.blocks(rules, size):
            if mix:
                mixed = wss_mix(stack.reshape(self.n, -1), e, self.settings.impressibility)
                mixed = mixed.reshape(stack.shape)
                gets = _any_nonzero(mixed, has)
                tables.put(block, mixed, gets)
                stack = np.where(gets[:, :, None], mixed, 0.0)
            if team:
                values = ordered_sum(self.omega[:, None, None] * stack)
                at = np.asarray(block, dtype=np.int64)
                shared = (at > 0) & (at < n_rules)
                keys = at[shared].tolist()
                tables.set_values(keys, values[shared])
                done.update(keys)
        if team:  # the rules no robot has: sum_j omega_j * 0
            nobody = [rule for rule in range(1, n_rules) if rule not in done]
            tables.set_values(nobody, np.zeros((len(nobody), self.n_actions)))


#: How many floats the sharing step of :meth:`TeamLearner.end_trial` stacks at once.
SHARE_BLOCK = 1 << 21


def _any_nonzero(mixed: np.ndarray, has: np.ndarray) -> np.ndarray:
    """``has | (mixed != 0).any(axis=2)``; action by action when there are few actions.

    numpy's reduction over a short last axis costs about 30 ns an entry (24 robots, 255 rules
    and 8 actions: 0.19 ms, against 0.03 action by action).
    """
    nonzero = mixed != 0.0
    if mixed.shape[2] > 16:
        return has | nonzero.any(axis=2)
    gets = has.copy()
    for k in range(mixed.shape[2]):
        gets |= nonzero[:, :, k]
    return gets


class DictTables:
    """The robots' own tables and R's values, as :meth:`TeamLearner.end_trial` reaches them.

    This one is the learner's own :attr:`TeamLearner.tables` and its rules repository. Another
    store (``engine="fast"``'s arrays) gives the same interface: :attr:`n_rules`,
    :meth:`known`, :meth:`blocks`, :meth:`put` and :meth:`set_values`.
    """

    def __init__(self, learner: TeamLearner) -> None:
        self.learner = learner
        #: Rules in R, ``R_0`` included.
        self.n_rules = len(learner.rules)

    def known(self) -> list[int]:
        """Every rule some robot has, in increasing order."""
        return sorted({rule for t in self.learner.tables for rule in t})

    def blocks(
        self, rules: list[int], size: int
    ) -> Iterator[tuple[list[int], np.ndarray, np.ndarray]]:
        """``(block, stack, has)`` for each ``size`` rules of ``rules`` in turn.

        ``stack[i, k]`` is robot i's row of rule ``block[k]`` (zeros if it has none) and
        ``has[i, k]`` whether it has one; shapes (n, len(block), actions) and (n, len(block)).
        One pass over the tables, however many blocks.
        """
        learner = self.learner
        n_actions = learner.n_actions
        tables = learner.tables
        top = max([*rules, *(max(t) for t in tables if t)], default=0) + 1
        position = np.full(top, -1, dtype=np.int64)  # rule -> its place in rules, or -1
        position[rules] = np.arange(len(rules))
        robots, places, values = [], [], []
        for i, table in enumerate(tables):
            if not table:
                continue
            at = position[np.fromiter(table.keys(), np.int64, len(table))]
            rows = np.fromiter(
                chain.from_iterable(table.values()), float, len(table) * n_actions
            ).reshape(len(table), n_actions)
            keep = at >= 0
            robots.append(np.full(int(keep.sum()), i))
            places.append(at[keep])
            values.append(rows[keep])
        if robots:
            robot, place, value = (np.concatenate(a) for a in (robots, places, values))
        for start in range(0, len(rules), size):
            block = rules[start : start + size]
            stack = np.zeros((learner.n, len(block), n_actions))
            has = np.zeros((learner.n, len(block)), dtype=bool)
            if robots:
                sel = (place >= start) & (place < start + size)
                stack[robot[sel], place[sel] - start] = value[sel]
                has[robot[sel], place[sel] - start] = True
            yield block, stack, has

    def put(self, block: list[int], mixed: np.ndarray, gets: np.ndarray) -> None:
        """Robot i's row of rule ``block[k]`` becomes ``mixed[i, k]`` where ``gets[i, k]``."""
        tables = self.learner.tables
        keys = np.asarray(block)
        for i in np.flatnonzero(gets.any(axis=1)).tolist():
            ks = np.flatnonzero(gets[i])  # in block order, as a new rule joins a table
            tables[i].update(zip(keys[ks].tolist(), mixed[i, ks].tolist(), strict=True))

    def set_values(self, rules: list[int], values: np.ndarray) -> None:
        """The shared rules' action values in R: row ``k`` of ``values`` for ``rules[k]``."""
        q = self.learner.rules.q
        for rule, row in zip(rules, values.tolist(), strict=True):
            q[rule] = row


#: Names that moved to the report layer (report content, not the learners'), for one release.
_MOVED = {
    "LABELS": "seqq.experiments.labels.LABELS",
    "ABLATION": "seqq.experiments.labels.ABLATION",
}
__getattr__ = moved_names(__name__, _MOVED)
