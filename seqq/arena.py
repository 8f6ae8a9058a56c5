"""The bounded arena: robot positions, a cell list, movement and random placement.

The paper's work space is "a two-dimensional environment model with the boundary" (section 2)
in which robots never come closer than a minimum distance (section 5.1). This module holds the
geometry that the learning does not care about:

- positions of every robot, predators and preys alike, in two plain lists;
- a cell list (a uniform grid of buckets) so that every neighbour query costs O(1) at a fixed
  density instead of O(N): the cell size is the sensing radius;
- straight moves that are cut short where they would leave the arena or bring the mover closer
  than ``min_distance`` to any other robot, checked along the whole segment (algorithm.md gap 9: a
  diagonal step must not pass between two robots);
- random placement that keeps ``min_distance`` and fails fast, with a clear message, when the
  arena is too crowded.

Robots move one at a time (the paper's "predefined sequence"), so while one robot moves the others
stand still, and the segment check against them is exact.
"""

from __future__ import annotations

import math

import numpy as np

from seqq import fpmath

__all__ = ["Arena", "PlacementError", "max_random_packing"]

#: The largest covered fraction of the plane that random sequential placement of equal discs
#: reaches before it jams (Feder 1980; about 0.547). Asking for more can never succeed.
RSA_JAMMING_DENSITY = 0.547

#: The cell list has at most max(MIN_CELL_CAP, CELLS_PER_ROBOT * n) cells.
MIN_CELL_CAP = 4096
CELLS_PER_ROBOT = 8

#: Direction components smaller than this are treated as 0 against the walls.
AXIS_TOLERANCE = 1e-12

#: A robot stops this far (in length units) before the point where it would touch a wall or
#: come to exactly ``min_distance`` of another robot, so rounding never lets it cross.
CONTACT_MARGIN = 1e-9


class PlacementError(ValueError):
    """Robots cannot be placed in the arena with the required minimum distance."""


def max_random_packing(width: float, height: float, min_distance: float) -> int:
    """Upper bound on how many robots random placement can fit with ``min_distance``.

    Each robot excludes a disc of radius ``min_distance / 2`` from the others; such discs, with
    centres in the arena, lie in the arena grown by ``min_distance / 2`` on every side. Random
    sequential placement jams at :data:`RSA_JAMMING_DENSITY` of that area.

    Args:
        width: Arena width.
        height: Arena height.
        min_distance: Minimum distance between robot centres.

    Returns:
        The number of robots above which placement is hopeless.
    """
    if min_distance <= 0:
        return 2**62
    grown = (width + min_distance) * (height + min_distance)
    disc = math.pi * (min_distance / 2.0) * (min_distance / 2.0)
    if disc == 0.0:  # min_distance so small that its square underflows
        return 2**62
    return int(min(RSA_JAMMING_DENSITY * grown / disc, 2**62))


class Arena:
    """Positions of ``n`` robots in ``[0, width] x [0, height]``, with a cell list.

    Args:
        width: Arena width, > 0.
        height: Arena height, > 0.
        n: Number of robots; they are numbered 0 .. n - 1.
        min_distance: No two robots come closer than this (>= 0).
        cell_size: Side of a grid cell; the model uses the sensing radius.

    The caller validates the arguments (the model does it once, from its parameter table).
    """

    def __init__(
        self,
        width: float,
        height: float,
        n: int,
        *,
        min_distance: float,
        cell_size: float,
        layer_from: int | None = None,
    ) -> None:
        self.width = float(width)
        self.height = float(height)
        self.n = int(n)
        self.min_distance = float(min_distance)
        # A huge, sparse arena would need millions of cells; cap their number (queries stay
        # exact at any cell size, since every candidate is filtered by distance).
        max_cells = max(MIN_CELL_CAP, CELLS_PER_ROBOT * self.n)
        size = max(float(cell_size), math.sqrt(self.width * self.height / max_cells))
        while math.ceil(self.width / size) * math.ceil(self.height / size) > max_cells:
            size *= 1.25  # a long, thin arena: square cells of the area's size are too many
        self.cell_size = size
        self.nx = max(1, math.ceil(self.width / self.cell_size))
        self.ny = max(1, math.ceil(self.height / self.cell_size))
        self.x = [0.0] * self.n
        self.y = [0.0] * self.n
        self.cells: list[list[int]] = [[] for _ in range(self.nx * self.ny)]
        self.cell_of = [-1] * self.n
        #: Robots ``layer_from ..`` are also kept in ``layer``, a second cell list of the same
        #: grid, in the same order as in ``cells`` (the model puts its preys there, so that a
        #: predator looking for preys does not scan the predators). None: no layer.
        self.layer_from = self.n if layer_from is None else int(layer_from)
        self.layer: list[list[int]] = [[] for _ in range(self.nx * self.ny)]
        #: ``moves`` counts position changes; ``stamp[c]`` is its value at the last change of
        #: cell c (a robot entering, leaving or moving within it). A result computed from the
        #: cells of a region is still valid while no stamp there is newer (see ``changed``).
        self.moves = 0
        self.stamp = [0] * (self.nx * self.ny)
        #: Optional ``(n, 2)`` float array kept equal to the positions (Mesa's space array).
        self.mirror: np.ndarray | None = None

    # -- cell list ---------------------------------------------------------------------------
    def _cell(self, x: float, y: float) -> int:
        cx = min(int(x / self.cell_size), self.nx - 1)
        cy = min(int(y / self.cell_size), self.ny - 1)
        return cx * self.ny + cy

    def set_position(self, i: int, x: float, y: float) -> None:
        """Put robot ``i`` at ``(x, y)`` and keep the cell list (and mirror) up to date."""
        self.x[i] = x
        self.y[i] = y
        size = self.cell_size
        cx = int(x / size)
        cy = int(y / size)
        ny = self.ny
        c = (cx if cx < self.nx else self.nx - 1) * ny + (cy if cy < ny else ny - 1)
        old = self.cell_of[i]
        self.moves = moves = self.moves + 1
        stamp = self.stamp
        if c != old:
            if old >= 0:
                self.cells[old].remove(i)
                stamp[old] = moves
                if i >= self.layer_from:
                    self.layer[old].remove(i)
            self.cells[c].append(i)
            if i >= self.layer_from:
                self.layer[c].append(i)
            self.cell_of[i] = c
        stamp[c] = moves
        mirror = self.mirror
        if mirror is not None:
            mirror[i, 0] = x
            mirror[i, 1] = y

    def clear(self) -> None:
        """Take every robot off the cell list (before a new random placement)."""
        for cell in self.cells:
            cell.clear()
        for cell in self.layer:
            cell.clear()
        self.cell_of = [-1] * self.n
        self.moves += 1
        self.stamp = [self.moves] * (self.nx * self.ny)

    def cell_range(self, x: float, y: float, reach: float) -> tuple[int, int, int, int]:
        """``(cx0, cx1, cy0, cy1)``: the cells that the square of half-side ``reach`` touches.

        Cell ``(cx, cy)`` is ``cells[cx * ny + cy]``.
        """
        size = self.cell_size
        nx1, ny1 = self.nx - 1, self.ny - 1
        cx0 = min(max(int((x - reach) / size), 0), nx1)
        cx1 = min(int((x + reach) / size), nx1)
        cy0 = min(max(int((y - reach) / size), 0), ny1)
        cy1 = min(int((y + reach) / size), ny1)
        return cx0, cx1, cy0, cy1

    def candidates(self, x: float, y: float, reach: float) -> list[int]:
        """Robots in the cells that the square of half-side ``reach`` around ``(x, y)`` touches.

        A superset of the robots within ``reach``; callers filter by distance.
        """
        cx0, cx1, cy0, cy1 = self.cell_range(x, y, reach)
        cells = self.cells
        ny = self.ny
        if cx0 == cx1 and cy0 == cy1:
            return list(cells[cx0 * ny + cy0])
        out: list[int] = []
        for cx in range(cx0, cx1 + 1):
            base = cx * ny
            for cy in range(cy0, cy1 + 1):
                out.extend(cells[base + cy])
        return out

    def changed(self, x: float, y: float, reach: float, since: int) -> bool:
        """True when some cell that ``candidates(x, y, reach)`` reads changed after ``since``."""
        if self.moves <= since:
            return False
        cx0, cx1, cy0, cy1 = self.cell_range(x, y, reach)
        stamp = self.stamp
        ny = self.ny
        for cx in range(cx0, cx1 + 1):
            base = cx * ny
            for c in range(base + cy0, base + cy1 + 1):
                if stamp[c] > since:
                    return True
        return False

    def neighbours(self, i: int, reach: float) -> list[int]:
        """Robots other than ``i`` whose centre lies within ``reach`` of robot ``i``."""
        x, y = self.x[i], self.y[i]
        xs, ys = self.x, self.y
        r2 = reach * reach
        out = []
        for j in self.candidates(x, y, reach):
            if j != i:
                dx = xs[j] - x
                dy = ys[j] - y
                if dx * dx + dy * dy <= r2:
                    out.append(j)
        return out

    def is_free(self, x: float, y: float, clearance: float, exclude: int = -1) -> bool:
        """True when no robot other than ``exclude`` lies strictly closer than ``clearance``."""
        c2 = clearance * clearance
        xs, ys = self.x, self.y
        cx0, cx1, cy0, cy1 = self.cell_range(x, y, clearance)
        cells = self.cells
        ny = self.ny
        for cx in range(cx0, cx1 + 1):
            base = cx * ny
            for c in range(base + cy0, base + cy1 + 1):
                for j in cells[c]:
                    if j != exclude:
                        dx = xs[j] - x
                        dy = ys[j] - y
                        if dx * dx + dy * dy < c2:
                            return False
        return True

    # -- movement (algorithm.md gap 9) ------------------------------------------------------------
    def free_travel(self, i: int, ux: float, uy: float, length: float) -> float:
        """How far robot ``i`` can go along the unit vector ``(ux, uy)``, up to ``length``.

        The move stops at the arena's border and at the first point of the segment where the
        mover would come closer than ``min_distance`` to another robot, minus
        :data:`CONTACT_MARGIN`. A robot that already touches another may still move away.
        """
        x, y = self.x[i], self.y[i]
        t = length
        # a component below AXIS_TOLERANCE is rounding noise (cos(pi/2) is 6e-17): the move is
        # along the wall, not into it; the clamp in move() keeps the robot inside
        if ux > AXIS_TOLERANCE:
            t = min(t, (self.width - x) / ux)
        elif ux < -AXIS_TOLERANCE:
            t = min(t, -x / ux)
        if uy > AXIS_TOLERANCE:
            t = min(t, (self.height - y) / uy)
        elif uy < -AXIS_TOLERANCE:
            t = min(t, -y / uy)
        d = self.min_distance
        if d > 0.0 and t > 0.0:
            d2 = d * d
            xs, ys = self.x, self.y
            # the cells of candidates(x, y, t + d)
            reach = t + d
            cx0, cx1, cy0, cy1 = self.cell_range(x, y, reach)
            size = self.cell_size
            # Only a robot within d of the segment can stop the move, and such a robot lies in
            # the segment's bounding box grown by d (and a margin far above rounding): skip
            # the cells of the square outside it. The result is the same; the cells are fewer.
            grow = d + 1e-9 * (reach + self.width + self.height)
            ex = x + t * ux
            ey = y + t * uy
            k = int(((x if x < ex else ex) - grow) / size)
            if k > cx0:
                cx0 = k
            k = int(((x if x > ex else ex) + grow) / size)
            if k < cx1:
                cx1 = k
            k = int(((y if y < ey else ey) - grow) / size)
            if k > cy0:
                cy0 = k
            k = int(((y if y > ey else ey) + grow) / size)
            if k < cy1:
                cy1 = k
            cells = self.cells
            ny = self.ny
            sqrt = math.sqrt
            for cx in range(cx0, cx1 + 1):
                base = cx * ny
                for c in range(base + cy0, base + cy1 + 1):
                    for j in cells[c]:
                        if j == i:
                            continue
                        fx = x - xs[j]
                        fy = y - ys[j]
                        b = fx * ux + fy * uy
                        if b >= 0.0:
                            continue  # moving away from j, or passing it tangentially
                        disc = b * b - (fx * fx + fy * fy - d2)
                        if disc <= 0.0:
                            continue  # the line never comes within d of j
                        t_hit = -b - sqrt(disc)
                        if t_hit < t:
                            t = t_hit
        return max(0.0, t - CONTACT_MARGIN) if t < length else t

    def move(self, i: int, angle: float, length: float) -> float:
        """Move robot ``i`` straight along ``angle`` (radians) by up to ``length``.

        Returns:
            The distance actually travelled (0 when blocked).
        """
        uy, ux = fpmath.sincos(angle)
        t = self.free_travel(i, ux, uy, length)
        if t > 0.0:
            nx = min(max(self.x[i] + t * ux, 0.0), self.width)
            ny = min(max(self.y[i] + t * uy, 0.0), self.height)
            self.set_position(i, nx, ny)
        return t

    # -- placement ---------------------------------------------------------------------------
    def place_randomly(self, rng: np.random.Generator, *, max_attempts: int = 1000) -> None:
        """Place every robot uniformly at random, keeping ``min_distance`` between them.

        Robots are placed in index order by rejection sampling; each draws one point
        (``rng.random(2)``) per attempt, so the number of draws depends only on the seed.

        Raises:
            PlacementError: At once, when the team cannot fit even in principle; or after
                ``max_attempts`` failed attempts for one robot.
        """
        limit = max_random_packing(self.width, self.height, self.min_distance)
        if self.n > limit:
            raise PlacementError(
                f"cannot place {self.n} robots at min_distance {self.min_distance} in a "
                f"{self.width:g} x {self.height:g} arena: random placement fits at most "
                f"about {limit}; lower min_distance or the team sizes, or enlarge the arena"
            )
        self.clear()
        w, h, d = self.width, self.height, self.min_distance
        for i in range(self.n):
            for _ in range(max_attempts):
                px, py = rng.random(2)
                x = float(px) * w
                y = float(py) * h
                if self.is_free(x, y, d, exclude=i):
                    self.set_position(i, x, y)
                    break
            else:
                raise PlacementError(
                    f"could not place robot {i + 1} of {self.n} at min_distance {d} in a "
                    f"{w:g} x {h:g} arena after {max_attempts} attempts; lower min_distance "
                    "or the team sizes, or enlarge the arena"
                )

    def min_pair_distance(self) -> float:
        """Smallest distance between two robots (for invariant checks; O(N) via the cells)."""
        best = math.inf
        reach = max(self.min_distance, self.cell_size)
        for i in range(self.n):
            for j in self.candidates(self.x[i], self.y[i], reach):
                if j > i:
                    best = min(best, math.hypot(self.x[j] - self.x[i], self.y[j] - self.y[i]))
        return best
