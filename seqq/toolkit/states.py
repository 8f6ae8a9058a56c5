"""State providers: what a robot senses, as bits of its state key.

- :func:`moore_bits`: the 8 Moore directions of a cell on a Mesa discrete grid
  (``mesa.discrete_space.OrthogonalMooreGrid``): bit k is set when a cell in direction k,
  within ``radius`` cells, holds what the robot looks for. :data:`MOORE_OFFSETS` are the same
  directions as moves, so action k steps towards what sets bit k.
- :func:`sector_key`: the paper's sectors on a continuous space, around a heading
  (:func:`seqq.sensing.sector_bits`): bit k is set when a point lies in sector k within the
  sensing radius.

A state key is ``sum(bit_k << k)``; a model may append bits of its own above these (as the
foraging model's "carrying food" bit).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from numpy.typing import ArrayLike

from seqq import fpmath
from seqq.sensing import bits_to_key, sector_bits

__all__ = ["MOORE_OFFSETS", "moore_bits", "moore_direction", "sector_key"]

#: The 8 Moore directions, counter-clockwise from east: ``(dx, dy)`` of direction k, at angle
#: ``k * 45`` degrees from the x axis.
MOORE_OFFSETS = ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1))

_QUARTER_PI = math.pi / 4.0


def moore_direction(dx: float, dy: float) -> int:
    """The Moore direction (0 .. 7, from east, counter-clockwise) nearest the offset's bearing.

    Direction k covers the bearings within 22.5 degrees of ``k * 45``. An integer offset never
    lies on a boundary (``tan(22.5)`` is irrational), so a grid offset has one direction; the
    offset ``(0, 0)`` is direction 0.
    """
    if dx == 0 and dy == 0:
        return 0
    return round(fpmath.atan2(dy, dx) / _QUARTER_PI) % 8


def moore_bits(cell, radius: int, wanted: Callable[[object], bool]) -> int:
    """Bit k set when a cell within ``radius`` of ``cell``, in Moore direction k, is ``wanted``.

    Args:
        cell: A cell of a Mesa discrete grid (``cell.coordinate`` is ``(x, y)``).
        radius: How many cells away it senses (Chebyshev distance), at least 1.
        wanted: Called with each neighbouring cell (Mesa's ``cell.get_neighborhood(radius)``,
            which the grid caches): True when it holds what the robot senses.

    Returns:
        The 8-bit mask.
    """
    x, y = cell.coordinate
    mask = 0
    for other in cell.get_neighborhood(radius):
        if wanted(other):
            ox, oy = other.coordinate
            mask |= 1 << moore_direction(ox - x, oy - y)
    return mask


def sector_key(
    origin: ArrayLike,
    heading: float,
    points: ArrayLike,
    radius: float,
    n_sectors: int = 8,
    body_radius: float = 0.0,
) -> int:
    """The paper's state key on a continuous space: bit k set when sector k holds a point.

    :func:`seqq.sensing.sector_bits` (which checks its arguments) as a key: sector k spans the
    bearings ``heading + [k, k + 1) * 2 pi / n_sectors`` from ``origin``, and a point counts
    within ``radius`` (or, with ``body_radius``, a disc that reaches into the sector).
    """
    return bits_to_key(sector_bits(origin, heading, points, radius, n_sectors, body_radius))
