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
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from seqq.knowledge import RulesRepository
from seqq.learning import epsilon_at, q_update, sample_action
from seqq.sharing import expertise as expertise_values
from seqq.sharing import team_weights, wss_mix

__all__ = ["ALGORITHMS", "LearnerSettings", "TeamLearner", "settings_for"]

TABLES = ("private", "shared", "team")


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
        self.tables: list[dict[int, list[float]]] = [{} for _ in range(n)]
        self.omega = np.full(n, 1.0 / n) if n else np.zeros(0)
        self._omega = self.omega.tolist()
        self.reward_past = np.zeros(n)
        self.reward_now = [0.0] * n
        self.pos_past = np.zeros(n)
        self.neg_past = np.zeros(n)
        self.pos_now = [0.0] * n
        self.neg_now = [0.0] * n
        self.epsilon = epsilon_at(
            1, settings.epsilon, settings.epsilon_decay, settings.epsilon_min
        )

    # -- acting ------------------------------------------------------------------------------
    def values(self, i: int, rule: int) -> list[float]:
        """The action values robot ``i`` acts on in state ``rule``."""
        if self.settings.table == "private":
            row = self.tables[i].get(rule)
            return row if row is not None else self.rules.q[0]
        return self.rules.q[rule]

    def choose(self, i: int, rule: int, u: float) -> int:
        """Step (3.4): robot ``i`` picks an action for ``rule`` with eq. (3), from ``u``."""
        self.rules.uses[rule] += 1
        return sample_action(self.values(i, rule), self.epsilon, u)

    # -- learning ----------------------------------------------------------------------------
    def learn(self, i: int, rule: int, action: int, reward: float, next_rule: int) -> None:
        """Step (3.5): eq. (11) for robot ``i``'s transition ``(s, a, r, s')``.

        ``R_0`` is never learned: nothing sensed means random search (eq. 5). Its values stay
        0, so a transition into ``S_0`` bootstraps on ``V*(S_0) = 0``.
        """
        self.reward_now[i] += reward
        if reward > 0.0:
            self.pos_now[i] += reward
        elif reward < 0.0:
            self.neg_now[i] -= reward
        if rule == 0:
            return
        s = self.settings
        if not self.own:
            row = self.rules.q[rule]
            row[action] = q_update(
                row[action], reward, max(self.rules.q[next_rule]), s.alpha, s.gamma
            )
            return
        table = self.tables[i]
        row = table.get(rule)
        if row is None:
            row = table[rule] = [0.0] * self.n_actions
        nxt = table.get(next_rule)
        next_max = max(nxt) if nxt is not None else 0.0
        old = row[action]
        row[action] = new = q_update(old, reward, next_max, s.alpha, s.gamma)
        if s.table == "team":
            self.rules.q[rule][action] += self._omega[i] * (new - old)

    # -- between trials ----------------------------------------------------------------------
    def expertise(self, trial: int) -> np.ndarray:
        """Eq. (12) for every robot during ``trial``."""
        return expertise_values(
            self.reward_past,
            np.asarray(self.reward_now),
            trial,
            self.settings.expertise,
            past_pos=self.pos_past,
            past_neg=self.neg_past,
            current_pos=np.asarray(self.pos_now),
            current_neg=np.asarray(self.neg_now),
        )

    def end_trial(self, trial: int) -> None:
        """After ``trial`` (1-based): share on schedule, refresh team weights, decay epsilon."""
        s = self.settings
        if self.own and self.n:
            e = self.expertise(trial)
            shared = None
            if s.wss and trial % s.share_every == 0:
                shared = self._share(e)
            if s.table == "team":
                self.omega = team_weights(e)
                self._omega = self.omega.tolist()
                self._refresh_team(shared)
        self.reward_past += np.asarray(self.reward_now)
        self.pos_past += np.asarray(self.pos_now)
        self.neg_past += np.asarray(self.neg_now)
        self.reward_now = [0.0] * self.n
        self.pos_now = [0.0] * self.n
        self.neg_now = [0.0] * self.n
        self.epsilon = epsilon_at(trial + 1, s.epsilon, s.epsilon_decay, s.epsilon_min)

    def _stack(self, rules: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """Every robot's row of each of ``rules``: ``(stack, has)``, shapes (n, R, N), (n, R).

        A robot without the rule has zeros there. One pass over the tables, however many
        rules there are.
        """
        column = {rule: k for k, rule in enumerate(rules)}
        stack = np.zeros((self.n, len(rules), self.n_actions))
        has = np.zeros((self.n, len(rules)), dtype=bool)
        for i, table in enumerate(self.tables):
            for rule, row in table.items():
                k = column.get(rule)
                if k is not None:
                    stack[i, k] = row
                    has[i, k] = True
        return stack, has

    def _share(self, e: np.ndarray) -> tuple[list[int], np.ndarray] | None:
        """Eqs. (13)-(15): the WSS sharing step over every rule any robot has.

        One :func:`~seqq.sharing.wss_mix` over all rules at once; it works column by column,
        so this is the same, bit for bit, as mixing each rule's table on its own.

        Returns:
            The rules mixed and the tables' rows of them afterwards, as :meth:`_stack` would
            give them (None when no robot has a rule).
        """
        known = sorted({rule for t in self.tables for rule in t})
        if not known:
            return None
        stack, has = self._stack(known)
        shape = stack.shape
        mixed = wss_mix(stack.reshape(self.n, -1), e, self.settings.impressibility)
        mixed = mixed.reshape(shape)
        gets = has | np.any(mixed != 0.0, axis=2)
        rows = mixed.tolist()
        for k, rule in enumerate(known):
            for i in np.flatnonzero(gets[:, k]).tolist():
                self.tables[i][rule] = rows[i][k]
        return known, np.where(gets[:, :, None], mixed, 0.0)

    def _refresh_team(self, shared: tuple[list[int], np.ndarray] | None = None) -> None:
        """Recompute the shared rules' values exactly, ``Q_R = sum_j omega_j Q_j``.

        ``shared`` is what :meth:`_share` returned, when it ran just before: the tables' rows
        of the rules it mixed, so they need not be gathered again.
        """
        rules = list(range(1, len(self.rules)))
        if not rules:
            return
        if shared is None:
            stack, _ = self._stack(rules)
            column = {rule: k for k, rule in enumerate(rules)}
        else:
            known, stack = shared
            column = {rule: k for k, rule in enumerate(known)}
        zeros = np.zeros((self.n, self.n_actions))
        for rule in rules:
            k = column.get(rule)
            rows = zeros if k is None else np.ascontiguousarray(stack[:, k])
            self.rules.q[rule] = (self.omega @ rows).tolist()
