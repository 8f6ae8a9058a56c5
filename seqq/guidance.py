"""How a predator that senses nothing uses the knowledge base K (NOTES gap 6).

The paper: "Once a predator detects the prey, all of them will track it on the basis of
knowledge sharing." Sending every predator without a sighting to the same nearest entry of K
jams the team: in a prototype, 90-94% of moves were cut short by the minimum distance and the
failed trials were deadlocks of 10-18 predators round the last prey. So the rule here spreads
the searchers, following the paper's "following-surrounding":

1. **Spread over targets.** A predator heads for the target that the fewest predators have
   claimed in this step (a predator claims the prey it senses nearest, or the target it heads
   for), the nearer one on ties. Robots act in a fixed order, so the claims are deterministic.
2. **Aim at a free approach point.** Around a target lie ``n`` approach points at distance
   ``min_distance`` (world directions ``k 2 pi / n``). The predator aims at the nearest one that
   lies in the arena, holds no robot within ``min_distance / 2`` and was not taken by another
   predator in this step; when none is left it aims at the target itself.
3. **Move.** It takes the action whose direction is closest to the aim point, for
   ``min(max_step, distance to the aim point)``.
"""

from __future__ import annotations

import math

from seqq.arena import Arena
from seqq.knowledge import Target

__all__ = ["approach_point", "nearest_action", "pick_target"]

TWO_PI = 2.0 * math.pi


def pick_target(
    targets: dict[int, Target], claims: dict[int, int], x: float, y: float
) -> Target | None:
    """The least-claimed target of K, the nearest on ties; None when K is empty."""
    best = None
    best_key = (0, 0.0)
    for prey, t in targets.items():
        key = (claims.get(prey, 0), (t.x - x) ** 2 + (t.y - y) ** 2)
        if best is None or key < best_key:
            best, best_key = t, key
    return best


def approach_point(
    arena: Arena,
    i: int,
    target: Target,
    taken: set[tuple[int, int]],
    n_points: int,
) -> tuple[float, float]:
    """The free approach point around ``target`` nearest to robot ``i`` (see the module doc).

    Args:
        arena: The arena.
        i: The moving robot.
        target: The target of K it heads for.
        taken: ``(prey, point)`` pairs already chosen in this step; the chosen one is added.
        n_points: Number of approach points round a target.

    Returns:
        The aim point.
    """
    d = arena.min_distance
    x, y = arena.x[i], arena.y[i]
    best = -1
    best_d2 = math.inf
    for k in range(n_points):
        if (target.prey, k) in taken:
            continue
        a = k * TWO_PI / n_points
        px = target.x + d * math.cos(a)
        py = target.y + d * math.sin(a)
        if not (0.0 <= px <= arena.width and 0.0 <= py <= arena.height):
            continue
        d2 = (px - x) ** 2 + (py - y) ** 2
        if d2 < best_d2 and arena.is_free(px, py, d / 2.0, exclude=i):
            best, best_d2 = k, d2
    if best < 0:
        return target.x, target.y
    taken.add((target.prey, best))
    a = best * TWO_PI / n_points
    return target.x + d * math.cos(a), target.y + d * math.sin(a)


def nearest_action(heading: float, bearing: float, n_actions: int) -> int:
    """The action whose direction ``heading + (k + 1/2) 2 pi / n`` is closest to ``bearing``."""
    width = TWO_PI / n_actions
    rel = (bearing - heading) % TWO_PI
    return int(rel / width) % n_actions
