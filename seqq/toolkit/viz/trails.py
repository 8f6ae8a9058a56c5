"""Each agent's last positions, recorded step by step, for the trails of Figure 3 (a) and (b)."""

from __future__ import annotations

import weakref
from collections import deque
from typing import Any

import numpy as np

__all__ = ["BREAK", "Trails", "located", "position"]

#: The encoded value of a missing point: the trail is broken there (a new trial).
BREAK = 65535


def position(agent: Any) -> tuple[float, float]:
    """Where an agent is: its cell's coordinate on a grid, else its position."""
    cell = getattr(agent, "cell", None)
    x, y = cell.coordinate if cell is not None else agent.position
    return float(x), float(y)


#: The last answer of :func:`located`: ``(key, weak reference to the model, answer)``, replaced
#: whole, so that a thread reading it never sees half of another's.
_LAST: list[Any] = [None]


def located(model: Any) -> tuple[list[Any], np.ndarray, list[str]]:
    """Every agent, its position (``(n, 2)``) and its type's name in lower case, at once.

    In a continuous space the positions are the space's own array, so that 2,400 agents take
    a fraction of a millisecond rather than the 15 ms of asking each. The type's name is the
    one ``model.agents_by_type`` files the agent under (a subclass keeps its parent's). A
    frame asks more than once (agents, sensing circles, trails): the last answer is kept for
    the same model at the same step.
    """
    key = (id(model), model.steps, len(model.agents))
    last = _LAST[0]
    if last is not None and last[0] == key and last[1]() is model:
        return last[2]
    agents, names = [], []
    for kind, group in model.agents_by_type.items():
        name = kind.__name__.lower()
        for agent in group:
            agents.append(agent)
            names.append(name)
    space = getattr(model, "space", None)
    if getattr(model, "grid", None) is None and hasattr(space, "active_agents"):
        row = {agent: i for i, agent in enumerate(space.active_agents)}
        points = np.asarray(space.agent_positions, dtype=float)[[row[a] for a in agents]]
    else:
        points = np.array([position(a) for a in agents], dtype=float)
    answer = agents, points.reshape(-1, 2), names
    _LAST[0] = (key, weakref.ref(model), answer)
    return answer


class Trails:
    """The positions of every agent in the last ``length`` steps, by agent type.

    :class:`~seqq.toolkit.viz.AppModel` records after every step while ``length`` is above 0.
    A new trial places the robots afresh, so the trails start again with it.
    """

    def __init__(self) -> None:
        self.length = 0
        self._steps: deque[tuple[Any, dict[str, np.ndarray]]] = deque(maxlen=1)

    def keep(self, length: int) -> None:
        """Keep the last ``length`` steps (0: record nothing and forget)."""
        length = max(0, int(length))
        if length != self.length:
            self.length = length
            self._steps = deque(
                list(self._steps)[-length:] if length else [], maxlen=max(1, length)
            )

    def record(self, model: Any) -> None:
        """Add the positions after a step (a new trial starts the trails again)."""
        if self.length == 0:
            return
        trial = getattr(model, "trial", None)
        if self._steps and self._steps[-1][0] != trial:
            self._steps.clear()
        _, points, names = located(model)
        kinds = np.array(names)
        self._steps.append((trial, {name: points[kinds == name] for name in dict.fromkeys(names)}))

    def n_agents(self, name: str) -> int:
        """How many agents of type ``name`` the trails follow."""
        return len(self._steps[-1][1].get(name, ())) if self._steps else 0

    def paths(self) -> dict[str, np.ndarray]:
        """``name -> (steps * n, 2)``: step by step, every agent's position (NaN: none)."""
        if not self._steps:
            return {}
        names = self._steps[-1][1]
        out = {}
        for name, last in names.items():
            rows = []
            for _, step in self._steps:
                points = step.get(name)
                if points is None or len(points) != len(last):
                    points = np.full_like(last, np.nan)
                rows.append(points)
            out[name] = np.concatenate(rows) if rows else np.empty((0, 2))
        return out
