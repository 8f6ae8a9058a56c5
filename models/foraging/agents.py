"""The foraging robot: a Mesa cell agent that learns with the toolkit's :class:`LearningRobot`."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mesa.discrete_space import CellAgent

from seqq.toolkit import MOORE_OFFSETS, LearningRobot, Target, moore_bits, moore_direction

if TYPE_CHECKING:
    from models.foraging.model import ForagingModel

__all__ = ["CARRYING", "Forager"]

#: The state bit that says the robot carries food (above the 8 direction bits).
CARRYING = 1 << 8


class Forager(LearningRobot, CellAgent):
    """A robot that looks for food, carries one unit at a time and brings it to the nest.

    Its state has 9 bits. Bit 8 says whether it carries food. Empty-handed, bit k (k = 0 .. 7,
    the Moore directions from east, counter-clockwise) is set when a cell within
    ``sensing_radius`` in direction k holds food; carrying, bit k points to the nest (it
    always knows the way home, as foraging ants do). Its 8 actions are the moves in those
    directions; a move off the grid or into a teammate's cell leaves it where it is.

    Attributes:
        carrying: Whether it holds a unit of food.
        event: What its last move did: ``"pickup"``, ``"deliver"`` or ``""``.
    """

    model: ForagingModel

    def __init__(self, model: ForagingModel) -> None:
        super().__init__(model)
        self.carrying = False
        self.event = ""
        self._before: int | None = None
        self._after: int | None = None
        self._patches: list[int] = []
        self.reset()

    # -- what it senses ----------------------------------------------------------------------
    def observe(self) -> int:
        """The 9-bit state; empty-handed, it also keeps the patches it sees (:meth:`sight`)."""
        model = self.model
        if self.carrying:
            self._patches = []
            x, y = self.cell.coordinate
            nx, ny = model.nest
            return CARRYING | (1 << moore_direction(nx - x, ny - y))
        food = model.food
        patch_of = model.patch_of
        self._patches = patches = []

        def has_food(cell) -> bool:
            cx, cy = cell.coordinate
            if food[cx, cy] <= 0:
                return False
            patches.append(int(patch_of[cx, cy]))
            return True

        return moore_bits(self.cell, model.sensing_radius, has_food)

    def sight(self) -> list[tuple[int, float, float]]:
        """The patches of the food it sensed last, at their centres (one per cell of food)."""
        centres = self.model.patch_centres
        return [(p, float(centres[p][0]), float(centres[p][1])) for p in self._patches]

    def where(self) -> tuple[float, float]:
        """Its cell's coordinates."""
        x, y = self.cell.coordinate
        return float(x), float(y)

    def head_for(self, target: Target) -> int:
        """The Moore direction of the patch's centre."""
        x, y = self.cell.coordinate
        return moore_direction(target.x - x, target.y - y)

    # -- what it does ------------------------------------------------------------------------
    def perform(self, action: int) -> None:
        """Move one cell in direction ``action`` if it is free; pick up or deliver there."""
        model = self.model
        self.event = ""
        self._before = self._goal_distance()
        dx, dy = MOORE_OFFSETS[action]
        x, y = self.cell.coordinate
        to = (x + dx, y + dy)
        if 0 <= to[0] < model.width and 0 <= to[1] < model.height:
            cell = model.grid[to]
            if cell.is_empty:
                self.cell = cell
        x, y = self.cell.coordinate
        if not self.carrying and model.food[x, y] > 0:
            model.take_food(x, y)
            self.carrying = True
            self.event = "pickup"
        elif self.carrying and model.in_nest(x, y):
            self.carrying = False
            model.delivered += 1
            self.event = "deliver"
        self._after = self._goal_distance()

    def reward(self) -> float:
        """``reward_pickup`` or ``reward_deliver`` for those moves; else the approach reward.

        Nearer to what it was heading for (the nearest food it sensed, or the nest when
        carrying) earns ``reward_approach``, farther ``reward_away``, by Chebyshev distance.
        """
        model = self.model
        if self.event == "pickup":
            return model.reward_pickup
        if self.event == "deliver":
            return model.reward_deliver
        before, after = self._before, self._after
        if before is None or after is None or after == before:
            return 0.0
        return model.reward_approach if after < before else model.reward_away

    def _goal_distance(self) -> int | None:
        """Cells to the nest when carrying, else to the nearest food it can sense (or None)."""
        model = self.model
        x, y = self.cell.coordinate
        if self.carrying:
            nx, ny = model.nest
            return max(0, max(abs(nx - x), abs(ny - y)) - model.nest_radius)
        food = model.food
        best = None
        for cell in self.cell.get_neighborhood(model.sensing_radius):
            cx, cy = cell.coordinate
            if food[cx, cy] > 0:
                d = max(abs(cx - x), abs(cy - y))
                best = d if best is None or d < best else best
        return best
