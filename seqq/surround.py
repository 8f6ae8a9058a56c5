"""When a prey counts as surrounded (algorithm.md gap 8), and what a prey senses around it.

The paper never defines "surround". Two rules are offered; the model's ``surround`` parameter
picks one, and the reproduction reports both, because the choice changes the results a lot.

``"disc"`` (default)
    None of the prey's sectors is free. Every other robot is a disc of radius ``body_radius``
    (by default ``min_distance / 2 = 0.3``, so a robot at 0.6 spans 60 degrees and touches up to
    three sectors), and the arena's wall blocks the sectors it crosses within the sensing
    radius. This is exactly the state in which a prey that flees "into a free sector" (section
    5.1) has nowhere to go: its sensed state is all ones.
``"hull"``
    The prey lies strictly inside the convex hull of the predators within the sensing radius,
    that is, the largest angular gap between their bearings is below pi. Walls do not help.

A prey's own state (algorithm.md gap 2) marks the sectors holding a robot or a wall: the same mask.
"""

from __future__ import annotations

import itertools
import math

from seqq import fpmath
from seqq.arena import Arena
from seqq.sensing import boundary_rays, disc_mask_rays, sector_of, wall_mask

__all__ = ["SURROUND_RULES", "blocked_mask", "inside_hull"]

SURROUND_RULES = ("disc", "hull")


def blocked_mask(
    arena: Arena, j: int, heading: float, radius: float, body_radius: float, n_sectors: int
) -> int:
    """The sectors around robot ``j`` that another robot (a disc) or the wall blocks.

    Args:
        arena: The arena.
        j: The sensing robot.
        heading: Its heading, radians.
        radius: Sensing radius.
        body_radius: Radius of the other robots' discs; 0 treats them as points.
        n_sectors: Number of sectors.

    Returns:
        A bit mask, bit k set when sector k is blocked.
    """
    x, y = arena.x[j], arena.y[j]
    width, height = arena.width, arena.height
    if x >= radius and width - x >= radius and y >= radius and height - y >= radius:
        mask = 0  # every wall is at least the radius away: wall_mask is 0
    else:
        mask = wall_mask(x, y, 0.0, width, 0.0, height, radius, heading, n_sectors)
    full = (1 << n_sectors) - 1
    xs, ys = arena.x, arena.y
    if body_radius > 0.0:
        rays = None
        for k in arena.neighbours(j, radius + body_radius):
            if mask == full:
                break
            dx = xs[k] - x
            dy = ys[k] - y
            if rays is None:
                rays = boundary_rays(heading, n_sectors)  # once per robot, not per disc
            ray_x, ray_y = rays
            mask |= disc_mask_rays(dx, dy, body_radius, radius, heading, n_sectors, ray_x, ray_y)
    else:
        for k in arena.neighbours(j, radius):
            mask |= 1 << sector_of(xs[k] - x, ys[k] - y, heading, n_sectors)
    return mask


def inside_hull(x: float, y: float, xs: list[float], ys: list[float]) -> bool:
    """True when ``(x, y)`` lies strictly inside the convex hull of the points.

    Equivalent test: the largest gap between the points' bearings, seen from ``(x, y)``, is
    below pi. Needs at least three points; a point at ``(x, y)`` itself is ignored.
    """
    bearings = sorted(
        fpmath.atan2(py - y, px - x) for px, py in zip(xs, ys, strict=True) if px != x or py != y
    )
    if len(bearings) < 3:
        return False
    gap = bearings[0] + 2.0 * math.pi - bearings[-1]
    for a, b in itertools.pairwise(bearings):
        gap = max(gap, b - a)
    return gap < math.pi
