"""Every private Mesa name seqq touches, and the differences between Mesa versions, in one place.

seqq runs on Mesa 3.3.1 (Python 3.11) and on the newest Mesa 3.x (3.4 and later need Python
3.12). Where Mesa has a public way, seqq takes it (``rng=``, ``model.time``, ``agent.remove``);
what is left is here, each with the reason it cannot be public, and ``tests/test_mesa_compat.py``
checks each on the Mesa it runs on (``make test`` runs it on both). ``docs/mesa.md`` lists them:

- ``Agent._ids`` (Mesa 3.3): a class-wide counter keyed by the model keeps every model alive
  (mesa#3179).
- The ``functools.cache`` of ``Cell.get_neighborhood`` and ``Cell._neighborhood`` (every
  version): class-wide, keyed by the cell, so it keeps every grid model's cells alive.
- ``cell.__dict__["neighborhood"]`` (Mesa 3.3; ``Cell`` has ``__slots__`` from 3.4): a deep
  cached property that pickling would follow.
- ``Model._agents_by_type``, ``_all_agents`` and ``_agents`` (``_agents``: 3.3): the compiled
  engine's agents are filed under the class they stand for.
- ``ContinuousSpace._agent_positions`` and ``_n_agents``: unpickling breaks the
  ``agent_positions`` view, and the compiled engine moves the agents in that array.
- ``Model._default_schedule``, ``_event_list`` and ``_user_step`` (3.5 and later), and
  ``Model._simulator`` (3.4): steps counted without ``Model.step`` keep Mesa's clock and its
  next scheduled step right.
- ``DataCollector.model_vars`` (undocumented): the columns that seqq extends in bulk, and
  that :class:`StepCollector` appends to; ``DataCollector._collection_steps`` (3.5 and
  later), the times of the collected rows, which ``batch_run`` reads.

One warning of Mesa 3.3.1's own is hidden, by ``seqq/__init__.py`` (which runs before an
app's ``mesa.visualization`` import): Solara's rules-of-hooks check warns about Mesa's
``ComponentsView`` (a hook after an early return, in Mesa's code, gone in Mesa 3.4). A seqq
user can do nothing about it, and it printed at every start of an app; any other warning of
that check still shows.

This module imports Mesa.
"""

from __future__ import annotations

import inspect
import sys
from collections.abc import Mapping
from copy import deepcopy
from importlib.metadata import version
from typing import Any

import mesa

__all__ = [
    "BATCH_RUN_KEEPS_LAST_ROW",
    "BATCH_RUN_TAKES_RNG",
    "MESA_VERSION",
    "MODEL_HAS_EVENTS",
    "MODEL_HAS_TIME",
    "StepCollector",
    "batch_run",
    "clear_cell_caches",
    "count_steps",
    "drop_cell_pickles",
    "file_agent_as",
    "forget_agent_ids",
    "position_array",
    "relink_positions",
    "reporter_columns",
    "unfile_agent",
]


def _version_tuple(text: str) -> tuple[int, ...]:
    parts = []
    for piece in text.split(".")[:3]:
        digits = "".join(c for c in piece if c.isdigit())
        parts.append(int(digits) if digits else 0)
    return tuple(parts)


#: The installed Mesa, as ``(major, minor, patch)``.
MESA_VERSION: tuple[int, ...] = _version_tuple(version("mesa"))
#: Mesa 3.4 and later keep a clock (``model.time``) beside ``model.steps``.
MODEL_HAS_TIME: bool = hasattr(mesa.Model(rng=0), "time")
#: Mesa 3.5 and later schedule the steps on an event list and run the clock with ``run_for``;
#: Mesa 3.4's step adds 1 to ``time`` itself, unless a simulator runs the model.
MODEL_HAS_EVENTS: bool = hasattr(mesa.Model, "run_for")


#: Mesa 3.4 and later: ``batch_run(..., rng=...)``, written into the model's ``seed`` argument.
BATCH_RUN_TAKES_RNG: bool = "rng" in inspect.signature(mesa.batch_run).parameters
#: Mesa 3.5 and later: ``batch_run`` keeps the last collected row (mesa#3058); 3.3 and 3.4
#: report steps ``0 .. model.steps - 1`` and so drop it (mesa#2514).
BATCH_RUN_KEEPS_LAST_ROW: bool = MESA_VERSION[:2] >= (3, 5)


def batch_run(model_cls: type, parameters: Mapping[str, Any], **kwargs: Any) -> list[dict]:
    """``mesa.batch_run``, with the seeds in ``parameters["seed"]`` honoured on every Mesa 3.x.

    From Mesa 3.4, ``batch_run`` writes its own ``rng`` (``None`` unless given) into the
    ``seed`` argument of a model that has one (mesa#2841), so seeds swept as a parameter, the
    Mesa 3.3 way, are silently replaced and the runs are not seeded. Here they are handed to
    ``batch_run``'s ``rng=`` there instead: the same runs, with the same rows, on both.

    Args:
        model_cls: The model class.
        parameters: As ``mesa.batch_run``'s; ``"seed"`` is one seed or an iterable of them.
        **kwargs: ``mesa.batch_run``'s other arguments.

    Returns:
        ``mesa.batch_run``'s rows.
    """
    params = dict(parameters)
    if BATCH_RUN_TAKES_RNG and "seed" in params:
        if "rng" in kwargs:
            raise ValueError("give the seeds in parameters['seed'] or as rng=, not both")
        seeds = params.pop("seed")
        single = seeds is None or isinstance(seeds, int | str)
        kwargs["rng"] = [seeds] if single else list(seeds)
    return mesa.batch_run(model_cls, params, **kwargs)


def forget_agent_ids(model: Any) -> None:
    """Drop ``model`` from Mesa 3.3's class-wide agent id counters (``Agent._ids``, mesa#3179).

    Harmless where Mesa has no such counter (3.4 and later number agents on the model).
    """
    agent_module = sys.modules.get("mesa.agent")
    counters = getattr(getattr(agent_module, "Agent", None), "_ids", None)
    if isinstance(counters, dict):
        counters.pop(model, None)


def clear_cell_caches() -> None:
    """Empty the class-wide caches of ``Cell.get_neighborhood`` and ``Cell._neighborhood``.

    They are ``functools.cache`` on the method, keyed by the cell, so they keep the cells (and
    through them the grid and its agents) of every grid model the process ever ran. Clearing
    them only costs a live model its cached neighbourhoods, which Mesa rebuilds on demand.
    """
    cell_module = sys.modules.get("mesa.discrete_space.cell")
    cell = getattr(cell_module, "Cell", None)
    for name in ("get_neighborhood", "_neighborhood"):
        cached = getattr(cell, name, None)
        if hasattr(cached, "cache_clear"):
            cached.cache_clear()


def drop_cell_pickles(grid: Any) -> None:
    """Forget each cell's cached ``neighborhood`` before pickling (Mesa 3.3's cached property).

    Mesa 3.4 and later give ``Cell`` ``__slots__`` and cache the neighbourhood in the class-wide
    cache only, so there is nothing to drop there.
    """
    for cell in getattr(grid, "all_cells", ()):
        cached = getattr(cell, "__dict__", None)
        if cached is not None:
            cached.pop("neighborhood", None)


def file_agent_as(model: mesa.Model, agent: mesa.Agent, public: type) -> None:
    """Move a just-registered ``agent`` from its own class's agent set to ``public``'s.

    So that ``model.agents_by_type[public]`` and reporters keyed by ``public`` find an agent
    whose class only stands in for ``public`` (the compiled engine's agents).
    """
    by_type = model._agents_by_type
    own = type(agent)
    by_type[own].remove(agent)
    if not by_type[own]:
        del by_type[own]
    if public in by_type:
        by_type[public].add(agent)
    else:
        by_type[public] = type(model._all_agents)([agent], random=model.random)


def unfile_agent(model: mesa.Model, agent: mesa.Agent, public: type) -> None:
    """Deregister an agent that :func:`file_agent_as` filed under ``public``."""
    hard = getattr(model, "_agents", None)  # Mesa 3.3's hard references
    if isinstance(hard, dict):
        del hard[agent]
    model._agents_by_type[public].remove(agent)
    model._all_agents.remove(agent)


def position_array(space: Any) -> Any:
    """A ``ContinuousSpace``'s whole position array (rows past its agents included).

    The compiled engine moves the agents by writing into it, as the space's own
    ``agent_positions`` view reads it.
    """
    return space._agent_positions


def relink_positions(space: Any) -> Any:
    """Point a ``ContinuousSpace``'s ``agent_positions`` view at its array again; return it.

    Unpickling copies the view and the array apart, so distance queries would read stale
    positions.
    """
    space.agent_positions = space._agent_positions[: space._n_agents]
    return space.agent_positions


def _nothing() -> None:
    return None


def count_steps(model: mesa.Model, n: int) -> None:
    """Count ``n`` steps that ran without ``model.step()`` (compiled, or in an environment).

    On Mesa 3.3 that is ``model.steps``. Mesa 3.4 also keeps ``model.time``, which its step
    moves on by 1 when no simulator runs the model: both are counted on. From Mesa 3.5 the
    model schedules its steps on an event list: the steps are counted by running the model's
    clock forward over ``n`` steps whose body is empty (other scheduled events fire on the
    way), so that ``steps``, ``time`` and the next scheduled step stay in agreement; when
    nothing but the next step is scheduled, the clock and that step move at once.
    """
    if n <= 0:
        return
    if not MODEL_HAS_TIME:
        model.steps += n
        return
    if not MODEL_HAS_EVENTS:  # Mesa 3.4: what its Model._wrapped_step does, n times
        model.steps += n
        if getattr(model, "_simulator", None) is None:
            model.time += n
        return
    schedule = getattr(model, "_default_schedule", None)
    if schedule is not None:
        schedule.pause()
        model._event_list.compact()  # the paused step's event goes, so the list stays short
        if model._event_list.is_empty():
            # nothing but the next step was scheduled: move the clock and that step at once
            model.steps += n
            model.time += n
            schedule.resume()
            return
        schedule.resume()
    body = model._user_step
    model._user_step = _nothing
    try:
        model.run_for(n)
    finally:
        model._user_step = body


def reporter_columns(datacollector: mesa.DataCollector) -> dict[str, list]:
    """The DataCollector's model reporter columns: name -> the list of collected values."""
    return datacollector.model_vars


#: The types whose values ``copy.deepcopy`` returns as they are.
_ATOMIC = frozenset({int, float, bool, str, type(None)})


class StepCollector(mesa.DataCollector):
    """``mesa.DataCollector``, with the same rows, whose attribute reporters cost less.

    At every ``collect`` Mesa tests each model reporter's kind and deep-copies its value. Here
    a reporter given as an attribute's name is read directly, and its value kept as it is
    when it is an int, float, bool, str or None (what ``deepcopy`` returns for those; any
    other value is still deep-copied). The other model reporters, the agents' and the times
    of the rows (Mesa 3.5's ``_collection_steps``) are Mesa's own ``collect``'s. The first
    ``collect`` is all Mesa's: it checks the reporters.
    """

    def collect(self, model: mesa.Model) -> None:
        """One row of every reporter."""
        split = self.__dict__.get("_split")
        if split is None or split[0] is not self.model_reporters:
            super().collect(model)
            reporters = self.model_reporters
            named = [(self.model_vars[n], r) for n, r in reporters.items() if isinstance(r, str)]
            others = {n: r for n, r in reporters.items() if not isinstance(r, str)}
            self._split = (reporters, named, others)
            return
        reporters, named, others = split
        if not others:  # Mesa's collect records the row's time only when it has reporters
            times = self.__dict__.get("_collection_steps")
            if times is not None:
                times.append(model.time)
        for column, attribute in named:
            value = getattr(model, attribute, None)
            column.append(value if value.__class__ in _ATOMIC else deepcopy(value))
        if others or self.agent_reporters or self.agenttype_reporters:
            self.model_reporters = others
            try:
                super().collect(model)
            finally:
                self.model_reporters = reporters

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state.pop("_split", None)  # built again at the next collect
        return state
