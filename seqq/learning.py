"""Q-learning for one robot (section 4.1, eqs. 7-11) and the behaviour selection of eq. (3).

The functions are small and pure so that each equation has one home:

- :func:`q_update` is eq. (11), which is eq. (9) with ``V*(s')`` of eq. (10) filled in;
- :func:`action_weights` turns action values into the weight vector ``W_i`` of eqs. (2)-(3);
- :func:`sample_action` draws ``a_k`` with probability ``w_ik`` from one uniform number;
- :func:`epsilon_at` is the decay schedule of the exploration probability (section 5.1:
  "initialized at 0.5 and decays with the evolution of cooperative behaviors").

Eqs. (7) and (8) define the return and the optimal policy that eq. (11) estimates; they have no
code of their own.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from seqq.fpmath import ordered_sum

__all__ = ["action_weights", "epsilon_at", "mean_action_weights", "q_update", "sample_action"]


def q_update(q: float, reward: float, next_max: float, alpha: float, gamma: float) -> float:
    """Eq. (11): ``Q(s,a) <- (1 - alpha) Q(s,a) + alpha (r + gamma max_a' Q(s',a'))``.

    Args:
        q: The current ``Q(s, a)``.
        reward: The immediate reward ``r``.
        next_max: ``V*(s') = max_a' Q(s', a')`` (eq. 10); 0 when ``s'`` is ``S_0``.
        alpha: Learning rate in [0, 1].
        gamma: Discount factor in [0, 1].

    Returns:
        The updated ``Q(s, a)``.
    """
    return (1.0 - alpha) * q + alpha * (reward + gamma * next_max)


def action_weights(q: Sequence[float], epsilon: float) -> list[float]:
    """Eqs. (2)-(3): the weight vector ``W_i`` of a rule, epsilon-greedy over its Q-values.

    Every action gets ``epsilon / N``; the rest, ``1 - epsilon``, is split evenly between the
    actions of highest value. The weights sum to 1. Equal values (a new rule) give uniform
    weights, as ``R_0`` has (eq. 5). As epsilon decays the weight of the best action grows
    towards 1, which is the convergence Figure 5 shows.

    Args:
        q: The action values ``Q(S_i, a_1 .. a_N)``.
        epsilon: Exploration probability in [0, 1].

    Returns:
        The N weights.
    """
    n = len(q)
    best = max(q)
    ties = [k for k in range(n) if q[k] == best]
    base = epsilon / n
    share = (1.0 - epsilon) / len(ties)
    weights = [base] * n
    for k in ties:
        weights[k] = base + share
    return weights


def mean_action_weights(rows: Sequence[Sequence[float]], epsilon: float) -> list[float]:
    """The mean of :func:`action_weights` over ``rows`` (at least one), vectorised.

    The same floats as adding up the weight vectors row by row and dividing by their number:
    each weight is ``epsilon / N`` or ``epsilon / N + (1 - epsilon) / ties``, and the sum over
    the first axis in :func:`~seqq.fpmath.ordered_sum` adds the rows in order.
    """
    q = np.asarray(rows, dtype=float)
    n = q.shape[1]
    base = epsilon / n
    best = q == q.max(axis=1, keepdims=True)
    tie = base + (1.0 - epsilon) / best.sum(axis=1, keepdims=True)
    weights = np.where(best, tie, base)
    return (ordered_sum(weights) / len(rows)).tolist()


def sample_action(q: Sequence[float], epsilon: float, u: float) -> int:
    """Draw an action from :func:`action_weights` by inverting the cumulative weights at ``u``.

    Uses exactly one uniform number ``u`` in [0, 1), whatever the branch, so every engine that
    feeds the same ``u`` picks the same action. Equivalent to, and cheaper than, summing the
    weights: with probability ``epsilon`` (``u < epsilon``) the action is ``int(u / epsilon *
    N)``, a uniform pick; otherwise it is one of the best actions, chosen evenly.

    Args:
        q: The action values.
        epsilon: Exploration probability in [0, 1].
        u: A uniform number in [0, 1).

    Returns:
        The action index, 0 .. N - 1.
    """
    n = len(q)
    if u < epsilon and epsilon / n > 0.0:  # a subnormal epsilon gives no action a weight
        return min(int(u / epsilon * n), n - 1)
    if q.__class__ is not list:  # count and index of a list run at C speed
        q = list(q)
    best = max(q)
    ties = q.count(best)
    action = q.index(best)
    if ties == 1:
        return action
    v = (u - epsilon) / (1.0 - epsilon)
    for _ in range(min(int(v * ties), ties - 1)):  # the chosen tie, in action order
        action = q.index(best, action + 1)
    return action


def epsilon_at(trial: int, epsilon: float, decay: float, minimum: float) -> float:
    """The exploration probability during ``trial`` (1-based): ``max(min, eps * decay^(T-1))``.

    Args:
        trial: The trial number, starting at 1.
        epsilon: The initial value (the paper's 0.5).
        decay: Factor applied once per finished trial, in (0, 1].
        minimum: Floor, in [0, epsilon].

    Returns:
        Epsilon for that trial.
    """
    return max(minimum, epsilon * decay ** (trial - 1))
