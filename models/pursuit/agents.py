"""Predators and preys of the pursuit model, as Mesa continuous-space agents.

A predator is a :class:`seqq.toolkit.LearningRobot`: the toolkit runs the paper's section
4.3, steps (3.1) to (3.5), and the predator says what it senses, what a move does and what it
earns. Under a sequential algorithm each predator senses, acts and learns in turn before the
next one starts; otherwise the model runs every sense, then every act, then every learn.

Positions live in the model's :class:`seqq.arena.Arena` (with a cell list) and are mirrored
into Mesa's :class:`~mesa.experimental.continuous_space.ContinuousSpace`, so ``agent.position``,
the space's queries and the visualisation all see them.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from mesa.experimental.continuous_space import ContinuousSpaceAgent

from seqq import fpmath
from seqq.guidance import approach_point, nearest_action
from seqq.knowledge import Target
from seqq.sensing import nth_free_sector, sector_of
from seqq.surround import blocked_mask
from seqq.toolkit.robot import LearningRobot

if TYPE_CHECKING:
    from models.pursuit.model import PursuitModel

__all__ = ["ARENA", "LEARNING", "Predator", "Prey", "Robot"]

TWO_PI = 2.0 * math.pi

#: The parts of the state that ``engine="fast"`` holds twice, as arrays and as Python objects
#: (:mod:`models.pursuit.fast`): the arena's cell list (and its copies of the positions),
ARENA = "arena"
#: and the learning state: the rules repository R, the robots' tables and reward sums, K.
LEARNING = "learning"


class Robot(ContinuousSpaceAgent):
    """What predators and preys share: an index into the arena and a heading.

    Args:
        model: The pursuit model.
        index: The robot's row in the model's arena (and in Mesa's space).

    Attributes:
        index: Row in the arena.
        heading: Direction of the last commanded move, radians; sectors and actions are
            counted from it (algorithm.md gap 1). Always 0 with ``frame="world"``.
    """

    def __init__(self, model: PursuitModel, index: int) -> None:
        super().__init__(model.space, model)
        self.index = index
        self.heading = 0.0

    @property
    def position(self) -> np.ndarray:
        """Position ``(x, y)`` (a view into Mesa's space array)."""
        return self.space.agent_positions[self.index]

    @position.setter
    def position(self, value: np.ndarray) -> None:
        x, y = (float(v) for v in value)
        arena = self.model.arena
        if not (0.0 <= x <= arena.width and 0.0 <= y <= arena.height):
            raise ValueError(
                f"position must lie in [0, {arena.width:g}] x [0, {arena.height:g}], "
                f"actual value: ({x:g}, {y:g})"
            )
        arena.set_position(self.index, x, y)

    def _go(self, action: int, length: float) -> None:
        """Move along action ``action`` (the centre of its sector) and face that way."""
        model = self.model
        angle = self.heading + (action + 0.5) * model.sector_width
        model.arena.move(self.index, angle, length)
        if model.egocentric:
            self.heading = angle % TWO_PI


class Predator(LearningRobot, Robot):
    """A learning predator: the toolkit's :class:`~seqq.toolkit.LearningRobot` on the arena.

    It writes the task's part of section 4.3 (the toolkit runs the steps): it senses the free
    preys in its sectors (:meth:`observe`), sees them for K (:meth:`sight`), follows the
    nearest (:meth:`tracked`), heads for a target of K at a free approach point
    (:meth:`head_for`, :mod:`seqq.guidance`) and earns the approach reward (:meth:`reward`).

    Attributes:
        state: The state key sensed last (:func:`seqq.sensing.bits_to_key`); 0 is ``S_0``.
        rule: Its rule number in the rules repository.
        action: The action taken in this step, or -1.
        mode: ``"tracking"`` (a prey is sensed; the rule chooses), ``"guided"`` (heading for a
            target of K) or ``"searching"`` (random search).
        prey: The nearest prey it sensed before acting (its robot index), or -1.
        goal: The prey of K it heads for when guided, or -1.
        seen: The preys it sensed before acting in this step.
        last_reward: The reward of its last step.
    """

    def __init__(self, model: PursuitModel, index: int) -> None:
        super().__init__(model, index)
        self.prey = -1
        self.seen: list[int] = []
        self._dist = 0.0
        #: ``(seen, nearest, distance)`` of the last :meth:`observe`.
        self._scan: tuple[list[int], int, float] = ([], -1, 0.0)
        #: The approach point :meth:`head_for` aims at in this step, or None.
        self._aim: tuple[float, float] | None = None
        self.reset()

    def observe(self) -> int:
        """Sense the free preys within the radius; return the state key (algorithm.md gap 2).

        It also keeps the preys seen and the nearest one, for :meth:`sight`, :meth:`tracked`
        and the reward of the move that follows.
        """
        model = self.model
        arena = model.arena
        i = self.index
        xs, ys = arena.x, arena.y
        x, y = xs[i], ys[i]
        radius = model.sensing_radius
        r2 = radius * radius
        n = model.n_sectors
        heading = self.heading
        free = model.free_prey
        first_prey = model.n_predators
        key = 0
        nearest = -1
        best = math.inf
        seen = []
        # the preys among arena.candidates(x, y, radius), in the same order, read from the
        # arena's prey layer
        cx0, cx1, cy0, cy1 = arena.cell_range(x, y, radius)
        layer = arena.layer
        ny = arena.ny
        for cx in range(cx0, cx1 + 1):
            base = cx * ny
            for c in range(base + cy0, base + cy1 + 1):
                for j in layer[c]:
                    if j >= first_prey and free[j - first_prey]:
                        dx = xs[j] - x
                        dy = ys[j] - y
                        d2 = dx * dx + dy * dy
                        if d2 <= r2:
                            key |= 1 << sector_of(dx, dy, heading, n)
                            seen.append(j)
                            if d2 < best or (d2 == best and j < nearest):
                                best, nearest = d2, j
        self._scan = (seen, nearest, math.sqrt(best) if nearest >= 0 else 0.0)
        return key

    def sight(self) -> list[tuple[int, float, float]]:
        """The preys of the last :meth:`observe`, at their positions, in the order sensed."""
        arena = self.model.arena
        return [(j, arena.x[j], arena.y[j]) for j in self._scan[0]]

    def tracked(self) -> int:
        """The nearest prey it senses: it claims it."""
        return self._scan[1]

    def arrived(self, target: Target) -> bool:
        """Within sensing range of the position K holds for ``target``."""
        model = self.model
        arena = model.arena
        dx = target.x - arena.x[self.index]
        dy = target.y - arena.y[self.index]
        return dx * dx + dy * dy <= model.sensing_radius * model.sensing_radius

    def where(self) -> tuple[float, float]:
        """Its position in the arena."""
        arena = self.model.arena
        return arena.x[self.index], arena.y[self.index]

    def head_for(self, target: Target) -> int:
        """The action towards the free approach point round ``target`` nearest to it."""
        model = self.model
        arena = model.arena
        ax, ay = approach_point(arena, self.index, target, model.taken, model.n_sectors)
        x, y = arena.x[self.index], arena.y[self.index]
        self._aim = (ax, ay)
        return nearest_action(self.heading, fpmath.atan2(ay - y, ax - x), model.n_sectors)

    def perform(self, action: int) -> None:
        """Move along ``action``: ``max_step``, or up to the approach point it heads for."""
        self._keep_scan()
        model = self.model
        length = model.max_step
        aim, self._aim = self._aim, None
        if aim is not None:
            arena = model.arena
            x, y = arena.x[self.index], arena.y[self.index]
            length = min(length, math.hypot(aim[0] - x, aim[1] - y))
        self._go(action, length)

    def _keep_scan(self) -> None:
        """What it sensed before acting: the preys seen, the nearest and its distance."""
        self.seen, self.prey, self._dist = self._scan

    def reward(self) -> float:
        """The reward of the move just made (section 5.1); 0 from ``S_0``.

        ``reward_approach`` when it brought the predator nearer to the prey it sensed nearest
        before acting, ``reward_away`` when farther, and 0 otherwise.
        """
        if self.state == 0:
            return 0.0
        model = self.model
        arena = model.arena
        i, j = self.index, self.prey
        now = math.hypot(arena.x[j] - arena.x[i], arena.y[j] - arena.y[i])
        if now < self._dist:
            return model.reward_approach
        if now > self._dist:
            return model.reward_away
        return 0.0


class Prey(Robot):
    """A prey: it flees at random into a free sector when it senses a robot or a wall.

    Attributes:
        surrounded: Caught in this trial; it stops moving but still blocks.
        state: Its last sensed mask (bit k: sector k holds a robot or the wall).
    """

    def __init__(self, model: PursuitModel, index: int) -> None:
        super().__init__(model, index)
        self.surrounded = False
        self.state = 0
        #: ``(x, y, heading, arena.moves, mask)`` of the last :meth:`sense`.
        self._cache: tuple[float, float, float, int, int] | None = None
        # the reach of blocked_mask's neighbour query
        r, b = model.sensing_radius, model.body_radius
        self._reach = r + b if b > 0.0 else r

    @property
    def number(self) -> int:
        """Which prey this is, 0 .. n_preys - 1."""
        return self.index - self.model.n_predators

    def sense(self) -> int:
        """The prey's state: sectors blocked by a robot disc or the wall (NOTES gaps 2, 8).

        The mask depends only on the prey's position and heading and on the robots in the
        cells around it, so it is computed again only when one of these changed.
        """
        model = self.model
        arena = model.arena
        i = self.index
        x, y = arena.x[i], arena.y[i]
        cache = self._cache
        if (
            cache is not None
            and cache[0] == x
            and cache[1] == y
            and cache[2] == self.heading
            and not arena.changed(x, y, self._reach, cache[3])
        ):
            self.state = cache[4]
            return self.state
        self.state = blocked_mask(
            arena,
            i,
            self.heading,
            model.sensing_radius,
            model.body_radius,
            model.n_sectors,
        )
        self._cache = (x, y, self.heading, arena.moves, self.state)
        return self.state

    def act(self, u: float) -> None:
        """Flee into a uniformly chosen free sector (section 5.1); stay when nothing is sensed."""
        if self.surrounded:
            return
        model = self.model
        n = model.n_sectors
        mask = self.sense()
        free = n - mask.bit_count()
        if mask == 0 or free == 0:
            return
        sector = nth_free_sector(mask, n, min(int(u * free), free - 1))
        self._go(sector, model.prey_step)
