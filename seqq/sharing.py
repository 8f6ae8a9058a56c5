"""Expertise (eq. 12) and weighted strategy sharing (eqs. 13-15), in their standard form.

The paper borrows weighted strategy sharing (WSS) from Ahmadabadi and Asadpour, "Expertness based
cooperative Q-learning" (IEEE Trans. SMC-B 32(1), 2002). There, each robot learns on its own
with eq. (11) at every step, and from time to time a *sharing step* replaces every robot's table
by a weighted mean of the team's tables, ``Q_i <- sum_j W_ij Q_j``. Read literally, eqs. (14)-(15)
would replace eq. (11) and so learn nothing from rewards; they are read as that sharing step
(algorithm.md gap 4).

Eq. (13) as printed, ``W_ij = (e_j - e_i) / sum_k e_k`` for ``e_j > e_i``, gives rows that do not
sum to 1 and divides by zero or by a negative sum when the expertise values are not all positive.
The "learning from experts" form of the 2002 paper is used instead::

    W_ij = a (e_j - e_i) / sum_{k: e_k > e_i} (e_k - e_i)   if e_j > e_i
    W_ii = 1 - a                                              if some e_k > e_i
    W_ii = 1                                                  if no robot is more expert

so a robot takes weight only from more expert robots, in proportion to the difference; the most
expert robot keeps its own table; every row sums to 1; and it is defined for negative and for
equal expertise. ``a`` is the impressibility (default 0.5).
"""

from __future__ import annotations

import numpy as np

from seqq.fpmath import ordered_sum

__all__ = [
    "EXPERTISE_MEASURES",
    "expertise",
    "team_weights",
    "wss_mix",
    "wss_weights",
]

#: The expertise measures: the paper's eq. (12), and the four of Ahmadabadi and Asadpour.
EXPERTISE_MEASURES = ("paper", "normal", "absolute", "positive", "negative")


def expertise(
    past: np.ndarray,
    current: np.ndarray,
    trial: int,
    measure: str = "paper",
    *,
    past_pos: np.ndarray | None = None,
    past_neg: np.ndarray | None = None,
    current_pos: np.ndarray | None = None,
    current_neg: np.ndarray | None = None,
) -> np.ndarray:
    """Eq. (12): each robot's expertise from its rewards.

    ``r_i(t)`` is read as robot i's total reward in trial t, and ``T_n`` as the number of the
    current trial. With ``measure="paper"``::

        e_i = sum_{t < T_n} r_i(t) + r_i(T_n)           if r_i(T_n) >= 0
        e_i = sum_{t < T_n} r_i(t) + r_i(T_n) / T_n     if r_i(T_n) < 0

    The paper prints ``+ |r_i(T_n)| / T_n`` for the second case, which would turn a punishment
    into a reward; its text says "the weight of punishments will decrease with the learning
    time", so the punishment keeps its sign and is divided by ``T_n``.

    The other measures, of Ahmadabadi and Asadpour (2002): ``"normal"`` is the plain sum of
    rewards, ``"absolute"`` the sum of their absolute values, ``"positive"`` the sum of the
    rewards above 0, ``"negative"`` the sum of the absolute punishments. They need the
    per-sign sums.

    Args:
        past: Sum of each robot's rewards over the finished trials, shape (n,).
        current: Each robot's reward in the current trial so far, shape (n,).
        trial: ``T_n``, the current trial, >= 1.
        measure: One of :data:`EXPERTISE_MEASURES`.
        past_pos: Sum of the positive rewards over the finished trials (for the
            sign-based measures).
        past_neg: Sum of the absolute punishments over the finished trials.
        current_pos: Positive rewards in the current trial.
        current_neg: Absolute punishments in the current trial.

    Returns:
        The expertise values, shape (n,).
    """
    past = np.asarray(past, dtype=float)
    current = np.asarray(current, dtype=float)
    if measure == "paper":
        return past + np.where(current >= 0.0, current, current / trial)
    if measure == "normal":
        return past + current
    pos = np.asarray(past_pos, dtype=float) + np.asarray(current_pos, dtype=float)
    neg = np.asarray(past_neg, dtype=float) + np.asarray(current_neg, dtype=float)
    if measure == "absolute":
        return pos + neg
    if measure == "positive":
        return pos
    if measure == "negative":
        return neg
    raise ValueError(
        f"measure must be one of {', '.join(EXPERTISE_MEASURES)}, actual value: {measure!r}"
    )


def wss_weights(expertise: np.ndarray, impressibility: float = 0.5) -> np.ndarray:
    """Eq. (13), normalised: the n x n sharing weights ``W_ij``; every row sums to 1.

    Args:
        expertise: The expertise ``e_i`` of each robot, shape (n,); any real values.
        impressibility: ``a`` in [0, 1], the share of its table a robot gives up to learn
            from more expert robots.

    Returns:
        The matrix ``W`` with ``W[i, j]`` the weight robot i gives to robot j's table.
    """
    e = np.asarray(expertise, dtype=float)
    diff = e[None, :] - e[:, None]  # diff[i, j] = e_j - e_i
    gain = np.where(diff > 0.0, diff, 0.0)
    # each row added in index order (ordered_sum of gain.T), along the rows' own memory:
    # the same bits, three times as fast at 2,000 robots (the app draws W after every step)
    total = np.add.accumulate(gain, axis=1)[:, -1] if e.size else np.zeros(0)
    learner = total > 0.0
    w = np.zeros_like(gain)
    np.divide(impressibility * gain, total[:, None], out=w, where=learner[:, None])
    w[np.arange(e.size), np.arange(e.size)] = np.where(learner, 1.0 - impressibility, 1.0)
    return w


def wss_mix(tables: np.ndarray, expertise: np.ndarray, impressibility: float = 0.5) -> np.ndarray:
    """Eqs. (14)-(15) as the sharing step: ``Q_i <- sum_j W_ij Q_j`` with W from eq. (13).

    Equal to ``wss_weights(expertise, a) @ tables`` (over the first axis), but O(n log n) in
    time and O(n) in memory per table entry, so it serves teams of thousands. The robots are
    sorted by expertise and grouped into levels of equal expertise; walking down the levels,
    ``G_k = sum_{j above k} (e_j - e_k) Q_j`` and ``Z_k = sum_{j above k} (e_j - e_k)`` grow by
    ``(e_{k+1} - e_k)`` times the sums over the levels above. Only differences of adjacent
    levels enter, so values that differ by rounding alone stay exact.

    Args:
        tables: The robots' values, shape (n, ...) (for example (n, N) for one state).
        expertise: Shape (n,).
        impressibility: ``a`` in [0, 1].

    Returns:
        The mixed tables, same shape.
    """
    q = np.asarray(tables, dtype=float)
    e = np.asarray(expertise, dtype=float)
    n = e.size
    flat = q.reshape(n, -1)
    order = np.argsort(e, kind="stable")
    levels, start = np.unique(e[order], return_index=True)
    bounds = [*start.tolist(), n]
    out = flat.copy()
    gain = np.zeros(flat.shape[1])  # G of the current level
    total = 0.0  # Z of the current level
    above_sum = np.zeros(flat.shape[1])  # sum of Q over the robots above the current level
    above_count = 0
    scratch = np.empty(flat.shape[1])
    keep = 1.0 - impressibility
    # in place where a level has one robot (the usual case): the same operations, in the same
    # order, as (1 - a) * Q_i + a * (G / Z) and above + Q_i, without the temporary arrays
    for k in range(len(levels) - 1, -1, -1):
        members = order[bounds[k] : bounds[k + 1]]
        if k < len(levels) - 1:
            step = levels[k + 1] - levels[k]
            np.multiply(step, above_sum, out=scratch)
            gain += scratch
            total = total + step * above_count
        if members.size == 1:
            i = members[0]
            if total > 0.0:
                np.divide(gain, total, out=scratch)
                scratch *= impressibility
                np.multiply(keep, flat[i], out=out[i])
                out[i] += scratch
            if k:  # the sums above are for the levels below
                above_sum += flat[i]
        else:
            if total > 0.0:
                out[members] = keep * flat[members] + impressibility * (gain / total)
            if k:
                above_sum += ordered_sum(flat[members])
        above_count += members.size
    return out.reshape(q.shape)


def team_weights(expertise: np.ndarray) -> np.ndarray:
    """How much each robot's table counts in the shared rules' values (eqs. 13 and 3).

    The paper: "the behavior weight vector will be refined on the basis of the weighted sum of
    teammate expertness". The shared rule's values are the mean of the robots' tables weighted
    by ``e_j - min_k e_k``, that is, the row of eq. (13) for a learner less expert than
    everyone, with impressibility 1. Uniform when all robots are equally expert.

    Args:
        expertise: Shape (n,).

    Returns:
        Non-negative weights summing to 1, shape (n,).
    """
    e = np.asarray(expertise, dtype=float)
    gain = e - e.min()
    total = ordered_sum(gain)
    if not total > 0.0:
        return np.full(e.size, 1.0 / e.size)
    return gain / total
