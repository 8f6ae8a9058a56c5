"""The team's learning state in two arrays, and eqs. (3) and (11) compiled over them.

:class:`~seqq.learners.TeamLearner` keeps its tables and R's values in Python lists and dicts,
which every reader of the learning state understands (knowledge files, the app's inspector,
the reports). A robot's step reads and writes a few of those values, and in Python that costs
more than most tasks' own step. So, while a model runs, the learner holds its state in a
:class:`Store` instead: R's values and uses, every robot's own table (dense, one row per robot
and rule of R, with the order in which the robot met its rules), the expertise sums of the
trial, the team weights and the settings, in one float array and one int array. Two compiled
functions do a robot's choice (:func:`choose`, eq. 3) and its update (:func:`learn`, eq. 11
and the team table's), float operation for float operation what :mod:`seqq.learning` and
:class:`~seqq.learners.TeamLearner` do in Python, so the results are the same bits.

The Python objects and the arrays take turns (:attr:`Store.ahead`): the model's step pushes the
objects into the arrays when they are behind, and reading an object (``learner.tables``,
``rules.q``, ``rules.uses``, the sums of the trial) pulls the arrays back into it first, after
which the objects are what counts until the next step. So a reader always sees the newest
values, and a change made through the objects reaches the next step. A reference kept across
a step is a snapshot: read the attribute again after stepping.

A call goes to the compiled function's entry point for its one signature, which takes the two
arrays and three to five numbers for about a fifth of what numba's dispatcher costs.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

import numba
import numpy as np

if TYPE_CHECKING:
    from seqq.learners import TeamLearner

__all__ = ["MAX_BYTES", "Store", "StoreTables", "choose", "learn", "outside", "sample_action"]

#: Whose table a robot acts on and learns into (:data:`seqq.learners.TABLES`), as stored.
SHARED, PRIVATE, TEAM = 0, 1, 2
_MODES = {"shared": SHARED, "private": PRIVATE, "team": TEAM}
#: The int array's header: rules of room, actions, robots, mode, next stamp.
H_CAP, H_ACTIONS, H_ROBOTS, H_MODE, H_STAMP = range(5)
#: The float array's header: alpha, gamma, epsilon.
F_ALPHA, F_GAMMA, F_EPSILON = range(3)
HEADER = 8
#: A team whose dense tables would need more than this many bytes keeps the Python objects.
MAX_BYTES = 512 * 2**20

#: Without reference counting, as the pursuit kernel's (``models.pursuit.kernel._jit``): the
#: arrays belong to the caller for the call, and nothing here allocates.
_jit = numba.njit(cache=True, nogil=True, _nrt=False)
#: The same, holding the GIL, for the two functions a robot's Python step calls: releasing
#: and taking it back cost a quarter of such a call (85 of 350 ns), and the step holds it.
_step_jit = numba.njit(cache=True, _nrt=False)


@_jit
def sample_action(q: np.ndarray, epsilon: float, u: float) -> int:
    """:func:`seqq.learning.sample_action`, compiled: the same action from the same ``u``."""
    n = q.size
    if u < epsilon and epsilon / n > 0.0:
        return min(int(u / epsilon * n), n - 1)
    best = q[0]
    for k in range(1, n):
        if q[k] > best:
            best = q[k]
    count = 0
    first = -1
    for k in range(n):
        if q[k] == best:
            if count == 0:
                first = k
            count += 1
    if count == 1:
        return first
    v = (u - epsilon) / (1.0 - epsilon)
    pick = min(int(v * count), count - 1)
    for k in range(n):
        if q[k] == best:
            if pick == 0:
                return k
            pick -= 1
    return first


@_jit
def _offsets(ints: np.ndarray) -> tuple[int, int, int, int, int, int, int]:
    """``(cap, actions, robots, sums, omega, q, own)``: the float array's parts."""
    cap = ints[H_CAP]
    actions = ints[H_ACTIONS]
    n = ints[H_ROBOTS]
    sums = HEADER
    omega = sums + 3 * n
    q = omega + n
    own = q + cap * actions
    return cap, actions, n, sums, omega, q, own


@_step_jit
def choose(floats: np.ndarray, ints: np.ndarray, i: int, rule: int, u: float) -> int:
    """:meth:`seqq.learners.TeamLearner.choose` on the arrays: uses, then eq. (3).

    -1 (nothing touched) for a robot or rule outside the arrays.
    """
    cap, actions, n, _, _, q, own = _offsets(ints)
    if not (0 <= i < n and 0 <= rule < cap):
        return -1
    ints[HEADER + rule] += 1
    base = q + rule * actions
    if ints[H_MODE] == PRIVATE:  # the robot's row, or R_0's values (all zeros)
        base = own + (i * cap + rule) * actions if ints[HEADER + cap + i * cap + rule] >= 0 else q
    return sample_action(floats[base : base + actions], floats[F_EPSILON], u)


@_jit
def _row_max(floats: np.ndarray, base: int, actions: int) -> float:
    best = floats[base]
    for k in range(base + 1, base + actions):
        if floats[k] > best:
            best = floats[k]
    return best


@_step_jit
def learn(
    floats: np.ndarray, ints: np.ndarray, i: int, rule: int, action: int, reward: float, nxt: int
) -> int:
    """:meth:`seqq.learners.TeamLearner.learn` on the arrays: the sums, then eq. (11).

    0; or 1 (nothing touched) for a robot, rule or action outside the arrays.
    """
    cap, actions, n, sums, omega, q, own = _offsets(ints)
    if not (0 <= i < n and 0 <= rule < cap and 0 <= nxt < cap and 0 <= action < actions):
        return 1
    at = sums + 3 * i
    floats[at] += reward
    if reward > 0.0:
        floats[at + 1] += reward
    elif reward < 0.0:
        floats[at + 2] -= reward
    if rule == 0:
        return 0
    alpha = floats[F_ALPHA]
    gamma = floats[F_GAMMA]
    mode = ints[H_MODE]
    if mode == SHARED:
        k = q + rule * actions + action
        next_max = _row_max(floats, q + nxt * actions, actions)
        floats[k] = (1.0 - alpha) * floats[k] + alpha * (reward + gamma * next_max)
        return 0
    stamps = HEADER + cap + i * cap
    row = own + (i * cap + rule) * actions
    if ints[stamps + rule] < 0:  # the robot's first value of this rule: a new row
        ints[stamps + rule] = ints[H_STAMP]
        ints[H_STAMP] += 1
        for k in range(row, row + actions):
            floats[k] = 0.0
    next_max = 0.0
    if ints[stamps + nxt] >= 0:
        next_max = _row_max(floats, own + (i * cap + nxt) * actions, actions)
    old = floats[row + action]
    new = (1.0 - alpha) * old + alpha * (reward + gamma * next_max)
    floats[row + action] = new
    if mode == TEAM:
        floats[q + rule * actions + action] += floats[omega + i] * (new - old)
    return 0


def outside(learner: TeamLearner, i: Any, rule: Any, action: Any = 0, next_rule: Any = 0) -> None:
    """Raise the one-line error of a step the learner cannot take (nothing was changed)."""
    for name, value, high in (
        ("robot", i, learner.n),
        ("rule", rule, len(learner.rules.keys)),
        ("action", action, learner.n_actions),
        ("next rule", next_rule, len(learner.rules.keys)),
    ):
        integer = isinstance(value, int | np.integer) and not isinstance(value, bool)
        if not integer or not 0 <= value < high:
            raise (ValueError if integer else TypeError)(
                f"the learner's {name} must be an integer in [0, {high - 1}], actual value: "
                f"{value!r} (a robot's rule or action changed during its step?)"
            )
    raise AssertionError("outside() found nothing outside")  # pragma: no cover


def _entry(function: Any, *example: Any) -> Callable[..., Any]:
    """The compiled entry point of ``function`` for the types of ``example`` (compiling it).

    numba's dispatcher types and unboxes every argument on each call; the entry point of the
    one signature skips that. Where numba does not expose it, the dispatcher itself.
    """
    function(*example)
    try:
        return function.overloads[function.signatures[0]].entry_point
    except (AttributeError, IndexError, KeyError):  # pragma: no cover - numba's internals
        return function


class Store:
    """The learning state of a :class:`~seqq.learners.TeamLearner` in arrays (see the module).

    Args:
        learner: The learner whose state it holds; its rules repository points here too.

    Attributes:
        ahead: True while the arrays are newer than the Python objects.
        floats: Header, the trial's sums (3 per robot), the team weights, R's values
            (``cap`` rows) and the robots' own rows (``robots * cap`` rows).
        ints: Header, R's uses (``cap``) and each robot's stamp per rule (``-1``: no row;
            else the order in which it got the row).
        choose: ``choose(floats, ints, i, rule, u)``, compiled (:func:`choose`): the action,
            or -1 for arguments outside the arrays (then :func:`outside` says which).
        learn: ``learn(floats, ints, i, rule, action, reward, next_rule)`` (:func:`learn`):
            0, or 1 for arguments outside the arrays.
    """

    def __init__(self, learner: TeamLearner) -> None:
        self.learner = learner
        self.rules = learner.rules
        self.n = learner.n
        self.n_actions = learner.n_actions
        self.ahead = False
        self.floats = np.zeros(HEADER)
        self.ints = np.zeros(HEADER, dtype=np.int64)
        self.choose, self.learn = _entry_points()

    @staticmethod
    def fits(learner: TeamLearner) -> bool:
        """Whether the dense tables of every rule R can hold stay within :data:`MAX_BYTES`."""
        rows = (learner.n + 1) * learner.rules.max_rules
        return rows * learner.n_actions * 8 <= MAX_BYTES

    # -- the layout --------------------------------------------------------------------------
    def _allocate(self, cap: int) -> None:
        n, actions = self.n, self.n_actions
        self.cap = cap
        floats = np.zeros(HEADER + 4 * n + (1 + n) * cap * actions)
        ints = np.zeros(HEADER + cap + n * cap, dtype=np.int64)
        ints[HEADER + cap :] = -1
        ints[H_CAP], ints[H_ACTIONS], ints[H_ROBOTS] = cap, actions, n
        self.floats, self.ints = floats, ints
        self._views()

    def _views(self) -> None:
        """Numpy views of the parts, for the Python side."""
        n, actions, cap = self.n, self.n_actions, self.cap
        floats, ints = self.floats, self.ints
        self.sums = floats[HEADER : HEADER + 3 * n].reshape(n, 3)
        self.omega = floats[HEADER + 3 * n : HEADER + 4 * n]
        start = HEADER + 4 * n
        self.q = floats[start : start + cap * actions].reshape(cap, actions)
        self.own = floats[start + cap * actions :].reshape(n, cap, actions)
        self.uses = ints[HEADER : HEADER + cap]
        self.stamps = ints[HEADER + cap :].reshape(n, cap)

    def _grow(self, rules: int) -> None:
        """Room for ``rules`` rules, doubling; the parts copied over."""
        cap = self.cap
        while cap < rules:
            cap *= 2
        cap = min(cap, max(rules, self.rules.max_rules))
        old = self.floats, self.ints, self.sums, self.omega, self.q, self.own, self.uses
        stamps, next_stamp = self.stamps, self.ints[H_STAMP]
        self._allocate(cap)
        floats, ints, sums, omega, q, own, uses = old
        self.floats[:HEADER] = floats[:HEADER]
        self.ints[H_MODE], self.ints[H_STAMP] = ints[H_MODE], next_stamp
        self.sums[:] = sums
        self.omega[:] = omega
        used = q.shape[0]
        self.q[:used] = q
        self.own[:, :used] = own
        self.uses[:used] = uses
        self.stamps[:, :used] = stamps

    def add_rule(self, rule: int) -> None:
        """R got rule ``rule`` (its values 0, unused) while the arrays are ahead."""
        if rule >= self.cap:
            self._grow(rule + 1)

    # -- Python objects <-> arrays -------------------------------------------------------------
    def push(self) -> None:
        """The Python objects into the arrays; from now on the arrays are ahead."""
        learner, rules = self.learner, self.rules
        count = len(rules.keys)
        cap = 64
        while cap < count:
            cap *= 2
        self._allocate(cap)
        s = learner.settings
        self.floats[F_ALPHA] = s.alpha
        self.floats[F_GAMMA] = s.gamma
        self.floats[F_EPSILON] = learner.epsilon
        self.ints[H_MODE] = _MODES[s.table]
        q, uses = rules._q, rules._uses
        if count:
            self.q[:count] = q
            self.uses[:count] = uses
        stamp = 0
        for i, table in enumerate(learner._tables):
            if table:
                keys = np.fromiter(table.keys(), np.int64, len(table))
                self.own[i, keys] = list(table.values())
                self.stamps[i, keys] = np.arange(stamp, stamp + len(keys))
                stamp += len(keys)
        self.ints[H_STAMP] = stamp
        if self.n:
            self.sums[:, 0] = learner._reward_now
            self.sums[:, 1] = learner._pos_now
            self.sums[:, 2] = learner._neg_now
            self.omega[:] = learner._omega
        self.ahead = True

    def pull(self) -> None:
        """The arrays into the Python objects, which count from now on."""
        self.ahead = False
        learner, rules = self.learner, self.rules
        count = len(rules.keys)
        rules._q = self.q[:count].tolist()
        rules._uses = self.uses[:count].tolist()
        if learner.own:
            tables: list[dict[int, list[float]]] = []
            for i in range(self.n):
                stamps = self.stamps[i, :count]
                met = np.flatnonzero(stamps >= 0)
                met = met[np.argsort(stamps[met], kind="stable")]
                rows = self.own[i, met].tolist()
                tables.append(dict(zip(met.tolist(), rows, strict=True)))
            learner._tables = tables
        learner._reward_now = self.sums[:, 0].tolist()
        learner._pos_now = self.sums[:, 1].tolist()
        learner._neg_now = self.sums[:, 2].tolist()

    def set_epsilon(self, value: float) -> None:
        """The exploration probability the compiled choice uses."""
        self.floats[F_EPSILON] = value

    def outside(self, i: Any, rule: Any, action: Any = 0, next_rule: Any = 0) -> None:
        """:func:`outside` for this store's learner."""
        outside(self.learner, i, rule, action, next_rule)

    def tables(self) -> StoreTables:
        """The arrays as the sharing step reaches them (:class:`StoreTables`)."""
        return StoreTables(self)

    # -- what the learner reads and writes between trials, on the arrays ----------------------
    def weights_rows(self, rule: int) -> list[list[float]]:
        """Each robot's row of ``rule``, robot by robot, for the robots that have one."""
        met = np.flatnonzero(self.stamps[:, rule] >= 0)
        return self.own[met, rule].tolist()

    def __getstate__(self) -> dict[str, Any]:
        raise TypeError("a Store is not pickled: its learner pulls it and leaves it out")


def _entry_points() -> tuple[Callable[..., int], Callable[..., None]]:
    """The entry points of :func:`choose` and :func:`learn`, compiled once per process."""
    global _ENTRIES
    if _ENTRIES is None:
        floats = np.zeros(HEADER + 4 + 2 * 64)
        ints = np.zeros(HEADER + 2 * 64, dtype=np.int64)
        ints[H_CAP], ints[H_ACTIONS], ints[H_ROBOTS] = 64, 1, 1
        ints[HEADER + 64 :] = -1
        _ENTRIES = (
            _entry(choose, floats, ints, 0, 0, 0.5),
            _entry(learn, floats, ints, 0, 0, 0, 0.0, 0),
        )
    return _ENTRIES


_ENTRIES: tuple[Callable[..., int], Callable[..., None]] | None = None


def _columns(block: list[int]) -> slice | np.ndarray:
    """Rules ``block`` as an index of the arrays: a slice for a run of consecutive rules."""
    at = np.asarray(block, dtype=np.int64)
    if at.size and at[-1] - at[0] + 1 == at.size and bool((np.diff(at) == 1).all()):
        return slice(int(at[0]), int(at[-1]) + 1)
    return at


class StoreTables:
    """The robots' own tables and R's values in a :class:`Store`, for the sharing step.

    The interface of :class:`seqq.learners.DictTables`; a new row joins a robot's table
    after its others, rule by rule in a block's order, as a dict's would.
    """

    def __init__(self, store: Store) -> None:
        self.store = store
        self.n_rules = len(store.rules.keys)

    def known(self) -> list[int]:
        """:meth:`seqq.learners.DictTables.known`."""
        return np.flatnonzero((self.store.stamps[:, : self.n_rules] >= 0).any(axis=0)).tolist()

    def blocks(
        self, rules: list[int], size: int
    ) -> Iterator[tuple[list[int], np.ndarray, np.ndarray]]:
        """:meth:`seqq.learners.DictTables.blocks`: a robot without a row has zeros there."""
        store = self.store
        for start in range(0, len(rules), size):
            block = rules[start : start + size]
            at = _columns(block)
            yield block, store.own[:, at].copy(), store.stamps[:, at] >= 0

    def put(self, block: list[int], mixed: np.ndarray, gets: np.ndarray) -> None:
        """:meth:`seqq.learners.DictTables.put`."""
        store = self.store
        at = _columns(block)
        rows = store.own[:, at]  # a view of a run of rules, which the writes reach directly
        np.copyto(rows, mixed, where=gets[:, :, None])
        stamps = store.stamps[:, at]
        new = gets & (stamps < 0)
        stamp = int(store.ints[H_STAMP])
        for i in np.flatnonzero(new.any(axis=1)).tolist():
            ks = np.flatnonzero(new[i])
            stamps[i, ks] = np.arange(stamp, stamp + ks.size)
            stamp += ks.size
        if not isinstance(at, slice):
            store.own[:, at] = rows
            store.stamps[:, at] = stamps
        store.ints[H_STAMP] = stamp

    def set_values(self, rules: list[int], values: np.ndarray) -> None:
        """:meth:`seqq.learners.DictTables.set_values`."""
        self.store.q[_columns(rules)] = values
