"""Sensing: the robot's 8-sector, 8-bit state (Song et al. 2014, section 2, Figure 1).

Each robot has eight range sensors S_1..S_8 arranged evenly, so its detection circle is split
into eight equal sectors "starting counterclockwise from the direction of the robot's
heading". Sector t is 1 when a robot or obstacle lies in it and 0 otherwise; Figure 1 shows
the state ``S = [0 1 0 1 1 1 1 1]``. What a robot counts as an object (preys, predators,
walls) is decided by the caller; see gap 2 of the paper notes.

Conventions (the paper leaves them open; gaps 1, 2 and 8 of the notes):

* **Sectors.** Sector ``k`` (0-based; the paper's sector ``k + 1``) covers the bearings
  ``[k * 2pi/n, (k + 1) * 2pi/n)`` counter-clockwise from ``heading`` (radians). The interval
  is half-open: a point exactly on the boundary ray at ``(k + 1) * 2pi/n`` belongs to sector
  ``k + 1`` (mod n). :func:`sector_of_angle` gives the exact float formula.
* **Range.** A point counts when its distance ``d`` from the robot satisfies
  ``d <= radius`` (inclusive), with ``d = math.hypot(dx, dy)``.
* **Origin.** A point exactly at the robot (``dx == dy == 0``) falls in sector 0.
* **Bodies.** With ``body_radius = b > 0`` each point is a disc of radius ``b``. A sector is
  marked when its wedge (the closed circular sector of radius ``radius`` between its two
  boundary rays) lies at Euclidean distance strictly less than ``b`` from the disc's centre,
  that is when the open disc overlaps the wedge. A disc containing the robot (``d < b``)
  marks every sector. With one sector, the wedge is the whole disc of radius ``radius``.
* **Walls.** The region outside the rectangular arena crosses a sector when some point of
  its closed wedge lies strictly outside the arena (see :func:`wall_mask`).
* **Keys.** A state's rule key is ``sum(bits[k] << k)``: sector 1 is the least significant
  bit and key 0 is the paper's S_0 (nothing sensed). The int bitmasks returned by the scalar
  primitives use the same bit order, so a mask *is* a key and :func:`key_to_bits` turns it
  into bits.

Two layers:

* The array API (:func:`sector_bits`, :func:`bits_to_key`, :func:`key_to_bits`) validates its
  arguments and raises ``ValueError``/``TypeError`` with helpful messages.
* The scalar primitives (:func:`sector_of_angle`, :func:`sector_of`, :func:`point_mask`,
  :func:`disc_mask`, :func:`disc_mask_rays`, :func:`boundary_rays`, :func:`wall_mask`,
  :func:`wall_mask_rays`, :func:`count_bits`, :func:`nth_free_sector`) are hot-loop
  helpers. They do **not** validate: their callers do. They use only floats, ints,
  ``math`` functions and simple loops (no numpy, no Python objects, no exceptions), so they,
  together with the private helpers they call (:func:`_ray_distance`,
  :func:`_segment_distance`, :func:`_disc_mask_by_sectors`, :func:`_ray_cosine`,
  :func:`_wall_sectors`, :func:`_wall_sectors_rays`), compile with
  ``numba.njit`` unchanged (the rays of :func:`boundary_rays` are lists here; a compiled
  caller passes arrays).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from seqq import fpmath
from seqq.params import Param, check_value

__all__ = [
    "COS_TOLERANCE",
    "MAX_SECTORS",
    "TWO_PI",
    "bits_to_key",
    "boundary_rays",
    "count_bits",
    "disc_mask",
    "disc_mask_rays",
    "key_to_bits",
    "nth_free_sector",
    "point_mask",
    "sector_bits",
    "sector_of",
    "sector_of_angle",
    "wall_mask",
    "wall_mask_rays",
]

TWO_PI = 2.0 * math.pi
"""A full turn, the modulus of every bearing."""

MAX_SECTORS = 30
"""Largest supported number of sectors (a state must fit in a 32-bit signed int)."""

COS_TOLERANCE = 1e-12
"""Cosines smaller than this in magnitude count as 0 in :func:`wall_mask`.

A boundary ray parallel to a wall has a float cosine of about 6e-17 rather than 0; without
the tolerance a robot standing on the wall would mark a sector that only touches the wall
along that ray.
"""

_PARAMS = {
    "radius": Param("radius", float, 1.0, "sensing radius", low=0.0, low_open=True),
    "heading": Param("heading", float, 0.0, "heading in radians"),
    "n_sectors": Param("n_sectors", int, 8, "number of sectors", low=1, high=MAX_SECTORS),
    "body_radius": Param("body_radius", float, 0.0, "radius of a sensed body", low=0.0),
}


# --- scalar primitives (no validation; numba-compatible) ---------------------------------


def sector_of_angle(angle: float, heading: float, n_sectors: int) -> int:
    """Return the sector that holds the bearing ``angle`` (no validation).

    The exact formula, which every engine must reproduce bit for bit, is::

        rel = (angle - heading) % TWO_PI
        k = int(rel / (TWO_PI / n_sectors))
        if k == n_sectors: k = 0

    The clamp handles ``rel`` rounding to ``TWO_PI`` (an angle a hair below ``heading``),
    which means angle 0. Boundary rays go to the higher sector.

    Args:
        angle: Bearing in radians (world frame).
        heading: Direction of sector 0's first boundary ray, in radians.
        n_sectors: Number of sectors, at least 1; the caller validates it.

    Returns:
        The sector index in ``[0, n_sectors)``.
    """
    rel = (angle - heading) % TWO_PI
    k = int(rel / (TWO_PI / n_sectors))
    if k == n_sectors:
        k = 0
    return k


def sector_of(dx: float, dy: float, heading: float, n_sectors: int) -> int:
    """Return the sector of the offset ``(dx, dy)`` from the robot (no validation).

    The bearing is ``fpmath.atan2(dy, dx)``, fed to :func:`sector_of_angle`. The offset
    ``(0, 0)`` is in sector 0. Distance is ignored.

    Args:
        dx: Offset along x.
        dy: Offset along y.
        heading: Direction of sector 0's first boundary ray, in radians.
        n_sectors: Number of sectors, at least 1; the caller validates it.

    Returns:
        The sector index in ``[0, n_sectors)``.
    """
    if dx == 0.0 and dy == 0.0:
        return 0
    return sector_of_angle(fpmath.atan2(dy, dx), heading, n_sectors)


def point_mask(dx: float, dy: float, radius: float, heading: float, n_sectors: int) -> int:
    """Return the bitmask of a point at offset ``(dx, dy)`` (no validation).

    Args:
        dx: Offset along x.
        dy: Offset along y.
        radius: Sensing radius, positive; the point counts when
            ``math.hypot(dx, dy) <= radius``.
        heading: Direction of sector 0's first boundary ray, in radians.
        n_sectors: Number of sectors in ``[1, MAX_SECTORS]``.

    Returns:
        ``1 << sector_of(dx, dy, heading, n_sectors)`` when the point is in range, else 0.
    """
    if math.hypot(dx, dy) <= radius:
        return 1 << sector_of(dx, dy, heading, n_sectors)
    return 0


def _ray_distance(dx: float, dy: float, angle: float, length: float) -> float:
    """Distance from ``(dx, dy)`` to the segment from the origin along ``angle``."""
    sin, cos = fpmath.sincos(angle)
    return _segment_distance(dx, dy, cos, sin, length)


def _segment_distance(dx: float, dy: float, ux: float, uy: float, length: float) -> float:
    """Distance from ``(dx, dy)`` to the segment from the origin along unit ``(ux, uy)``."""
    t = dx * ux + dy * uy
    if t <= 0.0:
        return math.hypot(dx, dy)
    if t >= length:
        return math.hypot(dx - length * ux, dy - length * uy)
    return abs(dx * uy - dy * ux)


def disc_mask(
    dx: float,
    dy: float,
    body_radius: float,
    radius: float,
    heading: float,
    n_sectors: int,
) -> int:
    """Return the bitmask of the sectors a disc overlaps (no validation).

    With ``d = math.hypot(dx, dy)``: every sector when ``d < body_radius``; none when
    ``d - radius >= body_radius``; sector 0 when ``n_sectors == 1``. Otherwise sector ``k``
    is marked when its wedge's distance to the centre is ``< body_radius``, where, for the
    centre's own sector (:func:`sector_of`), the distance is ``max(d - radius, 0)``, and
    for every other sector it is the distance to the nearer of its two boundary segments
    (from the robot, length ``radius``, at angles ``heading + k * (TWO_PI / n_sectors)``;
    ray ``n_sectors`` is ray 0). This is exact because the wedge is convex for
    ``n_sectors >= 2``.

    Args:
        dx: Offset of the disc's centre along x.
        dy: Offset of the disc's centre along y.
        body_radius: The disc's radius, positive.
        radius: Sensing radius, positive.
        heading: Direction of sector 0's first boundary ray, in radians.
        n_sectors: Number of sectors in ``[1, MAX_SECTORS]``.

    Returns:
        Bitmask with bit ``k`` set when sector ``k`` is marked.
    """
    trivial = _trivial_disc_mask(math.hypot(dx, dy), body_radius, radius, n_sectors)
    if trivial >= 0:
        return trivial  # no need for the rays
    ray_x, ray_y = boundary_rays(heading, n_sectors)
    return disc_mask_rays(dx, dy, body_radius, radius, heading, n_sectors, ray_x, ray_y)


def _trivial_disc_mask(d: float, body_radius: float, radius: float, n_sectors: int) -> int:
    """The disc's mask when it needs no boundary ray, else -1.

    No ray is needed when the disc holds the robot, lies out of reach, or there is one sector.
    """
    if d < body_radius:
        return (1 << n_sectors) - 1
    if d - radius >= body_radius:
        return 0
    if n_sectors == 1:
        return 1
    return -1


def boundary_rays(heading: float, n_sectors: int) -> tuple[list[float], list[float]]:
    """Unit vectors of the sectors' boundary rays: ray ``k`` at ``heading + k * (TWO_PI / n)``.

    Ray 0 is at ``heading`` itself. These are the floats :func:`disc_mask` uses; a caller that
    tests many discs around one robot computes them once for :func:`disc_mask_rays`.

    Returns:
        ``(ray_x, ray_y)``, the cosines and the sines, ``n_sectors`` each.
    """
    width = TWO_PI / n_sectors
    sin, cos = fpmath.sincos(heading)
    ray_x = [cos]
    ray_y = [sin]
    for k in range(1, n_sectors):
        sin, cos = fpmath.sincos(heading + k * width)
        ray_x.append(cos)
        ray_y.append(sin)
    return ray_x, ray_y


def disc_mask_rays(
    dx: float,
    dy: float,
    body_radius: float,
    radius: float,
    heading: float,
    n_sectors: int,
    ray_x: Sequence[float],
    ray_y: Sequence[float],
) -> int:
    """:func:`disc_mask`, given the boundary rays of :func:`boundary_rays` (no validation).

    Same arguments as :func:`disc_mask`, plus ``ray_x`` and ``ray_y``, the rays' unit vectors
    for this ``heading`` and ``n_sectors``; same result, computed with fewer operations:

    - A sector is marked when one of its two boundary segments lies within ``body_radius``
      of the centre, so each segment near the disc marks the two sectors beside it. A
      segment pointing away from the centre (``t <= 0`` in :func:`_segment_distance`) lies
      at distance ``d >= body_radius`` and marks nothing.
    - The centre's own sector is always marked: its distance ``max(d - radius, 0)`` is below
      ``body_radius`` whenever the mask is not trivial (and ``body_radius > 0``). Its index
      comes from the signs of the centre's cross products with the rays when the centre is
      clearly inside a wedge (by :data:`_MARGIN`, ten million times the rounding errors
      of both ways), else from :func:`sector_of`. Near a boundary the two ways may differ, but
      there the disc lies within ``body_radius`` of that boundary's segment, which marks
      both of its sectors anyway.
    - A distance is compared with ``body_radius`` through its square, and ``math.hypot`` is
      called only when the square is within :data:`_MARGIN` of ``body_radius ** 2``.
    """
    d = math.hypot(dx, dy)
    trivial = _trivial_disc_mask(d, body_radius, radius, n_sectors)
    if trivial >= 0:
        return trivial
    if not body_radius > _TINY:  # no shortcut: each sector by its definition
        return _disc_mask_by_sectors(
            dx, dy, d, body_radius, radius, heading, n_sectors, ray_x, ray_y
        )
    b2 = body_radius * body_radius
    inside = b2 * (1.0 - _MARGIN)
    outside = b2 * (1.0 + _MARGIN)
    tolerance = _MARGIN * d
    mask = 0
    own = -1
    first = 0.0
    before = 0.0
    for k in range(n_sectors):
        ux = ray_x[k]
        uy = ray_y[k]
        t = dx * ux + dy * uy
        cross = ux * dy - uy * dx  # > 0: the centre lies counter-clockwise of ray k
        if t > 0.0:
            if t >= radius:
                ex = dx - radius * ux
                ey = dy - radius * uy
                e2 = ex * ex + ey * ey
                near = e2 < inside or (e2 <= outside and math.hypot(ex, ey) < body_radius)
            else:
                near = abs(cross) < body_radius  # abs(dx * uy - dy * ux), the same float
            if near:
                mask |= 1 << k
                mask |= 1 << (k - 1 if k > 0 else n_sectors - 1)
        if k == 0:
            first = cross
        elif before > tolerance and cross < -tolerance:
            own = k - 1
        before = cross
    if before > tolerance and first < -tolerance:
        own = n_sectors - 1
    if own < 0:
        own = sector_of(dx, dy, heading, n_sectors)
    return mask | (1 << own)


#: Relative margin of :func:`disc_mask_rays`' shortcuts: far above the rounding errors of
#: the floats compared (a few parts in 10 ** 16), far below any distance that matters.
_MARGIN = 1e-9
#: Below this ``body_radius`` its square could be subnormal: no shortcut.
_TINY = 1e-100


def _disc_mask_by_sectors(
    dx: float,
    dy: float,
    d: float,
    body_radius: float,
    radius: float,
    heading: float,
    n_sectors: int,
    ray_x: Sequence[float],
    ray_y: Sequence[float],
) -> int:
    """:func:`disc_mask`'s definition, sector by sector (``d = math.hypot(dx, dy)``)."""
    own = sector_of(dx, dy, heading, n_sectors)
    own_gap = d - radius if d > radius else 0.0
    first = _segment_distance(dx, dy, ray_x[0], ray_y[0], radius)
    start = first
    mask = 0
    for k in range(n_sectors):
        if k + 1 == n_sectors:
            end = first
        else:
            end = _segment_distance(dx, dy, ray_x[k + 1], ray_y[k + 1], radius)
        gap = own_gap if k == own else min(start, end)
        if gap < body_radius:
            mask |= 1 << k
        start = end
    return mask


def _ray_cosine(angle: float, phi: float) -> float:
    """``cos(angle - phi)``, with magnitudes below :data:`COS_TOLERANCE` taken as 0."""
    c = fpmath.cos(angle - phi)
    if abs(c) < COS_TOLERANCE:
        return 0.0
    return c


def _wall_sectors(h: float, phi: float, radius: float, heading: float, n_sectors: int) -> int:
    """Bitmask of the sectors crossed by one wall at distance ``h``, outward normal ``phi``."""
    if h >= radius:
        return 0
    width = TWO_PI / n_sectors
    inside = sector_of_angle(phi, heading, n_sectors)
    first = _ray_cosine(heading, phi)
    start = first
    mask = 0
    for k in range(n_sectors):
        end = first if k + 1 == n_sectors else _ray_cosine(heading + (k + 1) * width, phi)
        best = 1.0 if k == inside else max(start, end)
        if h < radius * best:
            mask |= 1 << k
        start = end
    return mask


def wall_mask(
    x: float,
    y: float,
    x_min: float,
    x_max: float,
    y_min: float,
    y_max: float,
    radius: float,
    heading: float,
    n_sectors: int,
) -> int:
    """Return the bitmask of the sectors the outside of the arena crosses (no validation).

    A wall at distance ``h`` from the robot along outward normal angle ``phi`` crosses
    sector ``k`` iff ``h < radius * m``, where ``m`` is the largest ``cos(theta - phi)``
    over the sector's closed angular range: 1 when ``phi`` is in the range (that is, when
    ``sector_of_angle(phi, heading, n_sectors) == k``), else the larger cosine at its two
    boundary rays ``heading + k * (TWO_PI / n_sectors)`` (ray ``n_sectors`` is ray 0),
    each rounded to 0 when smaller than :data:`COS_TOLERANCE` in magnitude. The
    inequality is strict, so a robot on a wall (``h == 0``) marks the sectors that face
    outward but not one that only touches the wall along a ray parallel to it. The walls
    are left (``phi = pi``), right (0), bottom (``-pi/2``) and top (``pi/2``).

    Args:
        x: Robot's x, in ``[x_min, x_max]``.
        y: Robot's y, in ``[y_min, y_max]``.
        x_min: Arena's left edge.
        x_max: Arena's right edge.
        y_min: Arena's bottom edge.
        y_max: Arena's top edge.
        radius: Sensing radius, positive.
        heading: Direction of sector 0's first boundary ray, in radians.
        n_sectors: Number of sectors in ``[1, MAX_SECTORS]``.

    Returns:
        Bitmask with bit ``k`` set when sector ``k`` is crossed by a wall.
    """
    half_pi = 0.5 * math.pi
    mask = _wall_sectors(x - x_min, math.pi, radius, heading, n_sectors)
    mask |= _wall_sectors(x_max - x, 0.0, radius, heading, n_sectors)
    mask |= _wall_sectors(y - y_min, -half_pi, radius, heading, n_sectors)
    mask |= _wall_sectors(y_max - y, half_pi, radius, heading, n_sectors)
    return mask


def wall_mask_rays(
    x: float,
    y: float,
    x_min: float,
    x_max: float,
    y_min: float,
    y_max: float,
    radius: float,
    heading: float,
    n_sectors: int,
    ray_x: Sequence[float],
    ray_y: Sequence[float],
) -> int:
    """:func:`wall_mask`, given the boundary rays of :func:`boundary_rays` (no validation).

    Same arguments as :func:`wall_mask`, plus the rays; same result. A ray's cosine with a
    wall's normal is a component of the ray's unit vector (the normals are the axes), which
    differs from :func:`_ray_cosine`'s by a few parts in 10 ** 16; it decides the comparison
    when that is :data:`_WALL_MARGIN` away from deciding otherwise (nearly always), else
    :func:`_ray_cosine` is computed. A caller that has the rays for its discs
    (:func:`disc_mask_rays`) saves the wall's cosines.
    """
    half_pi = 0.5 * math.pi
    mask = _wall_sectors_rays(
        x - x_min, math.pi, -1.0, 0.0, radius, heading, n_sectors, ray_x, ray_y
    )
    mask |= _wall_sectors_rays(x_max - x, 0.0, 1.0, 0.0, radius, heading, n_sectors, ray_x, ray_y)
    mask |= _wall_sectors_rays(
        y - y_min, -half_pi, 0.0, -1.0, radius, heading, n_sectors, ray_x, ray_y
    )
    mask |= _wall_sectors_rays(
        y_max - y, half_pi, 0.0, 1.0, radius, heading, n_sectors, ray_x, ray_y
    )
    return mask


#: Margin of :func:`wall_mask_rays`' comparisons: far above the rounding errors of the two
#: cosines (a few parts in 10 ** 16, 10 ** -10 for headings near fpmath.MAX_ANGLE).
_WALL_MARGIN = 1e-8


def _wall_sectors_rays(
    h: float,
    phi: float,
    nx: float,
    ny: float,
    radius: float,
    heading: float,
    n_sectors: int,
    ray_x: Sequence[float],
    ray_y: Sequence[float],
) -> int:
    """:func:`_wall_sectors`, the cosines read from the rays (normal ``(nx, ny)`` at ``phi``).

    A sector is crossed when the wall's normal is in it (``h < radius`` here) or when one of
    its two rays is (``h < radius * cos``), so each crossing ray marks the sectors beside it.
    """
    if h >= radius:
        return 0
    mask = 1 << sector_of_angle(phi, heading, n_sectors)
    width = TWO_PI / n_sectors
    slack = _WALL_MARGIN * radius
    for k in range(n_sectors):
        c = nx * ray_x[k] + ny * ray_y[k]
        if abs(c) <= _WALL_MARGIN or abs(h - radius * c) <= slack:
            c = _ray_cosine(heading if k == 0 else heading + k * width, phi)
        if h < radius * c:
            mask |= 1 << k
            mask |= 1 << (k - 1 if k > 0 else n_sectors - 1)
    return mask


def count_bits(mask: int) -> int:
    """Return the number of set bits of a non-negative ``mask`` (no validation).

    Args:
        mask: A non-negative bitmask.

    Returns:
        How many sectors the mask marks.
    """
    count = 0
    while mask:
        mask &= mask - 1
        count += 1
    return count


def nth_free_sector(mask: int, n_sectors: int, j: int) -> int:
    """Return the index of the ``j``-th (0-based) unset bit of ``mask`` (no validation).

    A prey flees into a free sector picked at random: draw ``j`` uniformly from
    ``range(n_sectors - count_bits(mask))`` and call this.

    Args:
        mask: A bitmask below ``1 << n_sectors``.
        n_sectors: Number of sectors.
        j: Which free sector, counting from sector 0.

    Returns:
        The sector index, or -1 when fewer than ``j + 1`` sectors are free (or ``j < 0``).
    """
    for k in range(n_sectors):
        if not (mask >> k) & 1:
            if j == 0:
                return k
            j -= 1
    return -1


# --- array API (validated) ---------------------------------------------------------------


def _as_float_array(name: str, value: Any) -> np.ndarray:
    """Convert ``value`` to a float64 array, or raise with a message naming ``name``."""
    try:
        raw = np.asarray(value)
    except ValueError as error:
        raise ValueError(
            f"{name} must be a rectangular array of numbers, actual value: {value!r}"
        ) from error
    if raw.dtype.kind not in "iuf":
        raise TypeError(f"{name} must hold numbers, actual value: {value!r}")
    array = raw.astype(np.float64)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, actual value: {array.tolist()}")
    return array


def _as_points(points: ArrayLike) -> np.ndarray:
    """Validate ``points`` and return them as a float64 array of shape (m, 2)."""
    array = _as_float_array("points", points)
    if array.size == 0 and array.ndim == 1:
        return array.reshape(0, 2)
    if array.shape == (2,):
        return array.reshape(1, 2)
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"points must have shape (m, 2) or (2,), actual shape: {array.shape}")
    return array


def _as_origin(origin: ArrayLike) -> tuple[float, float]:
    """Validate ``origin`` and return it as two floats."""
    array = _as_float_array("origin", origin)
    if array.shape != (2,):
        raise ValueError(f"origin must have shape (2,), actual shape: {array.shape}")
    return float(array[0]), float(array[1])


def _mask_array(mask: int, n_sectors: int) -> np.ndarray:
    """Bits of ``mask`` as an int64 array of length ``n_sectors``."""
    return np.array([(mask >> k) & 1 for k in range(n_sectors)], dtype=np.int64)


def sector_bits(
    origin: ArrayLike,
    heading: float,
    points: ArrayLike,
    radius: float,
    n_sectors: int = 8,
    body_radius: float = 0.0,
) -> np.ndarray:
    """Return the paper's sensed state: which sectors hold at least one point.

    Each point is tested with :func:`point_mask` (``body_radius == 0``) or
    :func:`disc_mask` (``body_radius > 0``) at offset ``point - origin``, and the masks
    are OR-ed, so the result matches the scalar primitives exactly.

    Args:
        origin: The sensing robot's position, shape (2,).
        heading: Direction of sector 0's first boundary ray, in radians (finite).
        points: Positions of the sensed objects, shape (m, 2) with m >= 0, or one
            point of shape (2,).
        radius: Sensing radius, positive; a point at distance exactly ``radius`` counts.
        n_sectors: Number of sectors, in ``[1, MAX_SECTORS]``. Default 8, as in the paper.
        body_radius: Radius of each sensed body, at least 0. With 0 (the default) each
            object is a point and marks at most one sector.

    Returns:
        An int64 array of length ``n_sectors`` with 0/1 entries; entry ``k`` is the
        paper's sensor ``S_{k+1}``.

    Raises:
        TypeError: When an argument has the wrong type.
        ValueError: When an argument is out of range or an array has the wrong shape.
    """
    ox, oy = _as_origin(origin)
    heading = check_value(_PARAMS["heading"], heading)
    array = _as_points(points)
    radius = check_value(_PARAMS["radius"], radius)
    n_sectors = check_value(_PARAMS["n_sectors"], n_sectors)
    body_radius = check_value(_PARAMS["body_radius"], body_radius)
    mask = 0
    for px, py in array.tolist():
        dx = px - ox
        dy = py - oy
        if body_radius > 0.0:
            mask |= disc_mask(dx, dy, body_radius, radius, heading, n_sectors)
        else:
            mask |= point_mask(dx, dy, radius, heading, n_sectors)
    return _mask_array(mask, n_sectors)


def bits_to_key(bits: ArrayLike) -> int:
    """Return the rule key of a state: ``sum(bits[k] << k)``.

    Sector 1 (``bits[0]``) is the least significant bit; key 0 is the paper's S_0.

    Args:
        bits: 1-D array-like of 0/1 entries, of length in ``[1, MAX_SECTORS]``.

    Returns:
        The key, in ``[0, 2**len(bits))``.

    Raises:
        TypeError: When ``bits`` does not hold numbers.
        ValueError: When ``bits`` is not 1-D, has a bad length or an entry other than 0/1.
    """
    try:
        array = np.asarray(bits)
    except ValueError as error:
        raise ValueError(
            f"bits must be a 1-D array of 0/1 entries, actual value: {bits!r}"
        ) from error
    if array.dtype.kind not in "biuf":
        raise TypeError(f"bits must hold 0/1 numbers, actual value: {bits!r}")
    if array.ndim != 1:
        raise ValueError(f"bits must be 1-D, actual shape: {array.shape}")
    if not 1 <= array.size <= MAX_SECTORS:
        raise ValueError(
            f"bits must have length in [1, {MAX_SECTORS}], actual length: {array.size}"
        )
    if not np.all((array == 0) | (array == 1)):
        raise ValueError(f"bits must hold only 0 and 1, actual value: {array.tolist()}")
    return sum(int(bit) << k for k, bit in enumerate(array.tolist()))


def key_to_bits(key: int, n_sectors: int = 8) -> np.ndarray:
    """Return the state of a rule key; the inverse of :func:`bits_to_key`.

    Also turns a bitmask from the scalar primitives into bits.

    Args:
        key: The key, an integer in ``[0, 2**n_sectors)``.
        n_sectors: Number of sectors, in ``[1, MAX_SECTORS]``. Default 8.

    Returns:
        An int64 array of length ``n_sectors`` with 0/1 entries.

    Raises:
        TypeError: When ``key`` or ``n_sectors`` is not an integer.
        ValueError: When either is out of range.
    """
    n_sectors = check_value(_PARAMS["n_sectors"], n_sectors)
    key_param = Param("key", int, 0, "rule key", low=0, high=(1 << n_sectors) - 1)
    key = check_value(key_param, key)
    return _mask_array(key, n_sectors)
