"""How a robot that senses nothing uses the knowledge base K (algorithm.md gap 6).

The paper, of its predators: "Once a predator detects the prey, all of them will track it on
the basis of knowledge sharing." Sending every robot without a sighting to the same nearest
entry of K jams the team: in a prototype of the pursuit, 90-94% of moves were cut short by the
minimum distance and the failed trials were deadlocks of 10-18 predators round the last prey.
So the rule here spreads the searchers, following the paper's "following-surrounding":

1. **Spread over targets.** A robot heads for the target that the fewest robots have claimed
   in this step (a robot claims the target it senses nearest, or the target it heads for), the
   nearer one on ties. Robots act in a fixed order, so the claims are deterministic.
2. **Aim at a free approach point.** Around a target lie ``n`` approach points at distance
   ``min_distance`` (world directions ``k 2 pi / n``). The robot aims at the nearest one that
   lies in the arena, holds no robot within ``min_distance / 2`` and was not taken by another
   robot in this step; when none is left it aims at the target itself.
3. **Move.** It takes the action whose direction is closest to the aim point, for
   ``min(max_step, distance to the aim point)``.

A target is known by its key, the task's own number for it (the pursuit: a prey's agent index).
:func:`pick_target` is the rule, a scan of K. :class:`TargetPicker` gives exactly its choice,
ties included, without scanning every target: with thousands of targets in K and tens of
thousands of robots the scan would make a step O(N^2).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from seqq import fpmath
from seqq.arena import Arena
from seqq.knowledge import KnowledgeBase, Target

__all__ = ["TargetPicker", "approach_point", "cell_offsets", "nearest_action", "pick_target"]

TWO_PI = 2.0 * math.pi

#: ``(cos, sin)`` of the approach directions ``k 2 pi / n``, per n (the same floats as computing
#: them each time).
_DIRECTIONS: dict[int, list[tuple[float, float]]] = {}


def pick_target(
    targets: dict[int, Target],
    claims: dict[int, int],
    x: float,
    y: float,
    limit: int | None = None,
) -> Target | None:
    """The least-claimed target of K, the nearest on ties; None when K is empty.

    With ``limit``, also None when even the least-claimed target has ``limit`` claims or more:
    that many robots track it or head for it already, so the robot searches instead (the
    ``guide_limit`` option; the paper's rule has no limit).
    """
    best = None
    best_rank = (0, 0.0)
    for key, t in targets.items():
        rank = (claims.get(key, 0), _square_distance(t.x - x, t.y - y))
        if best is None or rank < best_rank:
            best, best_rank = t, rank
    if best is not None and limit is not None and best_rank[0] >= limit:
        return None
    return best


def approach_point(
    arena: Arena,
    i: int,
    target: Target,
    taken: set[tuple[int, int]],
    n_points: int,
) -> tuple[float, float]:
    """The free approach point around ``target`` nearest to robot ``i`` (see the module doc).

    That is the point that lies in the arena, is not taken and is free, with the smallest
    squared distance to the robot, the lowest ``k`` on ties.

    Args:
        arena: The arena.
        i: The moving robot.
        target: The target of K it heads for.
        taken: ``(key, point)`` pairs already chosen in this step; the chosen one is added.
        n_points: Number of approach points round a target.

    Returns:
        The aim point.
    """
    d = arena.min_distance
    x, y = arena.x[i], arena.y[i]
    w, h = arena.width, arena.height
    key, tx, ty = target.key, target.x, target.y
    directions = _DIRECTIONS.get(n_points)
    if directions is None:
        directions = [
            (fpmath.cos(k * TWO_PI / n_points), fpmath.sin(k * TWO_PI / n_points))
            for k in range(n_points)
        ]
        _DIRECTIONS[n_points] = directions
    # the candidates nearest first (lowest k on ties); the first is usually free
    options = []
    for k in range(n_points):
        if (key, k) in taken:
            continue
        c, s = directions[k]
        px = tx + d * c
        py = ty + d * s
        if 0.0 <= px <= w and 0.0 <= py <= h:
            options.append((_square_distance(px - x, py - y), k, px, py))
    options.sort()
    for _, k, px, py in options:
        if arena.is_free(px, py, d / 2.0, exclude=i):
            taken.add((key, k))
            return px, py
    return tx, ty


class TargetPicker:
    """:func:`pick_target` over the knowledge base K, without scanning all of K.

    The choice is the same, ties included: the least-claimed target, then the smallest
    ``dx * dx + dy * dy`` (:func:`_square_distance`), then the earliest entry of K. The picker
    groups the targets by claim count and keeps them in a grid of about one target per cell; a pick
    searches the least-claimed group, ring by ring around the robot, and stops when no
    unvisited cell can hold anything as near (with a margin far above rounding). A small group
    is scanned directly.

    Its index is built from K and the claims at the first pick that needs it, and then kept up
    to date by :meth:`observe`, :meth:`forget` and :meth:`claim`: between two calls of
    :meth:`reset` (the model calls it at the start and the end of the robots' turn), K and
    the claims must change only through these.

    Args:
        knowledge: The knowledge base K.
        area: ``(width, height, min_cell)``: the extent every target lies in, from ``(0, 0)``,
            and the smallest cell side of the index (the pursuit model passes its sensing
            radius). None (a model that does not say where its targets lie): every pick is a
            scan of K.
        limit: No pick when the least-claimed target has this many claims (None: no limit;
            :func:`pick_target`).
    """

    #: Up to this many targets, a pick is a plain scan.
    SMALL = 12

    def __init__(
        self,
        knowledge: KnowledgeBase,
        area: tuple[float, float, float] | None = None,
        limit: int | None = None,
    ) -> None:
        self.knowledge = knowledge
        self.limit = limit
        self.area = area
        if area is not None:
            self.width, self.height, self.min_cell = (float(v) for v in area)
        self.reset({})

    def reset(self, claims: dict[int, int]) -> None:
        """Forget the index; ``claims`` is the claim count of this step (key -> count)."""
        self.claims = claims
        self._indexed = False  # the index (its dicts, made by _build) counts only while True

    def _empty(self) -> None:
        """An empty index."""
        self._level: dict[int, int] = {}  # key -> claims, for the targets of K
        self._cell: dict[int, int] = {}  # key -> grid cell
        self._groups: dict[int, set[int]] = {}  # claims -> targets
        self._grids: dict[int, dict[int, set[int]]] = {}  # claims -> cell -> targets
        self._order: dict[int, int] = {}  # key -> rank of its entry in K

    # -- keeping up with K and the claims ------------------------------------------------------
    def observe(self, key: int, x: float, y: float, step: int) -> None:
        """Record a sighting in K (:meth:`KnowledgeBase.observe`) and in the index."""
        new = key not in self.knowledge
        self.knowledge.observe(key, x, y, step)
        if not self._indexed:
            return
        cell = self._cell_of(x, y)
        if new:
            self._order[key] = self._next
            self._next += 1
            level = self.claims.get(key, 0)
            self._add(key, level, cell)
            if level < self._low:
                self._low = level
        elif cell != self._cell[key]:
            level = self._level[key]
            self._remove(key)
            self._add(key, level, cell)

    def record(self, sightings: Iterable[tuple[int, float, float]], step: int) -> None:
        """Record a robot's sightings ``(key, x, y)`` of this step in K (:meth:`observe`)."""
        for key, x, y in sightings:
            self.observe(key, x, y, step)

    def forget(self, key: int) -> None:
        """Drop ``key`` from K (:meth:`KnowledgeBase.forget`) and from the index."""
        self.knowledge.forget(key)
        if self._indexed and key in self._level:
            self._remove(key)
            del self._order[key]

    def claim(self, key: int) -> None:
        """One more claim on ``key`` in this step."""
        level = self.claims.get(key, 0)
        self.claims[key] = level + 1
        if self._indexed and key in self._level:
            cell = self._cell[key]
            self._remove(key)
            self._add(key, level + 1, cell)

    def _add(self, key: int, level: int, cell: int) -> None:
        self._level[key] = level
        self._cell[key] = cell
        group = self._groups.get(level)
        if group is None:
            group = self._groups[level] = set()
            self._grids[level] = {}
        group.add(key)
        grid = self._grids[level]
        members = grid.get(cell)
        if members is None:
            grid[cell] = {key}
        else:
            members.add(key)

    def _remove(self, key: int) -> None:
        level = self._level.pop(key)
        cell = self._cell.pop(key)
        self._groups[level].discard(key)
        members = self._grids[level][cell]
        members.discard(key)
        if not members:
            del self._grids[level][cell]

    # -- picking -------------------------------------------------------------------------------
    def pick(self, x: float, y: float) -> Target | None:
        """The target :func:`pick_target` would choose for a robot at ``(x, y)``."""
        target = self._least(x, y)
        limit = self.limit
        if target is not None and limit is not None and self.claims.get(target.key, 0) >= limit:
            return None
        return target

    def guide(self, x: float, y: float) -> Target | None:
        """The target a robot at ``(x, y)`` that senses nothing heads for, claimed; or None.

        The paper's guidance (:meth:`pick`, then :meth:`claim`), shared by the toolkit's
        robots and the environments' observations.
        """
        target = self.pick(x, y)
        if target is not None:
            self.claim(target.key)
        return target

    def _least(self, x: float, y: float) -> Target | None:
        targets = self.knowledge.targets
        if self._indexed and len(targets) != len(self._level):
            self._indexed = False  # K changed behind the picker's back: rebuild
        if not self._indexed:
            if len(targets) <= self.SMALL or self.area is None:
                return pick_target(targets, self.claims, x, y)
            self._build()
        if not targets:
            return None
        groups = self._groups
        low = self._low
        while not groups.get(low):
            low += 1
        self._low = low
        group = groups[low]
        if len(group) * len(group) <= len(targets) or len(group) <= self.SMALL:
            return targets[self._scan(group, targets, x, y)]
        return targets[self._search(low, targets, x, y)]

    def _build(self) -> None:
        targets = self.knowledge.targets
        area = self.width * self.height
        side = max(self.min_cell, math.sqrt(area / max(1, len(targets))))
        self._size = side
        self._gx = max(1, math.ceil(self.width / side))
        self._gy = max(1, math.ceil(self.height / side))
        self._offsets = cell_offsets(self._gx, self._gy)
        # the nearest a point of cell (qx + i, qy + j) can be to a point of cell (qx, qy), less
        # a margin far above rounding, squared; 0 for the 3 x 3 block
        margin = 1e-9 * (side + self.width + self.height)
        self._floors = [distance_floor(b, side, margin) for b, _, _ in self._offsets]
        self._empty()
        for n, (key, t) in enumerate(targets.items()):
            self._order[key] = n
            self._add(key, self.claims.get(key, 0), self._cell_of(t.x, t.y))
        self._next = len(targets)
        self._low = min(self._level.values(), default=0)
        self._indexed = True

    def _cell_of(self, x: float, y: float) -> int:
        cx = min(max(int(x / self._size), 0), self._gx - 1)
        cy = min(max(int(y / self._size), 0), self._gy - 1)
        return cx * self._gy + cy

    def _scan(self, group: set[int], targets: dict[int, Target], x: float, y: float) -> int:
        order = self._order
        best = -1
        best_d2 = math.inf
        best_order = 0
        for key in group:
            t = targets[key]
            d2 = _square_distance(t.x - x, t.y - y)
            if d2 < best_d2 or (d2 == best_d2 and order[key] < best_order):
                best, best_d2, best_order = key, d2, order[key]
        return best

    def _search(self, level: int, targets: dict[int, Target], x: float, y: float) -> int:
        """The nearest of the group, visiting cells by how near they can be; stop when none can."""
        size, gx, gy = self._size, self._gx, self._gy
        qx = min(max(int(x / size), 0), gx - 1)
        qy = min(max(int(y / size), 0), gy - 1)
        grid = self._grids[level]
        order = self._order
        floors = self._floors
        best = -1
        best_d2 = math.inf
        best_order = 0
        for k, (_, i, j) in enumerate(self._offsets):
            if best >= 0 and floors[k] > best_d2:
                break
            cx = qx + i
            cy = qy + j
            if cx < 0 or cx >= gx or cy < 0 or cy >= gy:
                continue
            members = grid.get(cx * gy + cy)
            if members is None:
                continue
            for key in members:
                t = targets[key]
                d2 = _square_distance(t.x - x, t.y - y)
                if d2 < best_d2 or (d2 == best_d2 and order[key] < best_order):
                    best, best_d2, best_order = key, d2, order[key]
        return best


def _square_distance(dx: float, dy: float) -> float:
    """``dx * dx + dy * dy``, the squared distance.

    Products, not ``** 2``, which is the C library's ``pow``: its last bit may differ between
    CPUs, and from the product.
    """
    return dx * dx + dy * dy


def distance_floor(b: int, side: float, margin: float) -> float:
    """The least squared distance between points of two cells ``sqrt(b)`` cells apart.

    Less a ``margin`` far above rounding, and shrunk by a relative 1e-9, so that a search
    that stops at it never skips a target that rounding would have let win.
    """
    reach = max(0.0, math.sqrt(b) * side - margin)
    return reach * reach * (1.0 - 1e-9)


_OFFSETS: dict[tuple[int, int], list[tuple[int, int, int]]] = {}


def cell_offsets(gx: int, gy: int) -> list[tuple[int, int, int]]:
    """Cell offsets ``(b, i, j)`` of a ``gx`` x ``gy`` grid, by ``b``, nearest first.

    ``b = max(|i| - 1, 0)^2 + max(|j| - 1, 0)^2``, in cells squared, is a lower bound of the
    squared distance between a point of a cell and a point of the cell ``(i, j)`` away.
    """
    key = (gx, gy)
    if key not in _OFFSETS:
        cells = [
            (max(abs(i) - 1, 0) ** 2 + max(abs(j) - 1, 0) ** 2, i, j)
            for i in range(-gx + 1, gx)
            for j in range(-gy + 1, gy)
        ]
        _OFFSETS[key] = sorted(cells)
    return _OFFSETS[key]


def nearest_action(heading: float, bearing: float, n_actions: int) -> int:
    """The action whose direction ``heading + (k + 1/2) 2 pi / n`` is closest to ``bearing``."""
    width = TWO_PI / n_actions
    rel = (bearing - heading) % TWO_PI
    return int(rel / width) % n_actions
