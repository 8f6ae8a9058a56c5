"""Predators and preys of the pursuit model, as Mesa continuous-space agents.

A predator's activation is the paper's section 4.3, steps (3.1) to (3.5):

- :meth:`Predator.sense` is (3.1)-(3.3): observe the state, find its rule or append it;
- :meth:`Predator.act` is (3.4): choose an action from the rule (or, with nothing sensed, from
  the knowledge base K or at random) and perform it;
- :meth:`Predator.learn` is (3.5): observe the new state and the reward, and update Q.

Under a sequential algorithm each predator runs the three in turn before the next one starts;
otherwise the model runs every ``sense``, then every ``act``, then every ``learn``.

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
from seqq.sensing import nth_free_sector, sector_of
from seqq.surround import blocked_mask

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


class Predator(Robot):
    """A learning predator.

    Attributes:
        state: The state key sensed last (:func:`seqq.sensing.bits_to_key`); 0 is ``S_0``.
        rule: Its rule number in the rules repository.
        action: The action taken in this step, or -1.
        mode: ``"tracking"`` (a prey is sensed; the rule chooses), ``"guided"`` (heading for a
            target of K) or ``"searching"`` (random search).
        prey: The nearest sensed prey (its robot index), or -1.
        goal: The prey of K it heads for when guided, or -1.
        seen: The preys it sensed before acting in this step.
        reward: The reward of its last learning step.
    """

    def __init__(self, model: PursuitModel, index: int) -> None:
        super().__init__(model, index)
        self.state = 0
        self.rule = 0
        self.action = -1
        self.mode = "searching"
        self.prey = -1
        self.goal = -1
        self.reward = 0.0
        self.seen: list[int] = []
        self._dist = 0.0

    def reset(self) -> None:
        """At the start of every trial: no target of K to head for."""
        self.goal = -1

    def _observe(self, first: bool) -> int:
        """Sense the free preys within the radius; return the state key (algorithm.md gap 2).

        With ``first`` (before acting) it also remembers the preys seen and the nearest one,
        and, when the algorithm uses K, records every sighting there.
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
        record = first and model.learner.settings.knowledge_base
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
                            if record:
                                model.picker.observe(j, xs[j], ys[j], model.steps)
        if first:
            self.prey = nearest
            self.seen = seen
            self._dist = math.sqrt(best) if nearest >= 0 else 0.0
        return key

    def sense(self) -> None:
        """Steps (3.1)-(3.3): observe the state; look up its rule, appending it if new."""
        model = self.model
        self.state = self._observe(first=True)
        self.rule = model.knowledge.rules.lookup(self.state)
        targets = model.knowledge.targets
        use_k = model.learner.settings.knowledge_base
        if use_k and self.goal >= 0 and self.goal not in self.seen and self.goal in targets:
            t = targets.targets[self.goal]
            arena = model.arena
            dx = t.x - arena.x[self.index]
            dy = t.y - arena.y[self.index]
            if dx * dx + dy * dy <= model.sensing_radius * model.sensing_radius:
                # it reached the stored position and the prey is gone (forgetting rule 2)
                model.picker.forget(self.goal)
        if self.state == 0:
            model.count_s0 += 1
            if not (use_k and len(targets)):
                model.count_searching += 1
        else:
            if self.state & 1:
                model.count_sector1 += 1
            if self.state & 8:
                model.count_sector4 += 1
            model.picker.claim(self.prey)

    def act(self, u: float) -> None:
        """Step (3.4): choose an action and perform it, using one uniform number ``u``."""
        model = self.model
        if self.state != 0:
            self.mode = "tracking"
            self.goal = -1
            self.action = model.learner.choose(self.index, self.rule, u)
            self._go(self.action, model.max_step)
            return
        target = None
        if model.learner.settings.knowledge_base:
            target = model.picker.pick(model.arena.x[self.index], model.arena.y[self.index])
        if target is None:
            self.mode = "searching"
            self.goal = -1
            self.action = min(int(u * model.n_sectors), model.n_sectors - 1)
            self._go(self.action, model.max_step)
            return
        self.mode = "guided"
        self.goal = target.prey
        model.picker.claim(target.prey)
        ax, ay = approach_point(model.arena, self.index, target, model.taken, model.n_sectors)
        x, y = model.arena.x[self.index], model.arena.y[self.index]
        self.action = nearest_action(self.heading, fpmath.atan2(ay - y, ax - x), model.n_sectors)
        self._go(self.action, min(model.max_step, math.hypot(ax - x, ay - y)))

    def learn(self) -> None:
        """Step (3.5): sense the new state, get the reward and update Q (eq. 11).

        The reward is ``reward_approach`` when the move brought the predator nearer to the prey
        it sensed nearest before acting, ``reward_away`` when farther, and 0 otherwise (section
        5.1). With nothing sensed there is no rule to learn (``R_0`` stays uniform).
        """
        if self.state == 0:
            self.reward = 0.0
            return
        model = self.model
        next_rule = model.knowledge.rules.lookup(self._observe(first=False))
        self.reward = reward = self.move_reward()
        model.learner.learn(self.index, self.rule, self.action, reward, next_rule)

    def move_reward(self) -> float:
        """The reward of the move just made, from a state other than ``S_0`` (section 5.1).

        ``reward_approach`` when it brought the predator nearer to the prey it sensed nearest
        before acting, ``reward_away`` when farther, and 0 otherwise.
        """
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
